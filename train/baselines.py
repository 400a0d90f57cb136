"""The best constant action: a grid search and its cache. The controllers live in ``skimmer.controllers``.

- ``constant``: the best constant action (q, p), found by a grid search on held-out seeds
  (3 000 000 + k) that maximizes the task's own mean episode return; a coarse grid (q step
  0.25, p in five steps over the env's action limits) then a fine one (q step 0.05 around the
  best). The committed result is ``results/baselines.json`` (read only); ``python -m
  train.baselines`` recomputes it into ``runs/baselines.json`` (``python -m train.promote
  runs/baselines.json`` to commit it).
- every other name (``random``, ``beetle``, ``feedback``, …): the registry
  :func:`skimmer.controllers.make`.

:func:`make` builds any of them as a batch policy ``obs (N, 4) -> actions (N, 2)`` with ``name``
and ``description``, through the action map of the env it will run on.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np

import skimmer
from skimmer import controllers
from skimmer.rollout import rollout
from train import GRID_SEED, RESULTS, RUNS

NAMES = controllers.NAMES
CACHE = RESULTS / "baselines.json"  # committed, read only
RUN_CACHE = RUNS / "baselines.json"  # where new grid searches go


# --- the best constant action -----------------------------------------------------------------
def grid_search(env_id: str, episodes: int = 200, seed: int = GRID_SEED, verbose: bool = True) -> dict[str, Any]:
    """Best constant (q, p) by mean episode return on ``episodes`` held-out seeds."""
    am = skimmer.action_map(env_id)
    (q0, q1), _ = am.to_qp(np.array([[-1.0, -1.0], [1.0, -1.0]]))  # q range at p = p_min
    _, (p0, p1) = am.to_qp(np.array([[-1.0, -1.0], [-1.0, 1.0]]))  # p range at q = q_min
    q0, q1, p0, p1 = float(q0), float(q1), float(p0), float(p1)
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []

    def score(q: float, p: float) -> float:
        ep = rollout(env_id, controllers.Constant(q, p, am), episodes, seed)
        row = {
            "q": round(q, 4),
            "p": round(p, 4),
            "return": float(ep.ret.mean()),
            "success_rate": float(ep.success.mean()),
        }
        rows.append(row)
        if verbose:
            print(
                f"  q = {q:5.2f}  p = {p:4.2f}  return {row['return']:8.2f}  success {row['success_rate']:6.1%}",
                flush=True,
            )
        return float(row["return"])

    coarse = [(q, p) for q in np.arange(q0, q1 + 1e-9, 0.25) for p in np.linspace(p0, p1, 5)]
    best = max(coarse, key=lambda qp: score(*qp))
    fine = [
        (q, best[1])
        for q in np.arange(max(q0, best[0] - 0.25), min(q1, best[0] + 0.25) + 1e-9, 0.05)
        if not any(abs(r["q"] - q) < 1e-9 and abs(r["p"] - best[1]) < 1e-9 for r in rows)
    ]
    for qp in fine:
        score(*qp)
    top = max(rows, key=lambda r: float(r["return"]))
    return {
        "env_id": env_id,
        "q": top["q"],
        "p": top["p"],
        "return": top["return"],
        "success_rate": top["success_rate"],
        "criterion": "mean episode return",
        "episodes": episodes,
        "seeds": [seed, seed + episodes - 1],
        "grid": rows,
        "wall_s": time.perf_counter() - t0,
    }


def _read(path: Path) -> dict[str, Any]:
    return dict(json.loads(path.read_text())) if path.exists() else {}


def best_constant(env_id: str, cache: Optional[Path] = None, recompute: bool = False) -> dict[str, Any]:
    """The grid-search result for ``env_id``: from ``cache`` (default ``results/baselines.json``,
    then ``runs/baselines.json``); if neither has it (or ``recompute``), searched and written to
    ``runs/baselines.json`` (an explicit ``cache`` is where it is written instead)."""
    sources = [cache] if cache is not None else [CACHE, RUN_CACHE]
    if not recompute:
        for src in sources:
            data = _read(src)
            if env_id in data:
                return dict(data[env_id])
    out = cache if cache is not None else RUN_CACHE
    data = _read(out)
    data[env_id] = grid_search(env_id)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=1))
    return dict(data[env_id])


def make(
    name: str, env_id: str, seed: int = 0, cache: Optional[Path] = None, env_kwargs: Optional[dict[str, Any]] = None
) -> controllers.Controller:
    """The controller ``name`` for ``env_id`` (``constant``: the best constant action)."""
    if name == "constant":
        b = best_constant(env_id, cache)
        src = cache or (CACHE if env_id in _read(CACHE) else RUN_CACHE)
        return controllers.make(
            "constant", env_id, env_kwargs=env_kwargs, q=b["q"], p=b["p"], why=f"best constant by grid search, {src}"
        )
    return controllers.make(name, env_id, seed=seed, env_kwargs=env_kwargs)


def main(argv: Optional[list[str]] = None) -> None:
    ap = argparse.ArgumentParser(description="Grid search of the best constant action; writes runs/baselines.json")
    ap.add_argument("--env", nargs="+", default=["skimmer/Takeoff-v1", "skimmer/Skim-v1"])
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--cache", type=Path, default=RUN_CACHE, help="output JSON (default runs/baselines.json)")
    args = ap.parse_args(argv)
    data = _read(args.cache)
    for env_id in args.env:
        print(f"{env_id}: grid search over constant (q, p), {args.episodes} episodes each (seeds {GRID_SEED}+)")
        data[env_id] = grid_search(env_id, args.episodes)
        b = data[env_id]
        print(
            f"best: q = {b['q']}, p = {b['p']}, return {b['return']:.2f}, success {b['success_rate']:.1%} "
            f"({b['wall_s']:.0f} s)"
        )
    args.cache.parent.mkdir(parents=True, exist_ok=True)
    args.cache.write_text(json.dumps(data, indent=1))
    print(f"wrote {args.cache}")


if __name__ == "__main__":
    main()
