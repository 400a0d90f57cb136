"""How much could stepping a batch's envs in lockstep pairs gain? (a script, not a test; issue 21.2)

    python benches/lockstep_bound.py --runs 5 > results/bench/lockstep_pairs.txt

Lockstep pairs step two envs' integrations stage by stage, side by side, so that the core overlaps
their two dependent chains (``cargo bench --bench lanes``: the kernel's speed-up g at two lanes).
A pair costs the evaluations of its busier env: the other lane idles until both finish their
wingbeat. This script measures, in one run and best of ``--runs``:

1. ``g``: the lanes kernel's two-lane speed-up (``cargo bench --bench lanes``);
2. the pairs' efficiency ``e`` = Σ evaluations / (2 Σ max over the pair), from the ``rhs_evals`` of
   every env of a batch of 256 under uniform random actions (Takeoff-v1, Skim-v1, 400 steps);

and prints the upper bound ``g × e`` on the whole batch step's gain for pairs fixed for a wingbeat:
it holds with lane management free and even if every nanosecond of a step were the kernel's. (Lanes
refilled with the next env as soon as theirs finishes would idle less; their bound is ``g`` alone,
which these measurements do not bring below the target: that design needs a prototype.)
"""

from __future__ import annotations

import argparse
import re
import subprocess
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def cargo(*args: str) -> str:
    r = subprocess.run(
        ["cargo", "bench", "--locked", "-q", *args], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return r.stdout


def lanes() -> tuple[float, float]:
    """ns per lane-step at 1 and 2 lanes."""
    rows = {
        int(m[1]): float(m[2]) for m in re.finditer(r"^\s*(\d)\s+([\d.]+)\s+[\d.]+x$", cargo("--bench", "lanes"), re.M)
    }
    return rows[1], rows[2]


def efficiency(env_id: str, n: int = 256, steps: int = 400) -> tuple[float, float]:
    import skimmer

    rng = np.random.default_rng(0)
    v = skimmer.make_vec(env_id, n, seed=0, threads=1)
    v.reset(seed=0)
    ev = []
    for _ in range(steps):
        _, _, _, _, info = v.step(rng.uniform(-1.0, 1.0, (n, 2)).astype(np.float32))
        ev.append(np.asarray(info["rhs_evals"], dtype=np.float64))
    e = np.array(ev)
    pair = np.maximum(e[:, 0::2], e[:, 1::2])
    return float(e.sum() / (2.0 * pair.sum())), float(e.mean())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    one, two = [], []
    for _ in range(args.runs):
        a, b = lanes()
        one.append(a)
        two.append(b)
    g = max(x / y for x, y in zip(one, two))  # the best run's: the bound is an upper one
    print(
        f"lanes kernel, {args.runs} runs: 1 lane {min(one):.1f}-{max(one):.1f} ns, "
        f"2 lanes {min(two):.1f}-{max(two):.1f} ns per lane-step; best two-lane speed-up g = {g:.3f}"
    )
    for env_id in ("skimmer/Takeoff-v1", "skimmer/Skim-v1"):
        e, mean = efficiency(env_id)
        print(
            f"{env_id}, N = 256, random actions: {mean:.1f} evaluations per env-step; "
            f"pairs' efficiency e = {e:.3f}; bound for lockstep pairs g*e = {g * e:.3f}x"
        )


if __name__ == "__main__":
    main()
