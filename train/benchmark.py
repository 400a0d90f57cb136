"""The benchmark: levels × algorithms × seeds, each run evaluated on held-out episodes, rliable statistics.

    python -m train.benchmark --quick                       # 2 seeds, small budgets, two levels (< 3 min)
    python -m train.benchmark --suite train/benchmarks/default.yml --out runs/benchmark
    python -m train.benchmark --report runs/benchmark       # aggregate + leaderboard from the JSON only
    .venv-rllib/bin/python -m train.benchmark --ray local   # every run a Ray task (Ray lives in .venv-rllib)
    python -m train.benchmark --quick --lib sbx --out runs/benchmark_quick_sbx   # sbx-rl's JAX learners

A **suite** (YAML, ``train/benchmarks/*.yml``) names the levels, the algorithms (each with its
hyperparameters: a config file of ``train/configs/`` and overrides, the same on every level of a
task), the seeds per level, the budget (env steps per run, per task), the evaluation episodes and
the reference policies (random, the nominal best constant, feedback, the planner). Every training
run goes through :func:`train.train.train` and :func:`train.evaluate.evaluate` (``bench_run``).

The **learner library** (:mod:`train.learners`) is the suite's ``lib`` (``sb3``, the default and the
leaderboard's reference, or ``sbx``), which ``--lib`` replaces; an algorithm entry's own ``lib`` wins
over both (a suite may hold ``ppo`` and ``ppo_sbx: {algo: ppo, lib: sbx}`` side by side). A record
names its library (``lib``, with the versions it ran on), the library is part of what makes a record
current (a record of another library is re-run, not kept: ``lib changed: sb3 -> sbx``; a record
without ``lib`` is an SB3 one), and a report refuses an algorithm whose records come from more than
one library (:class:`MixedLibs`). An sbx job runs XLA on one thread, as torch
(:func:`train.learners.xla_single_thread`).

Output (``--out``, default ``runs/benchmark``): ``runs/<algo>__<level>__s<seed>.json`` (one record per
run: algo, level, seed, config, versions, wall time, training steps, metrics), ``reference/*.json``,
``work/`` (the models), ``aggregate.json`` and the plots (``bench_stats``), ``leaderboard.md``
(``bench_report``). A run whose record exists, and was made with the suite's current
hyperparameters, budget and episode counts, is skipped, so an interrupted benchmark resumes where
it stopped; a record from other settings is re-run (the reason is printed). Runs execute in parallel processes (``--jobs``, default the core count) or as Ray
tasks (``--ray ADDRESS`` or ``--ray local``), with a progress bar over runs.

Every file is written to a temporary and renamed (:mod:`train.files`), so a record, ``benchmark.json``
or a leaderboard that exists is complete; a damaged record (empty, truncated, not a JSON object) is
re-run, and left out of a report, with a warning. A suite run holds a lock on its output folder
(``.benchmark.lock``): a second run on the same folder is refused. A report with no records
refuses, and leaves ``--docs`` as it is; so does one whose aggregate is empty (no score of any run).
The command exits non-zero when any run failed (after reporting the others) or the aggregate is empty.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

import yaml

import skimmer
from train import EVAL_SEED, ROOT, RUNS, files, learners, normalization
from train.bench_run import (
    eval_seed,
    record_seeds,
    reference_run,
    resolve_hyperparameters,
    run_id,
    run_settings,
    slug,
    train_run,
)
from train.provenance import digest, level_fingerprint, run_seeds
from train.tuning import tuned_overrides

__all__ = [
    "load_suite",
    "plan_jobs",
    "run_jobs",
    "report",
    "main",
    "load_record",
    "DamagedRecord",
    "NothingToReport",
    "EmptyAggregate",
    "MixedLibs",
    "DEFAULT_SUITE",
    "QUICK_SUITE",
    "LOCK",
]

SUITES = Path(__file__).resolve().parent / "benchmarks"
DEFAULT_SUITE = SUITES / "default.yml"
QUICK_SUITE = SUITES / "quick.yml"
Job = dict[str, Any]
LOCK = ".benchmark.lock"  # in the output folder: one suite run writes it at a time
META = "benchmark.json"


class DamagedRecord(ValueError):
    """A record that cannot be read back as one (empty, truncated, not a JSON object, a section of
    the wrong type)."""


class NothingToReport(ValueError):
    """No usable record in the output folder: a report would wipe the leaderboard."""


class EmptyAggregate(NothingToReport):
    """Records, but not one (level, algorithm) score: no training run on a normalized level."""


class MixedLibs(ValueError):
    """The records of one algorithm come from more than one learner library (sb3 and sbx): their
    scores must not be aggregated as one."""


def record_lib(rec: dict[str, Any]) -> str:
    """A record's learner library (``sb3`` for a record made before records named theirs)."""
    return str(rec.get("lib") or learners.DEFAULT_LIB)


