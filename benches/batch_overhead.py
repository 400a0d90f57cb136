"""What the Python-visible native batch costs over the Rust batch alone (a script, not a test).

Run: ``.venv/bin/python benches/batch_overhead.py [--rounds R] [--json OUT]``.

For Takeoff-v1 and Skim-v1 (random actions in [-1, 1], autoreset on), N ∈ {32, 256, 1024}, 1 and
2 threads, env-steps/s of

- ``rust``: the batch stepped in Rust alone (``cargo bench --bench core -- batch``),
- ``binding``: ``skimmer._core.BatchEnv.step`` from Python (actions in, every output array out),
- ``gymnasium``: :class:`skimmer.vector.SkimmerVectorEnv` (the binding plus gymnasium's info layout).

Each implementation steps 64 pre-drawn action arrays per repeat, best of 5 repeats, as the Rust
bench does. The rounds interleave the three (a shared machine's load drifts), and each figure is
the best over the rounds. It prints, per case, the Python-visible share of the Rust rate and the
2-thread / 1-thread scaling.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from skimmer import _core
from skimmer.vector import SkimmerVectorEnv

ROOT = Path(__file__).resolve().parents[1]
TASKS = ("takeoff", "skim")
SIZES = (32, 256, 1024)
THREADS = (1, 2)
STEPS, REPEATS = 64, 5


def rust_rates() -> dict[tuple[str, int, int], float]:
    """The Rust-only rows of ``cargo bench --bench core -- batch``."""
    out = subprocess.run(
        ["cargo", "bench", "-q", "--bench", "core", "--", "batch"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    rates = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[0] in TASKS:
            rates[(parts[0], int(parts[1]), int(parts[2]))] = float(parts[3])
    return rates


def best_rate(n: int, step: Callable[[np.ndarray], Any], actions: list[np.ndarray]) -> float:
    best = 0.0
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for a in actions:
            step(a)
        best = max(best, STEPS * n / (time.perf_counter() - t0))
    return best


def python_rates() -> dict[tuple[str, str, int, int], float]:
    rates = {}
    rng = np.random.default_rng(1)
    for task in TASKS:
        for n in SIZES:
            actions = [rng.uniform(-1.0, 1.0, size=(n, 2)) for _ in range(STEPS)]
            for threads in THREADS:
                raw = _core.BatchEnv(task, n, None, None, threads)
                raw.reset(0)
                rates[("binding", task, n, threads)] = best_rate(n, raw.step, actions)
                vec = SkimmerVectorEnv(n, task, threads=threads)
                vec.reset(seed=0)
                f32 = [a.astype(np.float32) for a in actions]
                rates[("gymnasium", task, n, threads)] = best_rate(n, vec.step, f32)
    return rates


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args()
    best: dict[tuple[str, str, int, int], float] = {}
    for _ in range(args.rounds):
        for (task, n, threads), r in rust_rates().items():
            key = ("rust", task, n, threads)
            best[key] = max(best.get(key, 0.0), r)
        for key, r in python_rates().items():
            best[key] = max(best.get(key, 0.0), r)
    print(f"{'task':>8} {'N':>5} {'thr':>3} {'rust':>9} {'binding':>9} {'gymnasium':>10} {'share':>6} {'2/1 thr':>7}")
    rows = []
    for task in TASKS:
        for n in SIZES:
            for threads in THREADS:
                r, b, g = (best[(impl, task, n, threads)] for impl in ("rust", "binding", "gymnasium"))
                scaling = g / best[("gymnasium", task, n, 1)]
                print(f"{task:>8} {n:>5} {threads:>3} {r:>9.0f} {b:>9.0f} {g:>10.0f} {g / r:>6.1%} {scaling:>7.2f}")
                rows.append({"task": task, "n_envs": n, "threads": threads, "rust": r, "binding": b, "gymnasium": g})
    if args.json:
        meta = {"cores": os.cpu_count(), "load_average": list(os.getloadavg()), "rounds": args.rounds}
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"machine": meta, "rows": rows}, indent=1) + "\n")
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
