"""The benchmark's hyperparameter search: per algorithm and task, the same written grid size for
every algorithm, on training and tuning seeds only.

    python -m train.benchmark.tuning run --out runs/tuning --jobs 2      # the trials (resumes, as a benchmark)
    python -m train.benchmark.tuning pick runs/tuning                    # the winners -> train/benchmarks/tuned.yml

The grid (:data:`GRID`, ``train/benchmarks/tuning.yml``) gives, for each algorithm, a few values of
a few hyperparameters; their product is the algorithm's trials, and every algorithm has the same
number (``trials``): the same search budget. A trial is the suite's algorithm entry (its task
config and overrides, :data:`train.benchmark.DEFAULT_SUITE`) with the trial's values, trained with
the suite's env-step budget for the task on the task's **nominal** env id (tuning is per task, never
per level), ``seeds`` times, each run with seeds of its own (``SeedSequence`` keyed by the trial's
name, so no tuning run shares a stream with a benchmark run), and scored by its final policy on
``eval_episodes`` episodes seeded ``TUNING_SEED + k`` (never the held-out test seeds). The trials
run as a benchmark suite (``runs/tuning/suite.yml``: records, resume, parallel jobs, provenance).

``pick`` takes, per algorithm and task, the trial with the highest mean over its seeds of the
final policy's mean return, and writes :data:`TUNED`: the winners' values, and every trial's
returns (how each was chosen). A suite that names the file (``tuned: train/benchmarks/tuned.yml``)
trains each algorithm with its task's winning values (:func:`tuned_overrides`).
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
from pathlib import Path
from typing import Any, Optional

import numpy as np
import yaml

import skimmer
from train import ROOT, RUNS
from train.files import write_text

__all__ = ["GRID", "TUNED", "TUNING_SEED", "expand", "pick", "tuned_overrides", "main"]

GRID = ROOT / "train" / "benchmarks" / "tuning.yml"
TUNED = ROOT / "train" / "benchmarks" / "tuned.yml"
TUNING_SEED = 6_000_000  # a tuning run's scored episodes: seeds TUNING_SEED + k
NOMINAL_LEVELS = list(skimmer.nominal().values())  # tuning is per task: on its own id
SEPARATOR = "__t"  # a trial's algorithm name: <algorithm>__t<k>


def _load(path: Path) -> dict[str, Any]:
    return dict(yaml.safe_load(Path(path).read_text()) or {})


def trials(grid: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """Each algorithm's trials (the product of its grid's values, in the grid's order); refused
    unless every algorithm has ``grid["trials"]`` of them."""
    want = int(grid["trials"])
    out: dict[str, list[dict[str, Any]]] = {}
    for algo, space in dict(grid["grid"]).items():
        keys = list(dict(space))
        points = [dict(zip(keys, vals)) for vals in itertools.product(*(list(space[k]) for k in keys))]
        if len(points) != want:
            raise ValueError(f"{algo}: {len(points)} trials in the grid, every algorithm must have {want}")
        if "n_timesteps" in keys:
            raise ValueError(f"{algo}: the budget is the suite's, not a hyperparameter to tune")
        out[str(algo)] = points
    return out


def expand(grid_path: Path = GRID) -> dict[str, Any]:
    """The tuning suite: one algorithm entry per trial (the base suite's entry with the trial's
    values on both tasks), on the nominal levels, with the base suite's budget."""
    from train import benchmark

    grid = _load(grid_path)
    base = benchmark.load_suite(ROOT / str(grid.get("base", "train/benchmarks/default.yml")))
    algos: dict[str, Any] = {}
    for algo, points in trials(grid).items():
        entry = dict(base["algorithms"][algo])
        for k, point in enumerate(points):
            hp = copy.deepcopy(dict(entry.get("hyperparameters") or {}))
            for task in skimmer.nominal():  # the task sections override common keys: put the values in each
                hp[task] = {**dict(hp.get(task) or {}), **point}
            algos[f"{algo}{SEPARATOR}{k}"] = {**entry, "hyperparameters": hp, "levels": list(NOMINAL_LEVELS)}
    return {
        "name": str(grid.get("name", "tuning")),
        "description": f"the hyperparameter search of {grid_path.name}: {int(grid['trials'])} trials per algorithm and task",
        "levels": list(NOMINAL_LEVELS),
        "seeds": int(grid.get("seeds", 2)),
        "budget": dict(base.get("budget") or {}),
        "eval_episodes": int(grid.get("eval_episodes", 200)),
        "eval_seed": int(grid.get("eval_seed", TUNING_SEED)),
        "algorithms": algos,
        "references": {"names": []},
    }