# --- the suite ----------------------------------------------------------------------------------
def _levels(sel: Any) -> list[str]:
    """A level selection: ``all``, ``partial`` / ``noisy`` / … (a word of the ids), or a list of ids."""
    every = [t["id"] for t in skimmer.tasks()]
    if sel in (None, "all"):
        return every
    if isinstance(sel, str):
        return [e for e in every if sel.lower() in e.lower()]
    unknown = [s for s in sel if s not in every]
    if unknown:
        raise ValueError(f"unknown level(s) {unknown}; known: {', '.join(every)}")
    return list(sel)


def load_suite(path: Path) -> dict[str, Any]:
    """A suite YAML, checked (unknown top-level keys refused)."""
    data = dict(yaml.safe_load(Path(path).read_text()) or {})
    known = {
        "name",
        "description",
        "levels",
        "seeds",
        "seeds_per_level",
        "budget",
        "eval_episodes",
        "algorithms",
        "references",
        "planner",
        "lib",
        "normalization",
        "eval_seed",
        "tuned",
    }
    bad = sorted(set(data) - known)
    if bad:
        raise ValueError(f"{path}: unknown key(s) {bad} (known: {', '.join(sorted(known))})")
    if not data.get("algorithms"):
        raise ValueError(f"{path}: no algorithms")
    learners.check_lib(str(data.get("lib") or learners.DEFAULT_LIB))
    data.setdefault("name", Path(path).stem)
    return data


def with_agent(suite: dict[str, Any], spec: str, name: Optional[str] = None) -> dict[str, Any]:
    """``suite`` with one submitted agent (:mod:`train.submission`) in place of its algorithms:
    the same levels, seeds, budgets, held-out episodes and references."""
    from train.submission import load_agent

    load_agent(spec)  # a bad spec fails here, before any job
    name = name or re.sub(r"[^A-Za-z0-9_.-]", "_", spec.rpartition(":")[2].split(".")[-1])
    return {**suite, "algorithms": {name: {"algo": "agent", "hyperparameters": {"agent": spec}}}}


def plan_jobs(suite: dict[str, Any], out: Path, jobs: int, seed_offset: int = 0) -> list[Job]:
    """Every run and reference of ``suite``: training jobs first (longest first), then references.
    ``seed_offset`` shifts every training seed (a re-run with other seeds: seeds K … K + n − 1)."""
    levels = _levels(suite.get("levels"))
    seeds = int(suite.get("seeds", 5))
    per_level = {str(k): int(v) for k, v in dict(suite.get("seeds_per_level") or {}).items()}
    budget = {k: v for k, v in dict(suite.get("budget") or {}).items()}
    threads = 1 if jobs > 1 else None
    out_jobs: list[Job] = []
    suite_lib = str(suite.get("lib") or learners.DEFAULT_LIB)
    suite_sha = digest(suite)
    for name, entry in dict(suite["algorithms"]).items():
        entry = dict(entry or {})
        lib = "agent" if entry.get("algo") == "agent" else learners.check_lib(str(entry.get("lib") or suite_lib))
        lv = [x for x in _levels(entry.get("levels", suite.get("levels"))) if x in levels]
        for env_id in lv:
            hp = resolve_hyperparameters(entry, env_id, budget)
            if suite.get("tuned"):  # the search's winners for the entry's algorithm and task
                hp.update(
                    tuned_overrides(
                        ROOT / str(suite["tuned"]), str(entry.get("tuned_as", name)), skimmer.task_of(env_id)
                    )
                )
            for seed in range(seed_offset, seed_offset + per_level.get(env_id, seeds)):
                rid = run_id(name, env_id, seed)
                out_jobs.append(
                    {
                        "kind": "train",
                        "id": rid,
                        "record": str(out / "runs" / f"{rid}.json"),
                        "algo_name": name,
                        "algo": entry.get("algo", name),
                        "lib": lib,
                        "env_id": env_id,
                        "seed": seed,
                        "hyperparameters": hp,
                        "work": str(out / "work" / rid),
                        "eval_episodes": int(suite.get("eval_episodes", 1000)),
                        "eval_seed": int(suite.get("eval_seed", EVAL_SEED)),
                        "threads": threads,
                        "keep_models": True,
                        "suite": suite["name"],
                        "suite_sha256": suite_sha,
                        "cost": float(hp["n_timesteps"]) * float(entry.get("cost_per_step", 1.0)),
                    }
                )
    out_jobs.sort(key=lambda j: -float(j["cost"]))
    refs = dict(suite.get("references") or {})
    ref_eps = dict(refs.get("episodes") or {})
    base_eps = int(ref_eps.get("baselines", suite.get("eval_episodes", 1000)))
    planner_eps = dict(ref_eps.get("planner") or {})
    planner = dict(suite.get("planner") or {})
    for env_id in levels:
        task = skimmer.task_of(env_id)
        for name in list(refs.get("names", ["random", "constant", "feedback", "planner"])):
            eps = int(planner_eps.get(task, 4)) if name == "planner" else base_eps
            rid = f"{name}__{slug(env_id)}"
            kw = {
                **dict(planner.get("common") or {}),
                **dict(planner.get(task) or {}),
                **dict(planner.get(env_id) or {}),
            }
            if threads is not None:
                kw.setdefault("threads", threads)
            out_jobs.append(
                {
                    "kind": "reference",
                    "id": rid,
                    "record": str(out / "reference" / f"{rid}.json"),
                    "name": name,
                    "env_id": env_id,
                    "episodes": eps,
                    "eval_seed": int(suite.get("eval_seed", EVAL_SEED)),
                    "planner": kw,
                    "suite": suite["name"],
                    "suite_sha256": suite_sha,
                    "cost": 0.0,
                }
            )
    return out_jobs


