"""Wingbeats per second of one env through Python, at the task's default tolerance.

Run: `make bench` (or `.venv/bin/python benches/python_env.py`). A script, not a test.
Policies: constant maximal lift (Takeoff-v1), constant q = 2.5, p = 2 (Skim-v1).
"""

from __future__ import annotations

import functools
import json
import platform
import time
from typing import Any, Callable

import gymnasium as gym
import numpy as np

import skimmer
from skimmer import _core


def wingbeats_per_s(
    step: Callable[[np.ndarray], Any], reset: Callable[[], Any], action: np.ndarray, beats: int
) -> float:
    """``beats`` calls of ``step(action)`` (``reset()`` at each episode end) per second of wall time."""
    n = 0
    t0 = time.perf_counter()
    while n < beats:
        _, _, term, trunc, _ = step(action)
        n += 1
        if term or trunc:
            reset()
    return n / (time.perf_counter() - t0)


def bench_core(task: str, action: np.ndarray, beats: int) -> float:
    env = _core.Env(task)
    env.reset(0)
    return wingbeats_per_s(env.step, functools.partial(env.reset, None), action, beats)


def bench_gym(env_id: str, action: np.ndarray, beats: int) -> float:
    env = gym.make(env_id)
    env.reset(seed=0)
    return wingbeats_per_s(env.step, env.reset, action, beats)


def main() -> None:
    rows = []
    cases = [
        ("takeoff", "skimmer/Takeoff-v1", np.array([1.0, -1.0], dtype=np.float32)),
        ("skim", "skimmer/Skim-v1", np.array([2.5 / 2.0 - 1.0, 1.0], dtype=np.float32)),
    ]
    for task, env_id, a in cases:
        rtol = gym.make(env_id).unwrapped.config["solver"]["rtol"]
        rows.append(
            {"task": task, "rtol": rtol, "api": "_core.Env.step", "wingbeats_per_s": bench_core(task, a, 20000)}
        )
        rows.append(
            {
                "task": task,
                "rtol": rtol,
                "api": "gymnasium.make(...).step",
                "wingbeats_per_s": bench_gym(env_id, a, 20000),
            }
        )
    print(
        f"skimmer {skimmer.__version__}, {platform.processor() or platform.machine()}, Python {platform.python_version()}"
    )
    print(f"{'task':8} {'rtol':>6} {'api':28} {'wingbeats/s':>12}")
    for r in rows:
        print(f"{r['task']:8} {r['rtol']:6.0e} {r['api']:28} {r['wingbeats_per_s']:12.0f}")
    with open("benches/python_env.json", "w") as fh:
        json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