def pick(folder: Path, grid_path: Path = GRID) -> dict[str, Any]:
    """The winners of the trials recorded in ``folder/runs`` (see the module doc); every trial must
    have all its seeds, so no winner is picked from a part of the search."""
    grid = _load(grid_path)
    seeds = int(grid.get("seeds", 2))
    space = trials(grid)
    recs = [json.loads(p.read_text()) for p in sorted((folder / "runs").glob("*.json"))]
    out: dict[str, Any] = {}
    table: dict[str, Any] = {}
    for algo, points in space.items():
        for level in NOMINAL_LEVELS:
            task = skimmer.task_of(level)
            rows: list[dict[str, Any]] = []
            for k, point in enumerate(points):
                name = f"{algo}{SEPARATOR}{k}"
                rets = [float(r["metrics"]["return_mean"]) for r in recs if r["algo"] == name and r["level"] == level]
                if len(rets) < seeds:
                    raise ValueError(f"{name} on {level}: {len(rets)} of {seeds} runs recorded; run the search first")
                rows.append({"trial": k, "values": point, "returns": rets, "mean": float(np.mean(rets))})
            best = max(rows, key=lambda r: (r["mean"], -r["trial"]))  # a tie: the earlier trial
            out.setdefault(algo, {})[task] = dict(best["values"])
            table.setdefault(algo, {})[task] = rows
    data = {
        "doc": "train/benchmark/tuning.py (module doc): the winners of the search of train/benchmarks/tuning.yml",
        "command": "python -m train.benchmark.tuning run --out runs/tuning; python -m train.benchmark.tuning pick runs/tuning",
        "criterion": "the highest mean over seeds of the final policy's mean return on the tuning episodes",
        "seeds": seeds,
        "eval_seed": int(grid.get("eval_seed", TUNING_SEED)),
        "tuned": out,
        "trials": table,
    }
    return data


def tuned_overrides(path: Path, algo: str, task: str) -> dict[str, Any]:
    """The winning values of ``algo`` on ``task`` in the tuned file at ``path`` (``{}`` where the
    search did not cover the algorithm)."""
    if not Path(path).is_file():
        raise ValueError(
            f"the suite names the tuned file {path}, which is not there: python -m train.benchmark.tuning run, then pick"
        )
    data = _load(path)
    return dict(dict(dict(data.get("tuned") or {}).get(algo) or {}).get(task) or {})


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(description="the benchmark's hyperparameter search (module doc)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run the trials (a benchmark suite; resumes)")
    r.add_argument("--out", type=Path, default=RUNS / "tuning")
    r.add_argument("--grid", type=Path, default=GRID)
    r.add_argument("--jobs", type=int, default=None)
    r.add_argument("--only", nargs="*", default=None)
    p = sub.add_parser("pick", help="write the winners")
    p.add_argument("folder", type=Path, nargs="?", default=RUNS / "tuning")
    p.add_argument("--grid", type=Path, default=GRID)
    p.add_argument("--to", type=Path, default=TUNED)
    args = ap.parse_args(argv)
    if args.cmd == "run":
        from train import benchmark

        args.out.mkdir(parents=True, exist_ok=True)
        suite_path = args.out / "suite.yml"
        write_text(suite_path, yaml.safe_dump(expand(args.grid), sort_keys=False))
        argv2 = ["--suite", str(suite_path), "--out", str(args.out), "--no-report"]
        argv2 += ["--jobs", str(args.jobs)] if args.jobs else []
        argv2 += ["--only", *args.only] if args.only else []
        benchmark.main(argv2)
    else:
        data = pick(args.folder, args.grid)
        write_text(
            args.to,
            "# Made by python -m train.benchmark.tuning pick: do not edit by hand.\n"
            + yaml.safe_dump(data, sort_keys=False),
        )
        for algo, tasks in data["tuned"].items():
            print(f"{algo}: " + "; ".join(f"{t}: {v}" for t, v in tasks.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
