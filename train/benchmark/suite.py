"""The suite: its YAML read and checked, the agents it names, and the jobs it plans (one per
level × algorithm × seed, plus the references)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Optional

import yaml

import skimmer
from skimmer import controllers, learners
from train import EVAL_SEED, ROOT
from train.benchmark.run import (
    resolve_hyperparameters,
    run_id,
    slug,
)
from train.benchmark.tuning import tuned_overrides
from train.provenance import digest

SUITES = ROOT / "train" / "benchmarks"  # the suites (YAML) and their data: constants, tuning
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
    """``suite`` with one submitted agent (:mod:`train.benchmark.submission`) in place of its algorithms:
    the same levels, seeds, budgets, held-out episodes and references."""
    from train.benchmark.submission import load_agent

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
            if name in controllers.NAMES and not controllers.defined_for(name, env_id):
                continue  # a hand-designed controller of other tasks (the feedback laws) has no row here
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
