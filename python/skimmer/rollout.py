"""One rollout loop for every evaluation, baseline search, plot and demo.

    from skimmer.rollout import rollout
    ep = rollout("skimmer/Takeoff-v1", policy, episodes=1000, seed=2_000_000)
    ep.success.mean(), ep.ret.mean()

**Episodes.** Episode k (k = 0 … K−1) starts from ``reset(seed=S + k)``. Episodes run in
batches on the native gymnasium vector env (``skimmer.make_vec``, NEXT_STEP autoreset): each
batch is reset with one seed, env i getting S + k, and stepped until every env has finished its
first episode; so the results do not depend on the batch size or the thread count, and episode k
is bit-identical to a single env reset with seed S + k. ``policy`` is a batch policy
``obs (N, 4) -> actions (N, 2)`` (:mod:`skimmer.controllers`, a saved model, …).

**Per-episode metrics** (:class:`Episodes`, arrays of length K): ``ret`` (return), ``length``
(wingbeats), ``effort`` (Σ ``info["effort"]``), ``energy`` (Σ ``info["wing_energy"]``, J),
``t`` and ``x`` at the end, ``x_before_break`` (x at the start of the wingbeat whose break comes
first, or at the end), ``last_break_time`` (NaN if none), ``success``, ``broke``,
``budget_exceeded``; plus the env's ``frequency``, ``constants`` and resolved ``config``.

**Recording** (``record=True``): each episode's :class:`Trajectory` (start state, every
wingbeat's info, the policy's actions and the rewards), for plots, videos and
:func:`reintegrate`. The model itself is specified in docs/model.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, Callable, Optional, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._core import EPISODE_VALUES
from .make import make_vec
from .simulate import simulate

__all__ = [
    "BatchPolicy",
    "EpisodeAccumulator",
    "Episodes",
    "Trajectory",
    "rollout",
    "perturbed_starts",
    "reintegrate",
    "step_cap",
    "check_step_cap",
    "QUANTILES",
    "START_KEYS",
    "STEP_MARGIN",
]

BatchPolicy = Callable[[NDArray[np.float32]], Any]
QUANTILES = {"median": 0.5, "p90": 0.9}  # the quantile each quantile aggregate of a metric takes
START_KEYS = ("t", "x", "xdot", "y", "ydot", "attached")  # the SI state in a reset info
FloatArray = NDArray[np.float64]


@dataclass
class Trajectory:
    """One recorded episode: start state, per-wingbeat infos, actions and rewards."""

    seed: int
    start: dict[str, float]  # SI state at the reset (START_KEYS; attached as 1.0 / 0.0)
    info: dict[str, NDArray[Any]]  # every info key, one entry per wingbeat (the state at its end)
    actions: FloatArray  # (length, 2), as the policy returned them
    rewards: FloatArray
    config: dict[str, Any]
    constants: dict[str, float]

    @property
    def length(self) -> int:
        return int(self.rewards.size)

    @property
    def q(self) -> FloatArray:
        return np.asarray(self.info["q"], dtype=np.float64)

    @property
    def p(self) -> FloatArray:
        return np.asarray(self.info["p"], dtype=np.float64)

    def states(self) -> list[dict[str, float]]:
        """The SI state at every wingbeat boundary (the start, then the end of each wingbeat)."""
        return [self.start] + [{k: float(self.info[k][i]) for k in START_KEYS} for i in range(self.length)]


@dataclass
class Episodes:
    """Per-episode arrays of :func:`rollout` (``ep["ret"]`` is ``ep.ret``)."""

    env_id: str
    seed: int  # episode k was seeded seed + k
    ret: FloatArray
    length: NDArray[np.int64]
    effort: FloatArray
    energy: FloatArray
    t: FloatArray
    x: FloatArray
    x_before_break: FloatArray
    last_break_time: FloatArray
    success: NDArray[np.bool_]
    broke: NDArray[np.bool_]
    budget_exceeded: NDArray[np.bool_]
    frequency: float
    constants: dict[str, float]
    config: dict[str, Any]
    trajectories: Optional[list[Trajectory]] = field(default=None, repr=False)

    PER_EPISODE = (
        "ret",
        "length",
        "effort",
        "energy",
        "t",
        "x",
        "x_before_break",
        "last_break_time",
        "success",
        "broke",
        "budget_exceeded",
    )

    @classmethod
    def of(
        cls,
        env_id: str,
        seed: int,
        arrays: Mapping[str, ArrayLike],
        constants: dict[str, float],
        config: dict[str, Any],
        trajectories: Optional[list[Trajectory]] = None,
    ) -> Episodes:
        """Episodes from the per-episode arrays by name (``PER_EPISODE``, cast to the fields'
        dtypes); the frequency is the constants'. For :func:`rollout` and the planner."""
        dtypes = {"length": np.int64, "success": np.bool_, "broke": np.bool_, "budget_exceeded": np.bool_}
        per: dict[str, NDArray[Any]] = {
            k: np.asarray(arrays[k], dtype=dtypes.get(k, np.float64)) for k in cls.PER_EPISODE
        }
        return cls(
            env_id=env_id,
            seed=seed,
            **per,
            frequency=float(constants["frequency"]),
            constants=constants,
            config=config,
            trajectories=trajectories,
        )

    def __getitem__(self, key: str) -> Any:
        if key not in {f.name for f in fields(self)}:
            raise KeyError(key)
        return getattr(self, key)

    def __len__(self) -> int:
        return int(self.ret.size)

    def arrays(self) -> dict[str, NDArray[Any]]:
        """The per-episode arrays by name."""
        return {k: getattr(self, k) for k in self.PER_EPISODE}

    def value(self, of: str) -> NDArray[Any]:
        """The per-episode value ``of`` that a task's metric summarises: a key of
        ``skimmer._core.EPISODE_VALUES``, computed as that table says."""
        if of not in EPISODE_VALUES:
            raise KeyError(f"{of!r} is not a per-episode value; known: {', '.join(EPISODE_VALUES)}")
        if of == "speed":  # the mean forward speed from x = 0 (an episode of no time has none)
            return np.where(self.t > 0, self.x / np.where(self.t > 0, self.t, 1.0), 0.0)
        out: NDArray[Any] = getattr(self, of)
        return out

    def metric_values(self, metric: Mapping[str, Any]) -> NDArray[Any]:
        """The values a task's metric (a dict of ``skimmer.registry.metrics``) aggregates: its
        per-episode value over the episodes it counts; a rate's as booleans, any other's divided by
        the constant ``per`` (if any) and multiplied by ``factor``."""
        vals = np.asarray(self.value(str(metric["of"])))
        if metric["over"] == "successes":
            vals = vals[self.success]
        if metric["aggregate"] == "rate":
            return vals.astype(bool)
        per = float(self.constants[metric["per"]]) if metric["per"] else 1.0
        out: NDArray[Any] = vals.astype(np.float64) * float(metric["factor"]) / per
        return out

    def metric(self, metric: Mapping[str, Any]) -> Optional[float]:
        """A task's metric over these episodes (its point estimate; ``train.evaluate`` adds the
        intervals); None where it counts no episode."""
        vals = self.metric_values(metric)
        if vals.size == 0:
            return None
        q = QUANTILES.get(metric["aggregate"])  # a mean or a rate otherwise
        return float(vals.mean() if q is None else np.quantile(vals, q))