# --- running ------------------------------------------------------------------------------------
def execute(job: Job) -> dict[str, Any]:
    """Runs one job and writes its record (atomically: a record that exists is complete)."""
    if job.get("lib") == "sbx":  # before jax is imported (in this worker: its first sbx job)
        learners.xla_single_thread()
    import torch

    torch.set_num_threads(1)
    rec = train_run(job) if job["kind"] == "train" else reference_run(job)
    files.write_json(job["record"], rec, indent=1, default=str)
    return rec


def load_record(path: Path) -> dict[str, Any]:
    """The record at ``path`` (:class:`DamagedRecord` if it is not a readable JSON object)."""
    try:
        rec = json.loads(Path(path).read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DamagedRecord(f"not JSON ({e})") from None
    if not isinstance(rec, dict):
        raise DamagedRecord(f"a JSON {type(rec).__name__}, not an object")
    return rec


def _section(rec: dict[str, Any], key: str) -> dict[str, Any]:
    """``rec[key]``, an object (``{}`` where missing)."""
    value = rec.get(key)
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise DamagedRecord(f"its {key!r} is a JSON {type(value).__name__}, not an object")
    return value


def stale_reason(job: Job, rec: dict[str, Any]) -> Optional[str]:
    """Why an existing record no longer answers ``job`` (the level's spec or dynamics, the run's
    seeds, its learner library, the suite's hyperparameters, budget or reference episodes changed
    since it ran), or None when it does."""
    for key in ("config", "metrics"):
        _section(rec, key)  # a damaged record says so first
    have_fp = _section(rec, "provenance").get("level_fingerprint")
    want_fp = level_fingerprint(str(job["env_id"]))
    if have_fp is None:
        return "no level fingerprint (a record from before records carried one)"
    if have_fp != want_fp:
        return f"the level changed (its spec or dynamics): fingerprint {str(have_fp)[:12]} -> {want_fp[:12]}"
    have_seeds = _section(rec, "metrics").get("seeds")
    if isinstance(have_seeds, list) and have_seeds and have_seeds[0] != eval_seed(job):
        return f"scored episodes changed: seeds from {have_seeds[0]} -> {eval_seed(job)}"
    if job["kind"] == "train":
        if "best_checkpoint_metrics" not in rec:
            return "it scored the best checkpoint, not the final policy (a record from before)"
        seeds = run_seeds(str(job["algo_name"]), str(job["env_id"]), int(job["seed"]))
        want_seeds = record_seeds(seeds, dict(job["hyperparameters"]))
        if rec.get("seeds") != want_seeds:
            return f"seeds changed: {rec.get('seeds')} -> {want_seeds}"
        want_lib, have_lib = str(job.get("lib") or learners.DEFAULT_LIB), record_lib(rec)
        if want_lib != have_lib:
            return f"lib changed: {have_lib} -> {want_lib}"
        want = json.loads(json.dumps(job["hyperparameters"], default=str))
        have = _section(rec, "config")
        own = run_settings(job)  # set by the run itself, not by the suite: not compared
        diff = sorted(k for k in set(want) | set(have) if k not in own and want.get(k) != have.get(k))
        return f"hyperparameters changed: {', '.join(diff)}" if diff else None
    want_eps = int(str(job["episodes"]))
    metrics = _section(rec, "metrics")
    try:
        eps = int(metrics.get("episodes", want_eps))
    except (TypeError, ValueError):
        raise DamagedRecord(f"its episode count {metrics.get('episodes')!r} is not a number") from None
    return f"episodes changed: {eps} -> {want_eps}" if eps != want_eps else None


def is_current(job: Job) -> bool:
    """A job is done when its record exists and still answers it; a stale or damaged record is
    re-run (and replaced), with the reason printed."""
    path = Path(job["record"])
    if not path.exists():
        return False
    try:
        why = stale_reason(job, load_record(path))
    except DamagedRecord as e:  # one bad file must not stop the suite: the run is simply done again
        why = f"damaged record {path}: {e}"
    if why is not None:
        print(f"re-running {job['id']}: {why}", file=sys.stderr)
    return why is None


def _progress(total: int, desc: str) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="run", file=sys.stderr, dynamic_ncols=True)


