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
run goes through :func:`train.train.train` and :func:`train.evaluate.evaluate` (:mod:`train.benchmark.run`).

The **learner library** (:mod:`skimmer.learners`) is the suite's ``lib`` (``sb3``, the default and the
leaderboard's reference, or ``sbx``), which ``--lib`` replaces; an algorithm entry's own ``lib`` wins
over both (a suite may hold ``ppo`` and ``ppo_sbx: {algo: ppo, lib: sbx}`` side by side). A record
names its library (``lib``, with the versions it ran on), the library is part of what makes a record
current (a record of another library is re-run, not kept: ``lib changed: sb3 -> sbx``; a record
without ``lib`` is an SB3 one), and a report refuses an algorithm whose records come from more than
one library (:class:`MixedLibs`). An sbx job runs XLA on one thread, as torch
(:func:`skimmer.learners.xla_single_thread`).

Output (``--out``, default ``runs/benchmark``): ``runs/<algo>__<level>__s<seed>.json`` (one record per
run: algo, level, seed, config, versions, wall time, training steps, metrics), ``reference/*.json``,
``work/`` (the models), ``aggregate.json`` and the plots (:mod:`train.benchmark.stats`), ``leaderboard.md``
(:mod:`train.benchmark.leaderboard`). A run whose record exists, and was made with the suite's current
hyperparameters, budget and episode counts, is skipped, so an interrupted benchmark resumes where
it stopped; a record from other settings is re-run (the reason is printed). Runs execute in parallel processes (``--jobs``, default the core count) or as Ray
tasks (``--ray ADDRESS`` or ``--ray local``), with a progress bar over runs.

Every file is written to a temporary and renamed (:mod:`train.files`), so a record, ``benchmark.json``
or a leaderboard that exists is complete; a damaged record (empty, truncated, not a JSON object) is
re-run, and left out of a report, with a warning. A suite run holds a lock on its output folder
(``.benchmark.lock``): a second run on the same folder is refused. A report with no records
refuses, and leaves ``--docs`` as it is; so does one whose aggregate is empty (no score of any run).
The command exits non-zero when any run failed (after reporting the others) or the aggregate is empty.

The package, one module a step: :mod:`~train.benchmark.suite` (the YAML, the jobs it plans),
:mod:`~train.benchmark.jobs` (running them, which records are current), :mod:`~train.benchmark.run`
(one training run and its record), :mod:`~train.benchmark.reference` (one reference run),
:mod:`~train.benchmark.collect` (the records back into a report), :mod:`~train.benchmark.stats`
(rliable statistics), :mod:`~train.benchmark.aggregate_plots` (their figures),
:mod:`~train.benchmark.leaderboard` (the leaderboard's markdown), :mod:`~train.benchmark.verify`
(the aggregate recomputed without ``stats``), :mod:`~train.benchmark.normalization` (the fixed
normalization constants), :mod:`~train.benchmark.tuning` (the hyperparameter search),
:mod:`~train.benchmark.submission` (an outside agent's run), :mod:`~train.benchmark.profiling`
(where a run's time goes) and :mod:`~train.benchmark.cli` (the command line). The names below are
the front door's; none is also a module's name (``tests/test_benchmark_slice.py`` checks it).
"""

from __future__ import annotations

import importlib
from typing import Any

# The front door's names, by the module that holds each; imported on first use, so that
# ``python -m train.benchmark.<module>`` does not import that module twice (as the package's and
# as ``__main__``).
_HOME = {
    "main": "cli",
    **dict.fromkeys(("report", "read_meta", "check_reproduction"), "collect"),
    **dict.fromkeys(("execute", "is_current", "load_record", "run_jobs", "stale_reason"), "jobs"),
    **dict.fromkeys(
        (
            "load_suite",
            "with_agent",
            "plan_jobs",
            "DamagedRecord",
            "NothingToReport",
            "EmptyAggregate",
            "MixedLibs",
            "SUITES",
            "DEFAULT_SUITE",
            "QUICK_SUITE",
            "LOCK",
            "META",
        ),
        "suite",
    ),
}
__all__ = list(_HOME)


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(importlib.import_module(f"train.benchmark.{_HOME[name]}"), name)
    raise AttributeError(f"module 'train.benchmark' has no attribute {name!r}")