class EpisodeAccumulator:
    """The per-episode accounting of ``n`` envs stepped side by side, for every episode loop
    (:func:`rollout`, :meth:`skimmer.tools.planner.Planner.episode`): return, length, effort, energy,
    where the first break came from, and the per-episode values at an episode's end
    (:attr:`Episodes.PER_EPISODE`). ``x0``: each env's x at the reset."""

    def __init__(self, n: int, x0: ArrayLike) -> None:
        self.ret, self.effort, self.energy = np.zeros(n), np.zeros(n), np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.x_prev = np.array(x0, dtype=np.float64).reshape(n)
        self.x_before = np.full(n, np.nan)  # x at the start of the wingbeat of the first break

    def add(self, rew: ArrayLike, info: Mapping[str, Any], active: NDArray[np.bool_]) -> None:
        """One step: its rewards and infos (arrays over the envs), counted for the ``active`` envs."""
        a = active
        self.ret[a] += np.asarray(rew, dtype=np.float64)[a]
        self.effort[a] += np.asarray(info["effort"], dtype=np.float64)[a]
        self.energy[a] += np.asarray(info["wing_energy"], dtype=np.float64)[a]
        self.steps[a] += 1
        first_break = a & (np.asarray(info["breaks"]) > 0) & np.isnan(self.x_before)
        self.x_before[first_break] = self.x_prev[first_break]
        self.x_prev = np.array(info["x"], dtype=np.float64)

    def result(self, i: int, info: Mapping[str, Any]) -> dict[str, Any]:
        """Env ``i``'s episode at its end (``info``: the infos of its last step): the values of
        :attr:`Episodes.PER_EPISODE`. No break: ``last_break_time`` NaN (the env reports −1)."""
        broke = not math.isnan(float(self.x_before[i]))
        lb = float(info["last_break_time"][i])
        return {
            "ret": float(self.ret[i]),
            "length": int(self.steps[i]),
            "effort": float(self.effort[i]),
            "energy": float(self.energy[i]),
            "t": float(info["t"][i]),
            "x": float(info["x"][i]),
            "x_before_break": float(self.x_before[i]) if broke else float(info["x"][i]),
            "last_break_time": lb if lb >= 0 else math.nan,
            "success": bool(info["success"][i]),
            "broke": broke,
            "budget_exceeded": bool(info["budget_exceeded"][i]),
        }