def run_jobs(
    jobs_: Sequence[Job],
    parallel: int,
    ray_address: Optional[str] = None,
    on_done: Optional[Callable[[Job, dict[str, Any]], None]] = None,
) -> dict[str, int]:
    """Runs the jobs whose record does not exist yet; ``{"done", "skipped", "failed"}``."""
    todo = [j for j in jobs_ if not is_current(j)]
    counts = {"done": 0, "skipped": len(jobs_) - len(todo), "failed": 0}
    if not todo:
        return counts
    bar = _progress(len(todo), f"benchmark ({counts['skipped']} done before)")

    def finished(job: Job, rec: Optional[dict[str, Any]], err: Optional[BaseException]) -> None:
        if err is not None:
            counts["failed"] += 1
            bar.write(f"FAILED {job['id']}: {type(err).__name__}: {err}")
        else:
            counts["done"] += 1
            m = (rec or {}).get("metrics", {})
            bar.set_postfix_str(f"{job['id']}: return {m.get('return_mean', float('nan')):.2f}")
            if on_done is not None and rec is not None:
                on_done(job, rec)
        bar.update(1)

    if ray_address is not None:
        import ray

        ray.init(
            address=None if ray_address == "local" else ray_address,
            ignore_reinit_error=True,
            runtime_env={"env_vars": {"PYTHONPATH": str(ROOT)}},
            log_to_driver=False,
        )
        remote = ray.remote(num_cpus=1)(execute)
        refs = {remote.remote(j): j for j in todo}
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            try:
                finished(refs[ready[0]], ray.get(ready[0]), None)
            except Exception as e:  # a failed run does not stop the others
                finished(refs[ready[0]], None, e)
    elif parallel <= 1:
        for j in todo:
            try:
                finished(j, execute(j), None)
            except Exception as e:
                finished(j, None, e)
    else:
        with ProcessPoolExecutor(max_workers=parallel, mp_context=get_context("spawn")) as pool:
            futs: dict[Future[dict[str, Any]], Job] = {pool.submit(execute, j): j for j in todo}
            for f in as_completed(futs):
                err = f.exception()
                finished(futs[f], None if err else f.result(), err)
    bar.close()
    return counts


# --- report -------------------------------------------------------------------------------------
def _missing(rec: dict[str, Any], kind: str) -> list[str]:
    """What the report reads of a ``kind`` record that ``rec`` lacks."""
    keys = ["algo", "level", "task", "wall_s"]
    if kind == "train":
        keys += ["seed", "training_steps"]
    elif rec.get("algo") == "planner":
        keys.append("ms_per_decision")
    metrics = _section(rec, "metrics")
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
    checkout), or :data:`train.normalization.CONSTANTS`."""
    name = suite.get("normalization")
    return (ROOT / str(name)) if name else normalization.CONSTANTS


def report(
    out: Path, docs: Optional[Path] = None, plots: bool = True, reps: int = 2000, command: Optional[str] = None
) -> dict[str, Any]:
    """Aggregates ``out``'s records (rliable), writes ``aggregate.json``, the plots and
    ``leaderboard.md``; with ``docs``, also replaces the leaderboard block of that markdown file."""
    from train import bench_report, bench_stats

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


def main(argv: Optional[list[str]] = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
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
        help="run this agent (train.submission's interface and rules) in place of the suite's algorithms",
    )
    ap.add_argument("--agent-name", default=None, help="the agent's name in records (default: the factory's)")
    ap.add_argument(
        "--verify",
        action="store_true",
        help="after the report, recompute the aggregate from the records (train.bench_verify; always with --quick)",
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
        from train import bench_stats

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
    from train.bench_run import machine, versions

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
    from train import bench_stats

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
    """The aggregate recomputed from the records without ``bench_stats`` (:mod:`train.bench_verify`);
    exit status 1 on any mismatch."""
    from train.bench_verify import verify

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


if __name__ == "__main__":
    main()
