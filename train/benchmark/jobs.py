"""Running the jobs: one process (or Ray task) per run, a record per run, and which records are
current (made with the suite's settings) or stale (re-run, the reason printed)."""

from __future__ import annotations

import json
import sys
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

from skimmer import learners
from train import ROOT, files
from train.benchmark.reference import reference_run
from train.benchmark.run import eval_seed, record_seeds, run_settings, train_run
from train.benchmark.suite import DamagedRecord, Job, record_lib
from train.provenance import level_fingerprint, run_seeds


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


def record_section(rec: dict[str, Any], key: str) -> dict[str, Any]:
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
        record_section(rec, key)  # a damaged record says so first
    have_fp = record_section(rec, "provenance").get("level_fingerprint")
    want_fp = level_fingerprint(str(job["env_id"]))
    if have_fp is None:
        return "no level fingerprint (a record from before records carried one)"
    if have_fp != want_fp:
        return f"the level changed (its spec or dynamics): fingerprint {str(have_fp)[:12]} -> {want_fp[:12]}"
    have_seeds = record_section(rec, "metrics").get("seeds")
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
        have = record_section(rec, "config")
        own = run_settings(job)  # set by the run itself, not by the suite: not compared
        diff = sorted(k for k in set(want) | set(have) if k not in own and want.get(k) != have.get(k))
        return f"hyperparameters changed: {', '.join(diff)}" if diff else None
    want_eps = int(str(job["episodes"]))
    metrics = record_section(rec, "metrics")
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