STEP_MARGIN = 16  # steps past the env's horizon that an episode loop allows before it gives up


def step_cap(config: Mapping[str, Any]) -> int:
    """The most steps an episode loop takes before it raises: the horizon that the env of the
    resolved ``config`` enforces (it truncates after ``config[task]["horizon"]`` wingbeats) plus
    ``STEP_MARGIN``. An episode that has not ended by then has done flags that never come."""
    task = str(config["task"])
    return int(config[task]["horizon"]) + STEP_MARGIN


def check_step_cap(env_id: str, steps: int, cap: int) -> None:
    """Raises ``RuntimeError`` once an episode of ``env_id`` has run ``steps`` > ``cap`` steps
    without ending: a loop over episodes fails instead of hanging when the done flags break."""
    if steps > cap:
        raise RuntimeError(
            f"{env_id}: an episode ran {steps} steps without ending, past the cap of {cap} (the env's horizon "
            f"+ {STEP_MARGIN}): its terminated/truncated flags never came"
        )


def perturbed_starts(seeds: Sequence[int], constants: dict[str, float], scale: float) -> dict[str, FloatArray]:
    """Perturbed start states (SI) for the episodes ``seeds``, one numpy stream per seed.

    ``y = −H + H·U(0, scale)`` (up to ``scale`` H above the rest height),
    ``ẏ = 2πfH·U(−scale/2, scale/2)``, ``ẋ = c_min·U(0, scale)``; scale 1 is five times the
    Takeoff-v1 start spread in y and ẏ and adds forward speeds up to c_min.
    """
    H, ys, c = constants["H"], constants["ydot_scale"], constants["c_min"]
    u = np.array([np.random.default_rng([int(s), 7]).random(3) for s in seeds]).reshape(-1, 3)
    return {
        "y": -H + H * scale * u[:, 0],
        "ydot": ys * scale * (u[:, 1] - 0.5),
        "xdot": c * scale * u[:, 2],
    }


