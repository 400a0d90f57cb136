"""A planning reference: model-predictive control with the simulator itself (cross-entropy method).

    from skimmer.tools.planner import Planner
    pl = Planner("skimmer/Skim-v1", horizon=12, samples=128, iters=3, seed=0)
    pl.episode(2_000_000)                      # one held-out episode: return, success, speed, cost …
    python -m skimmer.tools.planner --env skimmer/Skim-v1 --episodes 4

**What it does.** Before every wingbeat it plans the next ``horizon`` wingbeats' actions (``a_q``,
``a_p`` in the action space ``[-1, 1]²``) by the cross-entropy method: ``iters`` rounds of
``samples`` candidate sequences drawn from a Gaussian, each scored by stepping it in a native vector
env of the same env id and config (one ``skimmer.make_vec(env_id, samples × noise_samples)``: every env is
``set_state`` to the current state, then the candidates are stepped side by side in Rust on all
cores), the ``elites`` best refit the Gaussian. The first action of the best sequence seen is
applied; the plan, shifted by one wingbeat, seeds the next decision (receding horizon). A
candidate's score is the sum of the env's own rewards until its episode ends, plus a terminal value
where it has not ended (below). The mean and, in the first round, the previous best plan (shifted)
are always among the candidates, and so, in the first round, are ``const_frac × samples`` constant
sequences: the action box's four corners and its centre, then uniform draws in the box (global
exploration: a Gaussian around the old plan rarely finds full lift from a standing start).

**Model and state.** On every level but the noisy and partial ones (``obs_noise``, ``partial``) it
plans from the env's exact state (``skimmer.get_state``): the true model, the episode's drawn
domain factors (``*-Random-v1``), the last commanded q (``Sluggish``), the true present state
(``Delayed``) — privileged information a policy does not have. The random stream in that state is
*not* used: the planning envs get other ChaCha8 streams (the state's ``stream`` word is replaced,
see ``src/env/snapshot.rs``), so on the levels with actuation noise or ripples the candidates meet
fresh draws of the noise, never the realisation the real env will see. There each candidate is
scored over ``noise_samples`` draws (default 4 on those levels, else 1) by their mean, or their
minimum (``risk="min"``: the worst draw, what the benchmark uses on Skim, where a break ends the
episode), the same draws for every candidate of a decision (common random numbers). On the noisy and partial levels it
plans with the nominal model (the level's task, ``skimmer/Takeoff-v1`` or ``skimmer/Skim-v1``) from
the observation it gets: while the observation shows the claw attached, the planning state is a
reset of the nominal task with ``options={"y", "ydot", "xdot"}`` read from the observation (``y``
kept below the meniscus height; the velocities are 0 on the partial levels, where the observation
reads 0; with observation noise, ``noise_samples − 1`` more start states at the observation plus a
draw of the level's noise); a reset cannot start airborne, so while the observation shows the claw
airborne the planning state is the nominal model's own prediction (the last estimate stepped with
the actions applied since).

**Terminal value** (``value=``). ``"shaped"`` (the default on Takeoff): at the horizon's end,
``−(H − y)/H`` while attached (0 at the meniscus height, −2 at rest) and, once airborne,
``success_bonus`` times the part of the sustain window flown so far (``airborne_time / (success_beats
/ f)``, at most 1). Takeoff's reward is sparse (the bonus comes 20 wingbeats after the break), and a
short planner scoring the env's reward alone settles on ``q = 0``, the cheapest way to spend the
horizon; a flat ``+success_bonus`` once airborne does not work either: the claw bounces off the
meniscus with no lift at all, and the planner learns to be in the air at each horizon's end
without ever flying. ``"survival"`` (the default on Skim, whose reward is dense): where the
candidate's episode has not ended, the rest of the episode at the candidate's own mean reward per
wingbeat (``max(return / horizon, 0) × wingbeats left``), so a break inside the horizon costs what it
costs the episode (the penalty and every wingbeat after it), not only the wingbeats left in the
horizon. ``"none"``: the env's rewards only. Which is the default is read from the task, not its
name: ``"survival"`` where reaching the horizon is the success (``skimmer.tasks()[i]["survival"]``),
``"shaped"`` where the task's section has ``success_bonus`` and ``success_beats``, else ``"none"``.

**Cost.** Each decision steps ``iters × samples × noise_samples × horizon`` wingbeats; :meth:`Planner.episode`
reports ``ms_per_decision`` and the episode's wall time.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Any, Optional, Sequence

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from .. import _core, registry
from ..cli import call
from ..env import get_state
from ..make import make_vec
from ..registry import task_of
from ..rollout import EpisodeAccumulator, Episodes, check_step_cap, step_cap

__all__ = ["Planner", "PER_EPISODE", "main"]

FloatArray = NDArray[np.float64]
PER_EPISODE = Episodes.PER_EPISODE  # the same per-episode metrics as the one rollout
_CORNERS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0], [0.0, 0.0]])


def _with_stream(state: bytes, stream: int) -> bytes:
    """``state`` on its random stream ``stream`` (an independent stream; the core rewrites it);
    bytes that are not a state are kept as they are."""
    try:
        return bytes(_core.state_with_stream(state, int(stream % 2**64)))
    except ValueError:
        return state


class Planner:
    """Cross-entropy-method MPC for ``env_id`` (see the module doc).

    ``horizon`` wingbeats planned, ``samples`` candidates per round (the planning batch's size),
    ``iters`` rounds, ``elites`` kept per round; ``init_std`` the Gaussian's starting standard
    deviation (action units), ``min_std`` its floor, ``smoothing`` the weight of the old mean and
    standard deviation in each refit; ``const_frac`` the share of constant sequences in the first
    round; ``value``: ``"shaped"``, ``"survival"``, ``"none"`` or ``None`` (the task's default);
    ``noise_samples``: draws of the noise per candidate (``None``: 4 on levels with actuation
    noise, ripples or observation noise, else 1); ``risk``: a candidate's score over its draws, their
    ``"mean"`` or their ``"min"`` (the worst draw: a cautious planner); ``nominal``: plan with the nominal model from the observation (``None``: on the levels
    with observation noise or partial observation); ``threads`` the planning batch's threads
    (``None``: all cores); ``seed`` seeds the candidates (a planner is deterministic for a seed).
    """

    def __init__(
        self,
        env_id: str,
        horizon: int = 12,
        samples: int = 128,
        iters: int = 3,
        elites: int = 12,
        seed: int = 0,
        threads: Optional[int] = None,
        *,
        init_std: float = 0.5,
        min_std: float = 0.05,
        smoothing: float = 0.1,
        const_frac: float = 0.1,
        value: Optional[str] = None,
        noise_samples: Optional[int] = None,
        risk: str = "mean",
        nominal: Optional[bool] = None,
        env_kwargs: Optional[dict[str, Any]] = None,
    ) -> None:
        if horizon < 1 or samples < 2 or iters < 1 or not 1 <= elites <= samples:
            raise ValueError("need horizon >= 1, samples >= 2, iters >= 1 and 1 <= elites <= samples")
        self.env_id = env_id
        self.task = task_of(env_id)
        self.horizon, self.samples, self.iters, self.elites = int(horizon), int(samples), int(iters), int(elites)
        self.init_std, self.min_std, self.smoothing = float(init_std), float(min_std), float(smoothing)
        self.const_frac = float(const_frac)
        self.seed = int(seed)
        self.env_kwargs = dict(env_kwargs or {})
        self.value = value if value is not None else _default_value(env_id)
        if self.value not in ("shaped", "survival", "none"):
            raise ValueError(f"value must be 'shaped', 'survival' or 'none', got {value!r}")
        probe = gym.make(env_id, **self.env_kwargs)
        self.config: dict[str, Any] = dict(probe.unwrapped.config)  # type: ignore[attr-defined]
        self.constants: dict[str, float] = dict(probe.unwrapped.constants)  # type: ignore[attr-defined]
        probe.close()
        sensing = dict(self.config.get("sensing", {}))
        self.nominal = (
            bool(sensing.get("partial", False) or float(sensing.get("obs_noise", 0.0)) > 0)
            if nominal is None
            else bool(nominal)
        )
        self.plan_id = registry.nominal()[self.task] if self.nominal else env_id
        self.obs_noise = float(sensing.get("obs_noise", 0.0)) if self.nominal else 0.0
        act, dist = dict(self.config.get("actuation", {})), dict(self.config.get("disturbance", {}))
        noisy = float(act.get("q_noise", 0.0)) > 0 or float(act.get("p_noise", 0.0)) > 0
        noisy = noisy or float(dist.get("kick_prob", 0.0)) > 0
        stochastic = self.obs_noise > 0 or (noisy and not self.nominal)
        self.noise_samples = int(noise_samples) if noise_samples is not None else (4 if stochastic else 1)
        if self.noise_samples < 1:
            raise ValueError("noise_samples must be >= 1")
        if risk not in ("mean", "min"):
            raise ValueError(f"risk must be 'mean' or 'min', got {risk!r}")
        self.risk = risk
        self.task_horizon = int(dict(self.config.get(self.task, {})).get("horizon", 200))
        plan_kwargs = {} if self.nominal else self.env_kwargs
        n = self.samples * self.noise_samples
        self._vec = make_vec(self.plan_id, n, seed=0, threads=threads, **plan_kwargs)  # samples x draws
        self._vec.reset(seed=0)
        self._est = make_vec(self.plan_id, 1, seed=0, threads=1, **plan_kwargs) if self.nominal else None
        if self._est is not None:
            self._est.reset(seed=0)
        tk = dict(self.config.get(self.task, {}))
        self.bonus = float(tk.get("success_bonus", 0.0))
        self.sustain_s = float(tk.get("success_beats", 1)) * self.constants["period"]  # the sustain window, s
        self.rng = np.random.default_rng(self.seed)
        self._calls = 0
        self._est_ok = False
        self._mean = np.zeros((self.horizon, 2))
        self._best: Optional[FloatArray] = None
        self.decisions = 0
        self.plan_s = 0.0
        self.fallbacks = 0  # decisions whose state the planning batch refused (the last plan was followed)

    # --- planning -------------------------------------------------------------------------------
    def reset(self, seed: Optional[int] = None) -> None:
        """Forgets the plan (a new episode); ``seed`` reseeds the candidates."""
        if seed is not None:
            self.rng = np.random.default_rng(int(seed))
        self._mean = np.zeros((self.horizon, 2))
        self._best = None
        self._est_ok = False

    def _terminal(self, info: dict[str, Any], ret: FloatArray) -> FloatArray:
        if self.value == "none":
            return np.zeros_like(ret)
        if self.value == "survival":  # the rest of the episode at the plan's own rate
            left = self.task_horizon - np.asarray(info["beat"], dtype=np.float64)
            return np.maximum(ret / self.horizon, 0.0) * np.maximum(left, 0.0)
        H = self.constants["H"]
        y = np.asarray(info["y"], dtype=np.float64)
        attached = np.asarray(info["attached"], dtype=bool)
        progress = np.clip(np.asarray(info["airborne_time"], dtype=np.float64) / self.sustain_s, 0.0, 1.0)
        return np.where(attached, -(H - y) / H, self.bonus * progress)

    def _score(self, starts: Sequence[bytes], cand: FloatArray) -> FloatArray:
        """The score of each candidate sequence ``cand`` (samples, horizon, 2): its mean over the
        ``noise_samples`` start states ``starts`` (one, or one per noise sample) and random streams.
        Every candidate meets the same streams (common random numbers), new ones at each decision."""
        R = self.noise_samples
        base = (self.decisions + 1) * R + self.seed * 2**32
        streams = [_with_stream(starts[r % len(starts)], base + r) for r in range(R)]
        self._vec.set_state(streams * self.samples)  # env i * R + r: candidate i, noise sample r
        ret = np.zeros(self.samples * R)
        alive = np.ones(self.samples * R, dtype=bool)
        info: dict[str, Any] = {}
        for k in range(self.horizon):
            _, rew, term, trunc, info = self._vec.step(np.repeat(cand[:, k], R, axis=0))
            ret += np.where(alive, rew, 0.0)
            alive &= ~(term | trunc)
            if not alive.any():
                break
        total = ret + np.where(alive, self._terminal(info, ret), 0.0)
        per = total.reshape(self.samples, R)
        out: FloatArray = per.min(axis=1) if self.risk == "min" else per.mean(axis=1)
        return out

    def plan(self, start: "bytes | Sequence[bytes]") -> FloatArray:
        """The first action of the best sequence found from the state ``start`` (a planning-env
        state, or one per noise sample)."""
        starts = [start] if isinstance(start, (bytes, bytearray)) else list(start)
        t0 = time.perf_counter()
        K, M, E = self.horizon, self.samples, self.elites
        mean = self._mean.copy()
        std = np.full((K, 2), self.init_std)
        best_seq, best_ret = mean, -math.inf
        for it in range(self.iters):
            cand = np.clip(mean + std * self.rng.standard_normal((M, K, 2)), -1.0, 1.0)
            cand[0] = np.clip(mean, -1.0, 1.0)
            if it == 0:
                if self._best is not None:
                    cand[1] = self._best
                n_const = min(int(round(self.const_frac * M)), M - 2)
                if n_const:  # constant sequences: the box's corners and centre, then uniform in the box
                    const = self.rng.uniform(-1.0, 1.0, (n_const, 2))
                    const[: len(_CORNERS)] = _CORNERS[:n_const]
                    cand[M - n_const :] = const[:, None, :]
            try:
                ret = self._score(starts, cand)
            except ValueError:  # the core refused the state: follow the last plan (counted in ``fallbacks``)
                self.fallbacks += 1
                a0 = np.clip(self._mean[0] if self._best is None else self._best[0], -1.0, 1.0)
                if self._best is not None:
                    self._best = np.concatenate([self._best[1:], self._best[-1:]])
                    self._mean = self._best.copy()
                self.decisions += 1
                self.plan_s += time.perf_counter() - t0
                return np.asarray(a0, dtype=np.float64).copy()
            order = np.argsort(-ret, kind="stable")
            if ret[order[0]] > best_ret:
                best_ret, best_seq = float(ret[order[0]]), cand[order[0]].copy()
            elite = cand[order[:E]]
            a = self.smoothing
            mean = a * mean + (1 - a) * elite.mean(axis=0)
            std = np.maximum(a * std + (1 - a) * elite.std(axis=0), self.min_std)
        shifted = np.concatenate([best_seq[1:], best_seq[-1:]])
        self._best, self._mean = shifted, shifted.copy()
        self.decisions += 1
        self.plan_s += time.perf_counter() - t0
        first: FloatArray = np.asarray(best_seq[0], dtype=np.float64).copy()
        return first

    # --- the nominal model's state estimate (noisy and partial levels) --------------------------
    def _estimate(self, obs: NDArray[Any]) -> Optional[list[bytes]]:
        """Planning start states from the observation: the nominal task reset at the observed state
        while attached (and, with observation noise, ``noise_samples − 1`` more at the observation
        plus a draw of the level's noise); the model's own prediction while airborne."""
        assert self._est is not None
        o = np.asarray(obs, dtype=np.float64).reshape(4)
        if o[3] >= 0.5:  # attached: a reset of the nominal task at the observed state
            H, c = self.constants["H"], self.constants
            hyp = [o[:3]] + [
                o[:3] + self.obs_noise * self.rng.standard_normal(3)
                for _ in range(self.noise_samples - 1 if self.obs_noise > 0 else 0)
            ]
            out: list[bytes] = []
            for h in hyp:
                opts = {
                    "y": min(float(h[0]) * H, 0.999 * H),
                    "ydot": float(h[1]) * c["ydot_scale"],
                    "xdot": float(h[2]) * c["c_min"],
                }
                self._est.reset(seed=0, options=opts)
                out.append(bytes(self._est.get_state()[0]))
            self._est.set_state([out[0]])  # the estimate that is stepped on is the observation's
            self._est_ok = True
            return out
        if not self._est_ok:
            return None
        return [bytes(self._est.get_state()[0])]

    def _advance_estimate(self, action: FloatArray) -> None:
        assert self._est is not None
        _, _, term, trunc, _ = self._est.step(np.asarray(action, dtype=np.float64).reshape(1, 2))
        if bool(term[0] or trunc[0]):
            self._est_ok = False

    def act(self, env: gym.Env[Any, Any], obs: Optional[NDArray[Any]] = None) -> NDArray[np.float32]:
        """The action for ``env`` (a skimmer env, wrapped or not, of this planner's env id and config)
        now; ``obs`` (its last observation) is needed on the nominal-model levels."""
        if not self.nominal:
            return self.plan(get_state(env)).astype(np.float32)
        if obs is None:
            raise ValueError(f"the planner plans from the observation on {self.env_id}: pass obs=")
        start = self._estimate(obs)
        if start is None:  # airborne and no estimate: full lift, no thrust
            a = np.array([1.0, -1.0])
        else:
            a = self.plan(start)
        self._advance_estimate(a)
        return a.astype(np.float32)

    # --- episodes -------------------------------------------------------------------------------
    def episode(self, seed: int) -> dict[str, Any]:
        """One episode from ``reset(seed=seed)`` (the same episode as ``skimmer.rollout``'s
        episode seeded ``seed``); its metrics, the planning cost and wall time."""
        t0 = time.perf_counter()
        d0, p0, f0 = self.decisions, self.plan_s, self.fallbacks
        self.reset(seed=self.seed + int(seed))
        env = gym.make(self.env_id, **self.env_kwargs)
        obs, info = env.reset(seed=int(seed))
        acc = EpisodeAccumulator(1, [info["x"]])
        one = np.ones(1, dtype=bool)
        cap = step_cap(self.config)
        while True:
            check_step_cap(self.env_id, int(acc.steps[0]) + 1, cap)
            a = self.act(env, obs)
            obs, rew, term, trunc, info = env.step(a)
            acc.add([float(rew)], {k: [v] for k, v in info.items()}, one)
            if term or trunc:
                break
        env.close()
        n = self.decisions - d0
        return {
            "seed": int(seed),
            **acc.result(0, {k: [v] for k, v in info.items()}),
            "decisions": n,
            "fallbacks": self.fallbacks - f0,
            "ms_per_decision": 1e3 * (self.plan_s - p0) / max(n, 1),
            "wall_s": time.perf_counter() - t0,
        }

    def episodes(self, n: int, seed: int) -> tuple[Episodes, list[dict[str, Any]]]:
        """``n`` episodes seeded ``seed + k`` as :class:`skimmer.rollout.Episodes` (what
        ``train.evaluate.summarize`` reads), and the per-episode records."""
        recs = [self.episode(seed + k) for k in range(n)]
        return self.as_episodes(recs, seed), recs

    def as_episodes(self, recs: Sequence[dict[str, Any]], seed: int) -> Episodes:
        """The records of :meth:`episode` (seeded ``seed + k``) as :class:`skimmer.rollout.Episodes`."""
        arr = {k: np.array([r[k] for r in recs]) for k in PER_EPISODE}
        return Episodes.of(self.env_id, seed, arr, self.constants, self.config)

    def settings(self) -> dict[str, Any]:
        """The planner's settings (for records)."""
        return {
            "horizon": self.horizon,
            "samples": self.samples,
            "iters": self.iters,
            "elites": self.elites,
            "init_std": self.init_std,
            "min_std": self.min_std,
            "smoothing": self.smoothing,
            "const_frac": self.const_frac,
            "value": self.value,
            "noise_samples": self.noise_samples,
            "risk": self.risk,
            "nominal": self.nominal,
            "plan_env": self.plan_id,
            "seed": self.seed,
            "threads": int(self._vec.threads),
        }

    def close(self) -> None:
        self._vec.close()
        if self._est is not None:
            self._est.close()


def _default_value(env_id: str) -> str:
    """The terminal value a task gets by default: ``"survival"`` where reaching the horizon is the
    success, ``"shaped"`` where a sparse bonus comes after a sustained flight (a task whose
    section has ``success_bonus`` and ``success_beats``), else ``"none"`` (a dense reward)."""
    if registry.survival(env_id):
        return "survival"
    keys = {a["key"] for a in registry.task_spec(registry.env_name(env_id))["arguments"]}
    return "shaped" if {"success_bonus", "success_beats"} <= keys else "none"


def _summary(ep: Episodes, recs: Sequence[dict[str, Any]]) -> str:
    cost = np.mean([r["ms_per_decision"] for r in recs])
    wall = np.mean([r["wall_s"] for r in recs])
    s = f"return {ep.ret.mean():.2f} (sd {ep.ret.std():.2f}), success {ep.success.mean():.0%}"
    m = registry.headline(ep.env_id)  # the task's headline metric
    v = ep.metric(m)
    s += f", {m['name']} " + ("—" if v is None else f"{v:.4g} {m['unit']}".rstrip())
    return s + f"; {cost:.1f} ms per decision, {wall:.1f} s per episode"


def main(argv: Optional[list[str]] = None) -> list[dict[str, Any]]:
    ap = argparse.ArgumentParser(description="CEM planner (MPC with the simulator) on held-out episodes")
    ap.add_argument("--env", default="skimmer/Skim-v1")
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--seed", type=int, default=2_000_000, help="episode k is seeded seed + k (train.EVAL_SEED)")
    ap.add_argument("--horizon", type=int, default=12)
    ap.add_argument("--samples", type=int, default=128)
    ap.add_argument("--iters", type=int, default=3)
    ap.add_argument("--elites", type=int, default=12)
    ap.add_argument("--init-std", type=float, default=0.5)
    ap.add_argument("--const-frac", type=float, default=0.1)
    ap.add_argument("--value", choices=["shaped", "survival", "none"], default=None)
    ap.add_argument("--noise-samples", type=int, default=None)
    ap.add_argument("--risk", choices=["mean", "min"], default="mean")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--planner-seed", type=int, default=0)
    ap.add_argument("--json", default=None, help="write the per-episode records")
    args = ap.parse_args(argv)
    pl = call(Planner, args, env_id=args.env, seed=args.planner_seed)  # --seed seeds the episodes
    recs = []
    for k in range(args.episodes):
        r = pl.episode(args.seed + k)
        recs.append(r)
        print(
            f"episode {args.seed + k}: return {r['ret']:.2f}, success {r['success']}, length {r['length']}, "
            f"{r['ms_per_decision']:.1f} ms/decision, {r['wall_s']:.1f} s",
            flush=True,
        )
    print(f"{args.env}: {pl.settings()}")
    print(_summary(pl.as_episodes(recs, args.seed), recs))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"env_id": args.env, "planner": pl.settings(), "episodes": recs}, fh, indent=1)
    pl.close()
    return recs


if __name__ == "__main__":
    main()
