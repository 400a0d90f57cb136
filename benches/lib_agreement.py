"""Do two learner libraries learn the same? Compares the training records of two benchmark out dirs.

Issue 21.3: sbx-rl's JAX PPO and SAC against SB3's, each run evaluated on the same 1000
held-out episodes. For every (level, algorithm) present in both dirs it prints, per library, the
seeds, the success rate and mean return of each run's final evaluation (min, median, max over
seeds), and the CPU-seconds per run; then whether every sbx run's return lies inside SB3's seed
range and whether the median does, and the CPU ratio. It reads only what is there, so a suite
still running (or stopped part-way) gives the cells it has finished.

    python benches/lib_agreement.py runs/benchmark_agree_sb3 runs/benchmark_agree_sbx
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import defaultdict
from pathlib import Path
from typing import Any


def records(out: Path) -> dict[tuple[str, str], list[dict[str, Any]]]:
    cells: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for f in sorted((out / "runs").glob("*.json")):
        try:
            r = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(r, dict) and r.get("kind") == "train":
            cells[(r["level"], r["algo"])].append(r)
    return cells


def spread(xs: list[float]) -> str:
    return f"{min(xs):9.3f} {statistics.median(xs):9.3f} {max(xs):9.3f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("reference", type=Path, help="out dir of the reference library's runs (SB3)")
    ap.add_argument("other", type=Path, help="out dir of the other library's runs (sbx)")
    args = ap.parse_args()
    ref, other = records(args.reference), records(args.other)
    print(f"# reference: {args.reference}   other: {args.other}")
    print("# per run: its evaluated policy (the record's eval_protocol) on the held-out episodes;")
    print("# min / median / max over seeds")
    for key in sorted(set(ref) & set(other)):
        level, algo = key
        print(f"\n{level} {algo}")
        rows = {}
        for name, cell in (("reference", ref[key]), ("other", other[key])):
            libs = sorted({r.get("lib", "sb3") for r in cell})
            ret = [r["metrics"]["return_mean"] for r in cell]
            succ = [r["metrics"]["success_rate"] for r in cell]
            cpu = [r["cpu_s"] for r in cell]
            eps = sorted({r["metrics"]["episodes"] for r in cell})
            models = sorted({str(r.get("eval_protocol", {}).get("model", "?")) for r in cell})
            rows[name] = (ret, cpu)
            print(
                f"  {name:9} lib {','.join(libs):4} seeds {len(cell):2} episodes {eps}  return {spread(ret)}"
                f"   success {spread(succ)}   cpu_s/run {statistics.mean(cpu):7.1f}   evaluated: {'; '.join(models)}"
            )
        (r_ret, r_cpu), (o_ret, o_cpu) = rows["reference"], rows["other"]
        lo, hi = min(r_ret), max(r_ret)
        inside = sum(lo <= x <= hi for x in o_ret)
        med = statistics.median(o_ret)
        print(
            f"  other's runs inside the reference's seed range [{lo:.3f}, {hi:.3f}]: {inside} of {len(o_ret)};"
            f" its median {med:.3f} {'inside' if lo <= med <= hi else 'OUTSIDE'};"
            f" CPU per run other / reference: {statistics.mean(o_cpu) / statistics.mean(r_cpu):.2f}"
        )


if __name__ == "__main__":
    main()
