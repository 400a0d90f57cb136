"""Checks a benchmark's ``aggregate.json`` against its raw records, recomputed independently.

``train.benchmark --quick`` (and ``make test``) ends with this check, so that a broken aggregation
(a normalization shifted, an IQM replaced by a mean, a score matrix that drops a run, an interval
not rliable's) fails instead of printing plausible numbers. Each value is recomputed here from the
records alone, without :mod:`train.benchmark.stats`:

- the normalization: the fixed constants file the aggregate names (its sha256 checked), per level;
- every run's normalized score, ``(return − lower) / (upper − lower)``, by seed, and on the levels
  reported in raw returns the returns and their IQM;
- the per-level IQM (``scipy.stats.trim_mean``'s definition, a quarter cut at each end) and, over the levels,
  IQM, median (of the levels' mean scores), mean and optimality gap of the runs × levels matrix
  (numpy);
- the 95 % intervals, by calling rliable's ``get_interval_estimates`` directly with the
  aggregate's bootstrap settings;
- the sample-efficiency curves' IQMs, step by step, from the records' learning curves.

    python -m train.benchmark.verify runs/benchmark_quick      # exit 1, naming each mismatch
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np
from numpy.typing import NDArray

__all__ = ["verify", "main"]

#: how far a recomputed value may lie from the aggregate's (the same arithmetic in another order)
TOL = 1e-9
#: the bootstrap's random state that ``train.benchmark.stats`` documents (``SEED``)
BOOTSTRAP_SEED = 0


def _records(folder: Path) -> list[dict[str, Any]]:
    return [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))] if folder.exists() else []


def _iqm(x: NDArray[np.float64]) -> float:
    """The interquartile mean: ``scipy.stats.trim_mean(x, 0.25)``'s definition (int(n / 4) values
    cut at each end of the sorted sample, the mean of the rest), in numpy: the bootstrap calls it
    for every resample, and scipy's argument handling was most of each call's time."""
    v = np.sort(np.ravel(np.asarray(x, dtype=np.float64)))
    k = int(0.25 * v.size)
    return float(np.mean(v[k : v.size - k]))


def _four(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """IQM, median, mean and optimality gap (threshold 1) of a runs × levels matrix, as Agarwal et
    al. define them: the IQM over all its scores; the median over levels of each level's mean
    score; the mean score; the mean shortfall below 1."""
    per_level = np.mean(x, axis=0)
    return np.array([_iqm(x), float(np.median(per_level)), float(np.mean(x)), float(np.mean(np.maximum(1.0 - x, 0.0)))])


def _intervals(
    scores: dict[str, NDArray[np.float64]], fn: Callable[[NDArray[np.float64]], NDArray[np.float64]], reps: int
) -> dict[str, NDArray[np.float64]]:
    from rliable import library as rly

    np.random.seed(BOOTSTRAP_SEED)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, ci = rly.get_interval_estimates(
            scores, fn, reps=reps, confidence_interval_size=0.95, random_state=np.random.RandomState(BOOTSTRAP_SEED)
        )
    return dict(ci)


def verify(out: Path) -> list[str]:
    """Every mismatch between ``out/aggregate.json`` and its records (empty: all agree)."""
    agg = json.loads((out / "aggregate.json").read_text())
    runs = [r for r in _records(out / "runs") if r.get("kind") == "train"]
    problems: list[str] = []

    def close(what: str, got: Any, want: float) -> None:
        if not (isinstance(got, (int, float)) and abs(float(got) - want) <= TOL * max(1.0, abs(want))):
            problems.append(f"{what}: the aggregate says {got!r}, the records give {want!r}")

    norms: dict[str, tuple[float, float]] = {}
    if "constants" not in agg:  # an aggregate from before the fixed constants: the references set the scale
        refs = {(r["algo"], r["level"]): float(r["metrics"]["return_mean"]) for r in _records(out / "reference")}
        for level, n in dict(agg.get("normalization") or {}).items():
            lo, hi = refs.get(("random", level)), refs.get(("planner", level))
            if lo is None or hi is None:
                problems.append(f"normalization of {level}: no random or planner record")
                continue
            close(f"normalization of {level}: random", n.get("random"), lo)
            close(f"normalization of {level}: planner", n.get("planner"), hi)
            norms[level] = (lo, hi)
    else:
        fixed = _constants(dict(agg["constants"] or {}), problems)
        for level, n in dict(agg.get("normalization") or {}).items():
            c = fixed.get(level)
            if c is None or not c.get("normalized"):
                problems.append(f"normalization of {level}: the constants file does not normalize it")
                continue
            lo, hi = float(c["lower"]["mean"]), float(c["upper"]["mean"])
            close(f"normalization of {level}: lower", n.get("lower"), lo)
            close(f"normalization of {level}: upper", n.get("upper"), hi)
            norms[level] = (lo, hi)

    def scores(algo: str, level: str, n: Optional[int] = None) -> NDArray[np.float64]:
        lo, hi = norms[level]
        rets = [
            float(r["metrics"]["return_mean"])
            for r in sorted(runs, key=lambda r: int(r["seed"]))
            if r["algo"] == algo and r["level"] == level
        ]
        return np.asarray((np.array(rets[:n]) - lo) / (hi - lo), dtype=np.float64)

    reps = int(agg["bootstrap"]["reps"])
    per_level = dict(agg.get("per_level") or {})
    for level, cells in per_level.items():
        if level not in norms:
            problems.append(f"{level}: scored, but not normalized")
            continue
        mine = {a: scores(a, level) for a in sorted(cells)}
        for a, cell in cells.items():
            where = f"{level} {a}"
            if cell.get("runs") != len(mine[a]) or len(cell.get("scores", [])) != len(mine[a]):
                problems.append(f"{where}: {cell.get('runs')} runs in the aggregate, {len(mine[a])} records")
                continue
            for k, (got, want) in enumerate(zip(cell["scores"], mine[a])):
                close(f"{where}: score of run {k}", got, float(want))
            close(f"{where}: IQM", cell.get("iqm"), _iqm(mine[a]))
        ci = _intervals({a: m[:, None] for a, m in mine.items()}, lambda x: np.array([_iqm(x)]), reps)
        for a, cell in cells.items():
            if a in ci and len(cell.get("ci95", [])) == 2:
                close(f"{level} {a}: IQM interval low", cell["ci95"][0], float(ci[a][0, 0]))
                close(f"{level} {a}: IQM interval high", cell["ci95"][1], float(ci[a][1, 0]))

    overall = dict(agg.get("overall") or {})
    matrices: dict[str, NDArray[np.float64]] = {}
    for a, summary in overall.items():
        levels, n = list(summary["levels"]), int(summary["runs_per_level"])
        matrices[a] = np.stack([scores(a, lv, n) for lv in levels], axis=1)
        for i, name in enumerate(("iqm", "median", "mean", "optimality_gap")):
            close(f"overall {a}: {name}", summary[name]["value"], float(_four(matrices[a])[i]))
    if matrices:
        ci = _intervals(matrices, _four, reps)
        for a, summary in overall.items():
            for i, name in enumerate(("iqm", "median", "mean", "optimality_gap")):
                close(f"overall {a}: {name} interval low", summary[name]["ci95"][0], float(ci[a][0, i]))
                close(f"overall {a}: {name} interval high", summary[name]["ci95"][1], float(ci[a][1, i]))
    for level, cells in dict(agg.get("sample_efficiency") or {}).items():
        for a, c in cells.items():
            curves = [
                r["learning_curve"] for r in runs if r["algo"] == a and r["level"] == level and r.get("learning_curve")
            ]
            lo, hi = norms[level]
            for k, t in enumerate(c["timesteps"]):
                at = [
                    (cv["return_mean"][cv["timesteps"].index(t)] - lo) / (hi - lo)
                    for cv in curves
                    if t in cv["timesteps"]
                ]
                if len(at) != c["runs"]:
                    problems.append(f"{level} {a}: {c['runs']} curves at {t} steps in the aggregate, {len(at)} records")
                    continue
                close(f"{level} {a}: sample-efficiency IQM at {t} steps", c["iqm"][k], _iqm(np.array(at)))
    raw = dict(agg.get("raw") or {})
    for level, cells in raw.items():
        if level in norms:
            problems.append(f"{level}: both normalized and raw")
        for a, cell in cells.items():
            rets = [
                float(r["metrics"]["return_mean"])
                for r in sorted(runs, key=lambda r: int(r["seed"]))
                if r["algo"] == a and r["level"] == level
            ]
            if cell.get("returns") != rets:
                problems.append(f"{level} {a}: raw returns differ from the records'")
                continue
            close(f"{level} {a}: raw IQM", cell.get("iqm"), _iqm(np.array(rets)))
    scored = {(r["algo"], r["level"]) for r in runs}
    missing = sorted(f"{lv} {a}" for a, lv in scored if a not in per_level.get(lv, {}) and a not in raw.get(lv, {}))
    problems += [f"{cell}: records, but no score in the aggregate" for cell in missing]
    return problems


def _constants(src: dict[str, Any], problems: list[str]) -> dict[str, Any]:
    """The levels of the constants file the aggregate names, read here; a file whose sha256 is not
    the aggregate's is a mismatch."""
    import hashlib

    from train import ROOT

    path = Path(str(src.get("path") or ""))
    path = path if path.is_absolute() else ROOT / path
    if not src.get("path") or not path.is_file():
        if src.get("sha256") is not None:
            problems.append(f"constants: the aggregate names {src.get('path')!r}, which is not there")
        return {}
    blob = path.read_bytes()
    if hashlib.sha256(blob).hexdigest() != src.get("sha256"):
        problems.append(f"constants: {src['path']} is not the file the aggregate was made with (sha256 differs)")
    return dict(json.loads(blob).get("levels") or {})


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="a benchmark output folder (with aggregate.json)")
    args = ap.parse_args(argv)
    problems = verify(args.out)
    for p in problems:
        print(f"bench_verify: {p}", file=sys.stderr)
    if not problems:
        print(f"bench_verify: {args.out / 'aggregate.json'} agrees with its records")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