def rollout(
    env_id: str,
    policy: BatchPolicy,
    episodes: int,
    seed: int,
    *,
    n_envs: int = 256,
    threads: Optional[int] = None,
    env_kwargs: Optional[dict[str, Any]] = None,
    perturb_start: float = 0.0,
    record: bool = False,
) -> Episodes:
    """Runs ``episodes`` episodes of ``policy`` (episode k seeded ``seed + k``); see the module doc.

    ``perturb_start > 0`` draws the start states with :func:`perturbed_starts` (reset options);
    ``env_kwargs`` are config overrides; ``record`` keeps every episode's :class:`Trajectory`.
    """
    env_kwargs = dict(env_kwargs or {})
    n = max(1, min(n_envs, episodes))
    venv = make_vec(env_id, n, threads=threads, **env_kwargs)
    constants, config = dict(venv.constants), dict(venv.config)
    cap = step_cap(config)
    per: dict[str, list[Any]] = {k: [None] * episodes for k in Episodes.PER_EPISODE}
    trajectories: list[Trajectory] = []
    for start in range(0, episodes, n):
        m = min(n, episodes - start)  # envs of this batch that count
        options = (
            perturbed_starts([seed + start + i for i in range(n)], constants, perturb_start)
            if perturb_start > 0
            else None
        )
        obs, info = venv.reset(seed=seed + start, options=options)
        starts = [{k: float(info[k][i]) for k in START_KEYS} for i in range(m)] if record else []
        log: list[tuple[NDArray[Any], NDArray[Any], dict[str, NDArray[Any]]]] = []
        active = np.zeros(n, dtype=bool)
        active[:m] = True
        acc = EpisodeAccumulator(n, info["x"])
        beats = 0
        while active.any():
            beats += 1
            check_step_cap(env_id, beats, cap)
            act = np.asarray(policy(obs), dtype=np.float64).reshape(n, 2)
            obs, rew, term, trunc, info = venv.step(act)
            acc.add(rew, info, active)
            if record:
                log.append(
                    (
                        act,
                        np.asarray(rew, dtype=np.float64).copy(),
                        {k: np.array(v) for k, v in info.items() if not k.startswith("_")},
                    )
                )
            done = active & (term | trunc)
            for i in np.flatnonzero(done):
                for key, value in acc.result(int(i), info).items():
                    per[key][start + i] = value
            active &= ~done
        steps = acc.steps
        for j in range(m if record else 0):
            L = int(steps[j])
            trajectories.append(
                Trajectory(
                    seed=seed + start + j,
                    start=starts[j],
                    info={key: np.array([row[2][key][j] for row in log[:L]]) for key in log[0][2]},
                    actions=np.array([row[0][j] for row in log[:L]]).reshape(L, 2),
                    rewards=np.array([row[1][j] for row in log[:L]]),
                    config=config,
                    constants=constants,
                )
            )
    venv.close()
    return Episodes.of(env_id, seed, per, constants, config, trajectories if record else None)


def reintegrate(traj: Trajectory, dense_per_beat: int = 64) -> dict[str, Any]:
    """The episode re-integrated in-wingbeat with ``skimmer.simulate`` (phi = 0, the env's config).

    One run over the whole applied (q, p) schedule from the env's start state (``phi=0``: each env
    step starts a downstroke; the env's legs, r, frequency and rtol). In the chaotic belt the
    env's per-step restarts and one continuous run drift apart at round-off level and then
    exponentially; if the run ends more than 1e-3 H from the env's states and the claw is
    attached at every wingbeat start (Skim-v1), each wingbeat is instead re-integrated from the
    env's own state at its start (exact to the integrator tolerance, ``piecewise = True``).
    ``max_dev_H`` is the largest deviation from the env's states at the wingbeat boundaries.
    """
    ph, s = traj.config["physics"], traj.start
    kw: dict[str, Any] = dict(
        legs=int(ph["n_legs"]),
        r=float(ph["r"]),
        phi=0.0,
        f=float(ph["frequency"]),
        rtol=float(traj.config["solver"]["rtol"]),
        dense=True,
        dense_per_beat=dense_per_beat,
    )
    H = traj.constants["H"]
    q, p, n = traj.q, traj.p, traj.length
    y_env = np.asarray(traj.info["y"], dtype=np.float64)
    tr = simulate(q, p, n, y0=s["y"], ydot0=s["ydot"], xdot0=s["xdot"], x0=s["x"], **kw)
    tr["max_dev_H"] = float(np.max(np.abs(tr["y"][1:] - y_env)) / H)
    tr["piecewise"] = False
    starts = traj.states()[:-1]
    if tr["max_dev_H"] > 1e-3 and all(bool(st["attached"]) for st in starts):
        f = float(ph["frequency"])
        parts = [
            simulate(q[k], p[k], 1, y0=st["y"], ydot0=st["ydot"], xdot0=st["xdot"], x0=st["x"], **kw)
            for k, st in enumerate(starts)
        ]
        last = len(parts) - 1  # drop each wingbeat's end sample (the next one's start) but the last's
        dense = {
            key: np.concatenate([pt["dense"][key][: None if k == last else -1] for k, pt in enumerate(parts)])
            for key in parts[0]["dense"]
        }
        dense["t"] = dense["t"] + np.concatenate(
            [np.full(len(pt["dense"]["t"]) - (k != last), k / f) for k, pt in enumerate(parts)]
        )
        y_end = np.array([pt["y"][-1] for pt in parts])
        tr = {
            "dense": dense,
            "takeoff_times": [k / f + t for k, pt in enumerate(parts) for t in pt["takeoff_times"]],
            "max_dev_H": float(np.max(np.abs(y_end - y_env)) / H),
            "piecewise": True,
        }
    return tr
