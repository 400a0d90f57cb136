"""Throughput and accuracy benchmark: ``python benches/throughput.py [--quick] [--json OUT]``.

Same task (Skim-v1, 4 legs), same tolerance (the task default, rtol 1e-6), same constant action
(q = 2.5, p = 1: the chaotic belt, no take-off) for every implementation; wingbeat-steps/s:

1. the independent scipy oracle (``tests/oracle.py``: numpy + ``solve_ivp`` DOP853 with events),
2. the Rust env stepped one call at a time from Python (``skimmer._core.Env``),
3. gymnasium ``SyncVectorEnv`` and SB3 ``DummyVecEnv`` / ``SubprocVecEnv`` over the single env,
4. the native batch (``skimmer.make_vec``) at 1 and 2 threads, N ∈ {1, 8, 64, 256, 1024}.

Then the accuracy of each tolerance: the state error after 20 wingbeats in a periodic regime
(q = 0.9, from y = −H/2) against an rtol = 1e-12 run, scaled by H, 2πfH, c_min and 1 mm.
A script, not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np

import skimmer
from skimmer import _core

Q, P = 2.5, 1.0
ACTION = np.array([Q / 2.0 - 1.0, P / 1.0 - 1.0], dtype=np.float32)  # Skim-v1: q in [0, 4], p in [0, 2]


def timed(fn: Callable[[], int], min_seconds: float) -> float:
    """Calls fn (which returns wingbeats done) until min_seconds pass; wingbeats per second."""
    n = 0
    t0 = time.perf_counter()
    while True:
        n += fn()
        dt = time.perf_counter() - t0
        if dt >= min_seconds:
            return n / dt


def bench_oracle(min_s: float) -> float:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from oracle import OracleEnv  # type: ignore[import-not-found]

    c = skimmer.constants()
    env = OracleEnv(legs=4, rtol=1e-6)
    env.reset(c["rest_height"], 0.0, 0.0)

    def run() -> int:
        for _ in range(5):
            env.step(Q, P)
        return 5

    return timed(run, min_s)


def bench_core(min_s: float) -> float:
    env = _core.Env("skim")
    env.reset(0)

    def run() -> int:
        for _ in range(200):
            _, _, te, tr, _ = env.step(ACTION)
            if te or tr:
                env.reset(None)
        return 200

    return timed(run, min_s)


def bench_vec(make: Callable[[], Any], n: int, min_s: float, sb3: bool) -> float:
    venv = make()
    venv.reset() if sb3 else venv.reset(seed=0)
    acts = np.tile(ACTION, (n, 1))
    steps = max(1, 2000 // n)

    def run() -> int:
        for _ in range(steps):
            venv.step(acts)
        return steps * n

    try:
        return timed(run, min_s)
    finally:
        venv.close()


def accuracy() -> list[dict[str, Any]]:
    c = skimmer.constants()
    y0 = -0.5 * c["H"]
    ref = skimmer.simulate(0.9, 1.0, 20, y0=y0, rtol=1e-12)
    rows = []
    for rtol in (1e-4, 1e-6, 1e-8, 1e-10):
        t0 = time.perf_counter()
        r = skimmer.simulate(0.9, 1.0, 20, y0=y0, rtol=rtol)
        dt = time.perf_counter() - t0
        err = max(
            abs(r["y"][-1] - ref["y"][-1]) / c["H"],
            abs(r["ydot"][-1] - ref["ydot"][-1]) / c["ydot_scale"],
            abs(r["xdot"][-1] - ref["xdot"][-1]) / c["c_min"],
            abs(r["x"][-1] - ref["x"][-1]) / 1e-3,
        )
        rows.append(
            {
                "rtol": rtol,
                "scaled_error_after_20_beats": err,
                "rhs_evals_per_beat": r["stats"]["rhs_evals"] / 20,
                "seconds": dt,
            }
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description="skimmer throughput benchmark")
    ap.add_argument("--quick", action="store_true", help="short timings, N up to 64 (smoke run)")
    ap.add_argument("--json", type=Path, default=Path("benches/bench.json"))
    args = ap.parse_args(argv)
    min_s = 0.2 if args.quick else 1.5
    ns = [1, 8, 64] if args.quick else [1, 8, 64, 256, 1024]
    rows: list[dict[str, Any]] = []

    def add(impl: str, n: int, threads: int | None, rate: float | None) -> None:
        rows.append({"impl": impl, "n_envs": n, "threads": threads, "wingbeats_per_s": rate})
        shown = "—" if rate is None else f"{rate:,.0f}"
        print(f"{impl:34} {n:>6} {threads if threads else '':>7} {shown:>14}", flush=True)

    print(
        f"skimmer {skimmer.__version__} · {platform.machine()} · {os.cpu_count()} cores · Python {platform.python_version()}"
    )
    print("Skim-v1, rtol 1e-6, constant q = 2.5, p = 1\n")
    print(f"{'implementation':34} {'N':>6} {'threads':>7} {'wingbeats/s':>14}")
    add("scipy oracle (solve_ivp DOP853)", 1, 1, bench_oracle(min_s))
    add("Rust env, one call at a time", 1, 1, bench_core(min_s))
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    for n in [8] if args.quick else [8, 64]:
        add(
            "gymnasium SyncVectorEnv",
            n,
            1,
            bench_vec(
                lambda: gym.vector.SyncVectorEnv([lambda: gym.make("skimmer/Skim-v1") for _ in range(n)]),
                n,
                min_s,
                False,
            ),
        )
        add(
            "SB3 DummyVecEnv",
            n,
            1,
            bench_vec(lambda: DummyVecEnv([lambda: gym.make("skimmer/Skim-v1") for _ in range(n)]), n, min_s, True),
        )
    for n in [2, 8]:
        add(
            "SB3 SubprocVecEnv (forkserver)",
            n,
            2,
            bench_vec(
                lambda: SubprocVecEnv(
                    [lambda: gym.make("skimmer/Skim-v1") for _ in range(n)], start_method="forkserver"
                ),
                n,
                min_s,
                True,
            ),
        )
    for threads in (1, 2):
        for n in ns:
            add(
                "native batch (skimmer.make_vec)",
                n,
                threads,
                bench_vec(lambda: skimmer.make_vec("skimmer/Skim-v1", n, threads=threads), n, min_s, False),
            )
    acc = accuracy()
    print("\naccuracy (q = 0.9, periodic, 20 wingbeats, vs rtol 1e-12; scaled by H, 2πfH, c_min, 1 mm)")
    print(f"{'rtol':>8} {'max scaled error':>18} {'RHS evals/wingbeat':>20}")
    for a in acc:
        print(f"{a['rtol']:8.0e} {a['scaled_error_after_20_beats']:18.2e} {a['rhs_evals_per_beat']:20.1f}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(
        json.dumps(
            {
                "machine": {"arch": platform.machine(), "cores": os.cpu_count(), "load_average": os.getloadavg()},
                "throughput": rows,
                "accuracy": acc,
            },
            indent=2,
        )
    )
    print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
