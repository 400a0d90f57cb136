"""Work-precision diagram: error against a tight reference versus cost per wingbeat, over
rtol 1e-4 … 1e-12, one line per solver (the way ODE benchmark suites compare solvers).

Run: ``make bench`` (or ``.venv/bin/python benches/work_precision.py [--out DIR] [--quick]``).
A script, not a test. Writes ``DIR/work_precision.json`` and ``DIR/work_precision.png``
(default ``runs/bench``).

Cases (4 legs, p = 1, from y = −H/2, the open-loop setting of ``cargo bench --bench core``):
q = 0.9 (periodic), q = 1.5 and q = 2.5 (the chaotic belt). The error is the largest scaled
deviation (y/H, ẏ/2πfH, ẋ/c_min, x/1 mm) over the states at the first ``BEATS`` wingbeat ends,
against the independent scipy oracle (``tests/oracle.py``, DOP853 restarted at every event) at
rtol 1e-13. Chaos amplifies every difference by ~e^(λt); over a few wingbeats the amplification
is modest, so the error still reflects the integrator. Solvers:

- ``skimmer`` — the Rust core (the envs' and ``simulate``'s integrator);
- ``scipy DOP853 (oracle)`` — the oracle itself at the same rtols, for scale;
- ``skimmer (session-start build)`` (``--baseline-label``) — only when ``--baseline-python``
  names a Python whose ``skimmer`` is another build (e.g. a venv with the wheel of an older
  commit, such as the last v0 build for the v0-against-v1 diagram).

Cost: wall time per wingbeat (best of several repeats, one core) and right-hand-side
evaluations per wingbeat.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import skimmer  # noqa: E402
from oracle import simulate_oracle  # noqa: E402

RTOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
QS = (0.9, 1.5, 2.5)
BEATS = 6


def scaled_error(run: dict[str, Any], ref: dict[str, Any]) -> float:
    c = skimmer.constants()
    scales = {"y": c["H"], "ydot": c["ydot_scale"], "xdot": c["c_min"], "x": 1e-3}
    return max(float(np.max(np.abs(np.asarray(run[k]) - np.asarray(ref[k])) / s)) for k, s in scales.items())


def timed(fn: Any, repeats: int) -> tuple[float, Any]:
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def core_line(q: float, y0: float, ref: dict[str, Any], repeats: int) -> list[dict[str, float]]:
    rows = []
    for rtol in RTOLS:
        # time many wingbeats (the core is fast), measure the error on the first BEATS
        n_time = 2000
        dt, r = timed(lambda: skimmer.simulate(q, 1.0, n_time, y0=y0, rtol=rtol), repeats)
        short = {k: np.asarray(v)[: BEATS + 1] for k, v in r.items() if k in ("t", "x", "xdot", "y", "ydot")}
        rows.append(
            {
                "rtol": rtol,
                "error": scaled_error(short, ref),
                "seconds_per_wingbeat": dt / n_time,
                "rhs_per_wingbeat": r["stats"]["rhs_evals"] / n_time,
            }
        )
    return rows


def oracle_line(q: float, y0: float, ref: dict[str, Any], rtols: tuple[float, ...]) -> list[dict[str, float]]:
    rows = []
    for rtol in rtols:
        dt, r = timed(lambda: simulate_oracle(q, 1.0, BEATS, y0=y0, rtol=rtol), 1)
        rows.append(
            {
                "rtol": rtol,
                "error": scaled_error(r, ref),
                "seconds_per_wingbeat": dt / BEATS,
                "rhs_per_wingbeat": float("nan"),
            }
        )
    return rows


def baseline_line(python: str, q: float, y0: float, ref: dict[str, Any]) -> list[dict[str, float]]:
    """The same measurement in another interpreter (another build of skimmer)."""
    code = (
        "import json, sys, time, skimmer\n"
        f"rows = []\nfor rtol in {list(RTOLS)!r}:\n"
        "    best = 1e9\n"
        "    for _ in range(3):\n"
        "        t0 = time.perf_counter()\n"
        f"        r = skimmer.simulate({q}, 1.0, 2000, y0={y0!r}, rtol=rtol)\n"
        "        best = min(best, time.perf_counter() - t0)\n"
        f"    rows.append({{'rtol': rtol, 'seconds': best, 'rhs': r['stats']['rhs_evals'],"
        f" 'run': {{k: list(map(float, r[k][:{BEATS + 1}])) for k in ('t', 'x', 'xdot', 'y', 'ydot')}}}})\n"
        "json.dump(rows, sys.stdout)\n"
    )
    out = json.loads(subprocess.run([python, "-c", code], check=True, capture_output=True, text=True).stdout)
    return [
        {
            "rtol": o["rtol"],
            "error": scaled_error(o["run"], ref),
            "seconds_per_wingbeat": o["seconds"] / 2000,
            "rhs_per_wingbeat": o["rhs"] / 2000,
        }
        for o in out
    ]


def plot(data: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, len(data["cases"]), figsize=(4.2 * len(data["cases"]), 3.8), sharey=True)
    for ax, case in zip(np.atleast_1d(axs), data["cases"]):
        for k, (name, rows) in enumerate(case["solvers"].items()):
            x = [r["seconds_per_wingbeat"] * 1e6 for r in rows]
            y = [max(r["error"], 1e-16) for r in rows]
            ax.loglog(x, y, "o-", label=name, ms=4)
            if k:  # the rtol labels on the first line only: the lines lie close, their labels overlapped
                continue
            for r, xi, yi in zip(rows, x, y):
                if r["rtol"] in (1e-4, 1e-6, 1e-8, 1e-10, 1e-12):
                    ax.annotate(f"{r['rtol']:.0e}", (xi, yi), fontsize=6, textcoords="offset points", xytext=(-26, -3))
        lo = min(r["seconds_per_wingbeat"] * 1e6 for rows in case["solvers"].values() for r in rows)
        ax.set_xlim(left=lo / 2.5)  # room for the labels left of the first points
        ax.set_title(f"q = {case['q']} ({'periodic' if case['q'] < 1 else 'chaotic belt'})", fontsize=10)
        ax.set_xlabel("µs per wingbeat (one core)")
        ax.grid(True, which="both", alpha=0.3)
    np.atleast_1d(axs)[0].set_ylabel(f"max scaled error over {BEATS} wingbeats")
    np.atleast_1d(axs)[0].legend(fontsize=7)
    fig.suptitle(
        "work-precision: error vs cost (labels: the first line's rtol); reference: scipy DOP853 oracle at rtol 1e-13",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    fig.savefig(path.with_suffix(".pdf"))
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "bench")
    ap.add_argument("--quick", action="store_true", help="one case, fewer oracle points")
    ap.add_argument("--baseline-python", help="a Python whose skimmer is another build, for a second core line")
    ap.add_argument("--label", default="skimmer", help="this build's line")
    ap.add_argument("--baseline-label", default="skimmer (session-start build)", help="the other build's line")
    ap.add_argument("--replot", action="store_true", help="only redraw OUT/work_precision.json's figure")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.replot:
        done: dict[str, Any] = json.loads((args.out / "work_precision.json").read_text())
        plot(done, args.out / "work_precision.png")
        return done
    c = skimmer.constants()
    y0 = -0.5 * c["H"]
    qs = QS[1:2] if args.quick else QS
    oracle_rtols = (1e-4, 1e-6, 1e-8) if args.quick else (1e-4, 1e-6, 1e-8, 1e-10)
    data: dict[str, Any] = {"beats": BEATS, "y0": y0, "p": 1.0, "reference": "oracle DOP853 rtol 1e-13", "cases": []}
    for q in qs:
        ref = simulate_oracle(q, 1.0, BEATS, y0=y0, rtol=1e-13)
        solvers = {args.label: core_line(q, y0, ref, 2 if args.quick else 5)}
        if args.baseline_python:
            solvers[args.baseline_label] = baseline_line(args.baseline_python, q, y0, ref)
        solvers["scipy DOP853 (oracle)"] = oracle_line(q, y0, ref, oracle_rtols)
        data["cases"].append({"q": q, "solvers": solvers})
        for name, rows in solvers.items():
            for r in rows:
                print(
                    f"q={q:<4} {name:<30} rtol {r['rtol']:.0e}  error {r['error']:.2e}  "
                    f"{r['seconds_per_wingbeat'] * 1e6:9.2f} µs/wb  rhs/wb {r['rhs_per_wingbeat']:.1f}",
                    flush=True,
                )
    (args.out / "work_precision.json").write_text(json.dumps(data, indent=1))
    plot(data, args.out / "work_precision.png")
    print(f"wrote {args.out / 'work_precision.json'} and work_precision.png")
    return data


if __name__ == "__main__":
    main()
