"""Baseline policies for both tasks, as batch policies ``obs (N, 4) -> actions (N, 2)``.

- ``random``: uniform actions in [-1, 1]² (numpy stream seeded by the evaluation seed).
- ``constant``: the best constant action (q, p), found by a grid search on held-out seeds
  (3 000 000 + k) that maximizes the task's own mean episode return; a coarse grid (q step
  0.25, p in five steps) then a fine one (q step 0.05 around the best). The result is cached in
  ``results/baselines.json`` (``python -m train.baselines`` recomputes it).
- ``beetle``: the beetle's nominal open-loop flapping, a constant (q, p):
  Takeoff-v0: ``q = 3.39, p = 0``: the paper's estimate of the beetle's maximal lift,
  ``L_max = 2·(2πσR_claw) + m g = 73.2 µN`` (Suppl. Sec. 3, from the static equilibrium in
  the 2-leg take-off posture), all of it directed into lift as in a stalled vertical take-off
  (the stroke plane angle approaches zero at take-off, Fig. 5B).
  Skim-v0: ``q = 2.5, p = 2``: the body tilted to the end of the body-angle range (thrust
  twice the lift; interfacial flight is thrust-dominated, Suppl. Fig. 4) at the largest lift
  whose chaotic vertical oscillation stays within the observed ≈ 2H peak-to-peak (0.2–0.5 mm)
  without breaking the meniscus (README: q = 2.5 never breaks in 200 wingbeats, q = 2.75 does
  in 30 % of the episodes).
- ``feedback``: hand-written feedback. Takeoff-v0: resonance pumping
  (:func:`skimmer.controllers.resonance_pumping`: full lift while ẏ > 0 or airborne, none
  otherwise). Skim-v0: "damped skimming", the opposite of pumping: full thrust (p = 2) and
  full lift (q = 4) while the claw moves down (ẏ ≤ 0 at the start of the wingbeat), so the
  downstroke's lift opposes the motion and damps the oscillation, and half of it (q = 2) while
  it moves up (a full downstroke then would pump it towards +H and break the meniscus). Its two
  levels were picked from a small grid (q_down 3–4, q_up 1–2.5, with and without a guard at
  high y) by mean return on the grid-search seeds; a guard gained nothing beyond noise.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np
from numpy.typing import NDArray

from train import GRID_SEED, task_of

NAMES = ("random", "constant", "beetle", "feedback")
CACHE = Path(__file__).resolve().parents[1] / "results" / "baselines.json"

# The action ranges of the default task configs (envs/*.toml): q in [0, q_max], p in [0, p_max].
_LIMITS = {"takeoff": {"q": (0.0, 4.0), "p": (0.0, 1.0)}, "skim": {"q": (0.0, 4.0), "p": (0.0, 2.0)}}

BEETLE = {"takeoff": (3.39, 0.0), "skim": (2.5, 2.0)}
SKIM_FEEDBACK = {"q_down": 4.0, "q_up": 2.0, "p": 2.0}


def to_action(q: float, p: float, task: str) -> NDArray[np.float32]:
    """The action in [-1, 1]² that maps to (q, p) in the default limits of ``task``."""
    (q0, q1), (p0, p1) = _LIMITS[task]["q"], _LIMITS[task]["p"]
    return np.array([2 * (q - q0) / (q1 - q0) - 1, 2 * (p - p0) / (p1 - p0) - 1], dtype=np.float32)


class Constant:
    def __init__(self, q: float, p: float, task: str, name: str = "constant", why: str = "") -> None:
        self.q, self.p, self.task = float(q), float(p), task
        self.action = to_action(q, p, task)
        self.name = name
        self.description = f"constant q = {q:g}, p = {p:g}" + (f" ({why})" if why else "")

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        return np.tile(self.action, (obs.shape[0], 1))


class Random:
    name = "random"
    description = "uniform random actions in [-1, 1]^2"

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        return self.rng.uniform(-1.0, 1.0, size=(obs.shape[0], 2)).astype(np.float32)


class ResonancePumping:
    """Vectorized :func:`skimmer.controllers.resonance_pumping`."""

    name = "feedback"
    description = "resonance pumping: q = 4 while ydot > 0 or airborne, else q = 0; p = 0"

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        up = (obs[:, 1] > 0.0) | (obs[:, 3] < 0.5)
        return np.stack([np.where(up, 1.0, -1.0), -np.ones(len(obs))], axis=1).astype(np.float32)


class DampedSkim:
    """Skim-v0 feedback: high lift while the claw moves down, less while it moves up."""

    name = "feedback"

    def __init__(self, q_down: float = 4.0, q_up: float = 2.0, p: float = 2.0) -> None:
        self.q_down, self.q_up, self.p = q_down, q_up, p
        self.description = f"damped skimming: p = {p:g}; q = {q_down:g} while ydot <= 0, {q_up:g} while ydot > 0"

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        q = np.where(obs[:, 1] > 0.0, self.q_up, self.q_down)
        a0 = q / 2.0 - 1.0  # q in [0, 4]
        a1 = np.full(len(obs), self.p - 1.0)  # p in [0, 2]
        return np.stack([a0, a1], axis=1).astype(np.float32)


# --- the best constant action -----------------------------------------------------------------
def grid_search(env_id: str, episodes: int = 200, seed: int = GRID_SEED, verbose: bool = True) -> dict[str, Any]:
    """Best constant (q, p) by mean episode return on ``episodes`` held-out seeds."""
    from train.evaluate import rollout

    task = task_of(env_id)
    (q0, q1), (p0, p1) = _LIMITS[task]["q"], _LIMITS[task]["p"]
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []

    def score(q: float, p: float) -> float:
        ep = rollout(env_id, Constant(q, p, task), episodes, seed)
        row = {"q": round(q, 4), "p": round(p, 4), "return": float(ep["ret"].mean()),
               "success_rate": float(ep["success"].mean())}
        rows.append(row)
        if verbose:
            print(f"  q = {q:5.2f}  p = {p:4.2f}  return {row['return']:8.2f}  success {row['success_rate']:6.1%}", flush=True)
        return row["return"]

    coarse = [(q, p) for q in np.arange(q0, q1 + 1e-9, 0.25) for p in np.linspace(p0, p1, 5)]
    best = max(coarse, key=lambda qp: score(*qp))
    fine = [(q, best[1]) for q in np.arange(max(q0, best[0] - 0.25), min(q1, best[0] + 0.25) + 1e-9, 0.05)
            if not any(abs(r["q"] - q) < 1e-9 and abs(r["p"] - best[1]) < 1e-9 for r in rows)]
    for qp in fine:
        score(*qp)
    top = max(rows, key=lambda r: r["return"])
    return {"env_id": env_id, "q": top["q"], "p": top["p"], "return": top["return"], "success_rate": top["success_rate"],
            "criterion": "mean episode return", "episodes": episodes, "seeds": [seed, seed + episodes - 1],
            "grid": rows, "wall_s": time.perf_counter() - t0}


def best_constant(env_id: str, cache: Path = CACHE, recompute: bool = False) -> dict[str, Any]:
    """The cached grid-search result for ``env_id`` (computed and cached if missing)."""
    data: dict[str, Any] = json.loads(cache.read_text()) if cache.exists() else {}
    if recompute or env_id not in data:
        data[env_id] = grid_search(env_id)
        cache.parent.mkdir(parents=True, exist_ok=True)
        cache.write_text(json.dumps(data, indent=1))
    return dict(data[env_id])


def make(name: str, env_id: str, seed: int = 0, cache: Optional[Path] = None) -> Any:
    """The baseline ``name`` for ``env_id`` as a batch policy (with ``name``, ``description``)."""
    task = task_of(env_id)
    if name == "random":
        return Random(seed)
    if name == "constant":
        b = best_constant(env_id, cache or CACHE)
        return Constant(b["q"], b["p"], task, "constant", f"best constant by grid search, {cache or CACHE}")
    if name == "beetle":
        q, p = BEETLE[task]
        why = "the paper's L_max = 73.2 uN, all lift" if task == "takeoff" else "nominal skimming, thrust = 2 lift"
        return Constant(q, p, task, "beetle", why)
    if name == "feedback":
        return ResonancePumping() if task == "takeoff" else DampedSkim(**SKIM_FEEDBACK)
    raise ValueError(f"unknown baseline {name!r}; known: {', '.join(NAMES)}")


def main(argv: Optional[list[str]] = None) -> None:
    ap = argparse.ArgumentParser(description="Grid search of the best constant action; writes results/baselines.json")
    ap.add_argument("--env", nargs="+", default=["skimmer/Takeoff-v0", "skimmer/Skim-v0"])
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--cache", type=Path, default=CACHE)
    args = ap.parse_args(argv)
    data: dict[str, Any] = json.loads(args.cache.read_text()) if args.cache.exists() else {}
    for env_id in args.env:
        print(f"{env_id}: grid search over constant (q, p), {args.episodes} episodes each (seeds {GRID_SEED}+)")
        data[env_id] = grid_search(env_id, args.episodes)
        b = data[env_id]
        print(f"best: q = {b['q']}, p = {b['p']}, return {b['return']:.2f}, success {b['success_rate']:.1%} ({b['wall_s']:.0f} s)")
    args.cache.parent.mkdir(parents=True, exist_ok=True)
    args.cache.write_text(json.dumps(data, indent=1))
    print(f"wrote {args.cache}")


if __name__ == "__main__":
    main()
