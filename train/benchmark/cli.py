"""``python -m train.benchmark``: the command line (see the package doc)."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any, Optional

from skimmer import learners
from train import ROOT, RUNS, files
from train.benchmark.collect import check_reproduction, read_meta, report
from train.benchmark.jobs import run_jobs
from train.benchmark.suite import (
    DEFAULT_SUITE,
    LOCK,
    META,
    QUICK_SUITE,
    MixedLibs,
    NothingToReport,
    load_suite,
    plan_jobs,
    with_agent,
)


def main(argv: Optional[list[str]] = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(
        prog="python -m train.benchmark", description=str(sys.modules["train.benchmark"].__doc__).splitlines()[0]
    )
    ap.add_argument("--suite", type=Path, default=None, help=f"suite YAML (default {DEFAULT_SUITE.relative_to(ROOT)})")
    ap.add_argument("--quick", action="store_true", help=f"the quick suite ({QUICK_SUITE.relative_to(ROOT)})")
    ap.add_argument("--out", type=Path, default=None, help="output folder (default runs/benchmark[_quick])")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel processes (default: the cores)")
    ap.add_argument("--ray", default=None, metavar="ADDRESS", help="run each run as a Ray task ('local': a local Ray)")
    ap.add_argument("--report", type=Path, default=None, metavar="OUT", help="only aggregate OUT's records")
    ap.add_argument("--docs", type=Path, default=None, help="also write the leaderboard into this markdown file")
    ap.add_argument("--only", nargs="*", default=None, help="run only jobs whose id contains one of these")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--no-report", action="store_true", help="run only; aggregate later with --report OUT")
    ap.add_argument("--reps", type=int, default=2000, help="bootstrap resamples")
    ap.add_argument("--seed-offset", type=int, default=0, help="train with seeds K, K+1, … (a re-run with new seeds)")
    ap.add_argument(
        "--lib",
        choices=learners.LIBS,
        default=None,
        help="learner library of the algorithms that do not name their own: sb3 (the reference) or sbx "
        "(default: the suite's lib, else sb3)",
    )
    ap.add_argument(
        "--agent",
        default=None,
        metavar="MODULE:FACTORY",
        help="run this agent (train.benchmark.submission's interface and rules) in place of the suite's algorithms",
    )
    ap.add_argument("--agent-name", default=None, help="the agent's name in records (default: the factory's)")
    ap.add_argument(
        "--verify",
        action="store_true",
        help="after the report, recompute the aggregate from the records (train.benchmark.verify; always with --quick)",
    )
    ap.add_argument(
        "--check-against",
        type=Path,
        default=None,
        metavar="RESULTS",
        help="after the report, check each cell's IQM against RESULTS/aggregate.json's interval",
    )
    args = ap.parse_args(argv)
    cmd = "python -m train.benchmark " + " ".join(sys.argv[1:] if argv is None else argv)
    if args.report is not None:
        from train.benchmark import stats as bench_stats

        why = bench_stats.unusable()
        if why:
            raise SystemExit(f"rliable cannot be used here ({why}); run the report with the main venv (.venv)")
        agg = _report(args.report, args.docs, plots=not args.no_plots, reps=args.reps)
        print(f"wrote {args.report / 'aggregate.json'}, {args.report / 'leaderboard.md'}")
        return agg
    suite_path = args.suite or (QUICK_SUITE if args.quick else DEFAULT_SUITE)
    suite = load_suite(suite_path)
    if args.lib is not None:
        suite["lib"] = args.lib
    if args.agent is not None:
        suite = with_agent(suite, args.agent, args.agent_name)
    out = args.out or (RUNS / ("benchmark_quick" if args.quick else "benchmark"))
    try:
        with files.exclusive_lock(out, LOCK):  # two runs on one folder would run (and write) each job twice
            if args.quick:
                _fresh(out)
            return _suite(args, suite, Path(suite_path), out, cmd)
    except files.Busy as e:
        raise SystemExit(f"train.benchmark: {e}") from None


def _report(out: Path, docs: Optional[Path], **kw: Any) -> dict[str, Any]:
    try:
        return report(out, docs, **kw)
    except (NothingToReport, MixedLibs) as e:
        raise SystemExit(f"train.benchmark: {e}") from None


def _record_invocation(out: Path, info: dict[str, Any], invocation: dict[str, Any]) -> None:
    """Adds this invocation to ``out/benchmark.json`` (``info``: the suite, where it is, the jobs)."""
    from train.benchmark.run import machine, versions

    meta = read_meta(out, set_aside=True) or {"invocations": []}
    meta.update(info)
    meta.setdefault("invocations", []).append(
        {
            **invocation,
            "machine": machine(),
            "versions": versions(),
            "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
        }
    )
    files.write_json(out / META, meta, indent=1, default=str)


def _suite(args: argparse.Namespace, suite: dict[str, Any], suite_path: Path, out: Path, cmd: str) -> dict[str, Any]:
    """Runs ``suite`` into ``out`` (whose lock the caller holds), then its report."""
    jobs = plan_jobs(suite, out, args.jobs, args.seed_offset)
    if args.only:
        jobs = [j for j in jobs if any(s in j["id"] for s in args.only)]
    for lib in sorted({str(j["lib"]) for j in jobs if j["kind"] == "train"} - {"agent"}):
        why = learners.unavailable(lib)
        if why:
            raise SystemExit(f"train.benchmark: {why}")
    t0 = time.perf_counter()
    counts = run_jobs(jobs, args.jobs, args.ray)
    wall = time.perf_counter() - t0
    try:
        shown = str(suite_path.resolve().relative_to(ROOT))
    except ValueError:  # a suite outside the repository
        shown = str(suite_path)
    info = {"suite": suite, "suite_path": shown, "out": str(out), "jobs": args.jobs, "ray": args.ray}
    _record_invocation(out, info, {"command": cmd, "wall_s": wall, **counts})
    print(
        f"{counts['done']} runs done, {counts['skipped']} skipped (finished before), {counts['failed']} failed, "
        f"{wall:.0f} s"
    )
    from train.benchmark import stats as bench_stats

    why = None if args.no_report else bench_stats.unusable()
    if args.no_report or why:
        if why:
            print(
                f"rliable cannot be used here ({why}); aggregate with the main venv: "
                f".venv/bin/python -m train.benchmark --report {out}"
            )
        _fail_on_failed_runs(counts)
        return {"counts": counts}
    agg = _report(out, args.docs, plots=not args.no_plots, reps=args.reps, command=cmd)
    agg["counts"] = counts
    print(f"wrote {out / 'aggregate.json'}, {out / 'leaderboard.md'}")
    if args.check_against is not None:
        agg["reproduction"] = _check_against(agg, args.check_against, out)
    _fail_on_failed_runs(counts)
    if args.quick or args.verify:
        _verify(out)
    return agg


def _verify(out: Path) -> None:
    """The aggregate recomputed from the records without ``bench_stats`` (:mod:`train.benchmark.verify`);
    exit status 1 on any mismatch."""
    from train.benchmark.verify import verify

    problems = verify(out)
    for p in problems:
        print(f"bench_verify: {p}", file=sys.stderr)
    if problems:
        raise SystemExit(f"train.benchmark: {out / 'aggregate.json'} disagrees with its records ({len(problems)})")
    print(f"checked {out / 'aggregate.json'} against its records: they agree")


def _fresh(out: Path) -> None:
    """``--quick`` is a check, so it trains every run: an output folder that holds records already
    (a second ``--quick`` into it would train nothing) is refused."""
    held = [p for sub in ("runs", "reference") for p in (out / sub).glob("*.json")] if out.exists() else []
    if held:
        raise SystemExit(
            f"train.benchmark --quick: {out} holds {len(held)} records already, and --quick trains every run "
            "afresh: remove the folder or pass another --out (a plain --suite run resumes instead)"
        )


def _fail_on_failed_runs(counts: dict[str, int]) -> None:
    """A suite with a failed run fails (exit status 1), once the others are run and reported."""
    if counts["failed"]:
        total = sum(counts.values())
        raise SystemExit(
            f"train.benchmark: {counts['failed']} of {total} runs failed (the FAILED lines above); "
            "re-run to retry them (finished runs are skipped)"
        )


def _check_against(agg: dict[str, Any], results: Path, out: Path) -> list[dict[str, Any]]:
    rows = check_reproduction(agg, json.loads((results / "aggregate.json").read_text()))
    files.write_json(out / "reproduction.json", rows, indent=1)
    for r in rows:
        lo, hi = r["committed_ci95"]
        print(
            f"{r['level']} {r['algo']}: IQM {r['iqm']:.3f} (n={r['runs']}) against {r['committed_iqm']:.3f} "
            f"[{lo:.3f}, {hi:.3f}] (n={r['committed_runs']}): {'inside' if r['inside'] else 'OUTSIDE'}"
        )
    return rows
