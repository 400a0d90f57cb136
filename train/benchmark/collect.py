"""Reading a folder's records back into the report: aggregate, leaderboard, plots; the checks
that keep one report honest (one library per algorithm, a reproduction within its intervals)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any, Optional, Sequence

from train import ROOT, files
from train.benchmark import normalization
from train.benchmark.jobs import load_record, record_section
from train.benchmark.suite import META, DamagedRecord, EmptyAggregate, MixedLibs, NothingToReport, record_lib


def _missing(rec: dict[str, Any], kind: str) -> list[str]:
    """What the report reads of a ``kind`` record that ``rec`` lacks."""
    keys = ["algo", "level", "task", "wall_s"]
    if kind == "train":
        keys += ["seed", "training_steps"]
    elif rec.get("algo") == "planner":
        keys.append("ms_per_decision")
    metrics = record_section(rec, "metrics")
    numbers = ("return_mean", "success_rate", "episodes")
    return [k for k in keys if k not in rec] + [
        f"metrics.{k}" for k in numbers if not isinstance(metrics.get(k), (int, float))
    ]


def _read(folder: Path, kind: str) -> list[dict[str, Any]]:
    """The records of ``folder`` that a report can use; a damaged one is left out, with a warning."""
    records = []
    for path in sorted(folder.glob("*.json")) if folder.exists() else []:
        try:
            rec = load_record(path)
            missing = _missing(rec, kind)
            if missing:
                raise DamagedRecord(f"no {', '.join(missing)}")
        except DamagedRecord as e:
            print(f"skipping damaged record {path}: {e}", file=sys.stderr)
            continue
        records.append(rec)
    return records


def read_meta(out: Path, set_aside: bool = False) -> dict[str, Any]:
    """``out/benchmark.json`` (``{}`` where missing). A damaged one is reported and read as ``{}``;
    with ``set_aside`` (a suite run, which writes a new one) it is first renamed to
    ``benchmark.json.damaged``, so its history is kept for whoever wants to mend it."""
    path = out / META
    if not path.exists():
        return {}
    try:
        meta = load_record(path)
        if not isinstance(meta.get("invocations", []), list):
            raise DamagedRecord("its 'invocations' is not a list")
        return meta
    except DamagedRecord as e:
        why = f"damaged {path} ({e})"
    if set_aside:
        aside = path.with_name(META + ".damaged")
        os.replace(path, aside)
        why += f"; moved to {aside}, the invocation history starts again"
    print(f"warning: {why}", file=sys.stderr)
    return {}


def constants_path(suite: dict[str, Any]) -> Path:
    """The normalization constants file a suite names (``normalization:``, relative to the
    checkout), or :data:`train.benchmark.normalization.CONSTANTS`."""
    name = suite.get("normalization")
    return (ROOT / str(name)) if name else normalization.CONSTANTS


def report(
    out: Path, docs: Optional[Path] = None, plots: bool = True, reps: int = 2000, command: Optional[str] = None
) -> dict[str, Any]:
    """Aggregates ``out``'s records (rliable), writes ``aggregate.json``, the plots and
    ``leaderboard.md``; with ``docs``, also replaces the leaderboard block of that markdown file."""
    from train.benchmark import leaderboard as bench_report
    from train.benchmark import stats as bench_stats

    runs, refs = _read(out / "runs", "train"), _read(out / "reference", "reference")
    check_one_lib_per_algo(runs)
    if not runs and not refs:
        kept = f"; {docs} is left as it is" if docs is not None else ""
        raise NothingToReport(f"no usable record in {out / 'runs'} or {out / 'reference'}: nothing to report{kept}")
    meta = read_meta(out)
    constants = normalization.load_constants(constants_path(dict(meta.get("suite") or {})))
    agg = bench_stats.aggregate(runs, constants, out, reps=reps, plots=plots)
    if not agg["per_level"] and not agg["raw"]:
        kept = f"; {docs} is left as it is" if docs is not None else ""
        why = "; ".join(f"{lv}: {w}" for lv, w in sorted(agg["not_normalized"].items())) or (
            f"{len(runs)} training records, {len(refs)} references"
        )
        raise EmptyAggregate(f"the aggregate of {out} is empty: no score of any training run ({why}){kept}")
    agg["benchmark"] = meta
    files.write_json(out / "aggregate.json", agg, indent=1)
    md = bench_report.leaderboard(runs, refs, agg, meta, command=command)
    files.write_text(out / "leaderboard.md", md)
    if docs is not None:
        bench_report.replace_block(docs, md)
    return agg


def check_one_lib_per_algo(runs: Sequence[dict[str, Any]]) -> None:
    """:class:`MixedLibs` when the training records of one algorithm name come from more than one
    learner library: sb3 and sbx scores are never aggregated as one algorithm."""
    libs: dict[str, dict[str, int]] = {}
    for r in runs:
        by = libs.setdefault(str(r["algo"]), {})
        by[record_lib(r)] = by.get(record_lib(r), 0) + 1
    mixed = {a: by for a, by in sorted(libs.items()) if len(by) > 1}
    if mixed:
        what = "; ".join(f"{a}: " + ", ".join(f"{n} {lib}" for lib, n in sorted(by.items())) for a, by in mixed.items())
        raise MixedLibs(
            f"records of one algorithm from more than one learner library ({what}): re-run them with one --lib, "
            "or give each library its own algorithm name in the suite (e.g. ppo_sbx: {algo: ppo, lib: sbx})"
        )


def check_reproduction(new: dict[str, Any], old: dict[str, Any]) -> list[dict[str, Any]]:
    """Each (level, algorithm) cell of the aggregate ``new`` that ``old`` also has: is the new IQM
    inside the old cell's 95 % interval?"""
    rows = []
    for level, cells in sorted(dict(new.get("per_level") or {}).items()):
        for algo, cell in sorted(cells.items()):
            was = dict(old.get("per_level") or {}).get(level, {}).get(algo)
            if was is None:
                continue
            lo, hi = was["ci95"]
            rows.append(
                {
                    "level": level,
                    "algo": algo,
                    "iqm": cell["iqm"],
                    "ci95": cell["ci95"],
                    "runs": cell["runs"],
                    "committed_iqm": was["iqm"],
                    "committed_ci95": was["ci95"],
                    "committed_runs": was["runs"],
                    "inside": bool(lo <= cell["iqm"] <= hi),
                }
            )
    return rows
