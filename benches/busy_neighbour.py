"""Batch steps at small and large N on 1 and 2 threads while another process keeps one core busy.

Issue 23.10 / 21.4: on a machine where another process (torch beside the env in training, say)
keeps a core busy, a batch on 2 threads must not be slower than on 1. This starts a busy loop in
a child process, then times `step` of `make_vec(id, N, threads=t)` for each N and t, interleaved
(round-robin over the cases, best of --rounds), and prints steps/s and the 2-vs-1 ratio. With
--compare PYTHON it runs the same cases under another interpreter (another build) in the same
rounds, so A and B share the machine's state.

    python benches/busy_neighbour.py --rounds 7 > results/bench/busy_neighbour.txt
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import subprocess
import sys

CASE = r"""
import json, sys, time
import numpy as np
import skimmer
env_id, n, threads, seconds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
vec = skimmer.make_vec(env_id, n, threads=threads)
vec.reset(seed=0)
a = np.full((n, 2), 0.3, np.float32)
for _ in range(10):
    vec.step(a)
steps, t0 = 0, time.perf_counter()
while time.perf_counter() - t0 < seconds:
    vec.step(a)
    steps += 1
print(json.dumps({"steps_per_s": steps / (time.perf_counter() - t0)}))
"""


def busy() -> None:
    while True:
        pass


def run_case(python: str, env_id: str, n: int, threads: int, seconds: float) -> float:
    out = subprocess.run(
        [python, "-c", CASE, env_id, str(n), str(threads), str(seconds)], capture_output=True, text=True, check=True
    ).stdout
    return float(json.loads(out)["steps_per_s"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="skimmer/Takeoff-v1")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 4, 16, 64, 256])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=0.5, help="timed stepping per case and round")
    ap.add_argument("--compare", metavar="PYTHON", help="another interpreter (build) to time in the same rounds")
    ap.add_argument("--no-neighbour", action="store_true", help="time without the busy loop")
    args = ap.parse_args()
    builds = {"this": sys.executable} | ({"other": args.compare} if args.compare else {})
    neighbour = None
    if not args.no_neighbour:
        neighbour = mp.get_context("spawn").Process(target=busy, daemon=True)
        neighbour.start()
    best: dict[tuple[str, int, int], float] = {}
    try:
        for _ in range(args.rounds):
            for n in args.sizes:
                for t in (1, 2):
                    for build, python in builds.items():
                        v = run_case(python, args.env, n, t, args.seconds)
                        key = (build, n, t)
                        best[key] = max(best.get(key, 0.0), v)
    finally:
        if neighbour is not None:
            neighbour.terminate()
    print(f"# {args.env}, busy neighbour: {not args.no_neighbour}, best of {args.rounds} rounds of {args.seconds} s,")
    print(f"# load average at the end: {os.getloadavg()[0]:.2f}; builds: {builds}")
    print("build  N      1 thread steps/s  2 threads steps/s  2 vs 1")
    for build in builds:
        for n in args.sizes:
            one, two = best[(build, n, 1)], best[(build, n, 2)]
            print(f"{build:6} {n:<6} {one:>16.0f}  {two:>17.0f}  {two / one:6.2f}")


if __name__ == "__main__":
    main()
