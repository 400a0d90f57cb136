"""Soak test: ``python -m skimmer.soak [--wingbeats N] [--n-envs N] [--json OUT]``.

Random actions (including out-of-range values, which are clipped) over the native batched env
with adversarial starts (anywhere in [-1.2 H, H], |ẏ| up to 3·2πfH, ẋ up to 3 c_min, drawn per
episode), on both tasks alternately. Counts non-finite observations or rewards (must be 0),
Rust panics surfacing as RuntimeError (must be 0), and integrator-budget truncations with their
share. A script, not a test (CI runs a short version in tests/test_reliability.py).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

import skimmer


def soak(wingbeats: int, n_envs: int = 256, seed: int = 0, threads: int | None = None) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    c = skimmer.constants()
    H, V, C = c["H"], c["ydot_scale"], c["c_min"]
    stats: dict[str, Any] = {"wingbeats": 0, "episodes": 0, "non_finite": 0, "panics": 0,
                             "budget_truncations": 0, "per_task": {}}
    t0 = time.perf_counter()
    tasks = ["skimmer/Takeoff-v0", "skimmer/Skim-v0"]
    per_task = max(1, wingbeats // len(tasks))
    for k, env_id in enumerate(tasks):
        v = skimmer.make_vec(env_id, n_envs, threads=threads, autoreset_mode="same_step")
        done_beats = 0
        budget = 0
        episodes = 0
        while done_beats < per_task:
            opts = {"y": rng.uniform(-1.2 * H, H, n_envs), "ydot": rng.uniform(-3 * V, 3 * V, n_envs),
                    "xdot": rng.uniform(-C, 3 * C, n_envs)}
            obs, _ = v.reset(seed=int(seed + 7919 * k + done_beats), options=opts)
            for _ in range(50):  # a block of wingbeats per adversarial start (then re-drawn)
                a = rng.uniform(-1.5, 1.5, (n_envs, 2))
                try:
                    obs, rew, term, trunc, info = v.step(a)
                except RuntimeError:
                    stats["panics"] += 1
                    break
                done_beats += n_envs
                if not (np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))):
                    stats["non_finite"] += 1
                budget += int(np.sum(info["budget_exceeded"]))
                episodes += int(np.sum(term | trunc))
        stats["per_task"][env_id] = {"wingbeats": done_beats, "budget_truncations": budget, "episodes": episodes}
        stats["wingbeats"] += done_beats
        stats["budget_truncations"] += budget
        stats["episodes"] += episodes
    stats["wall_seconds"] = time.perf_counter() - t0
    stats["wingbeats_per_s"] = stats["wingbeats"] / stats["wall_seconds"]
    return stats


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description="skimmer soak test")
    ap.add_argument("--wingbeats", type=float, default=1e7)
    ap.add_argument("--n-envs", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    s = soak(int(args.wingbeats), args.n_envs, args.seed)
    print(json.dumps(s, indent=2))
    if args.json:
        args.json.write_text(json.dumps(s, indent=2))


if __name__ == "__main__":
    main()
