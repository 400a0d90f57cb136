"""A reference run: a fixed policy (random, the nominal best constant, feedback, the planner)
evaluated on a level's held-out episodes, with the record every run has (:mod:`train.benchmark.run`)."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

import skimmer
from train.benchmark.run import SCHEMA, eval_seed, machine, metrics_of, provenance, slug, versions

__all__ = ["reference_run"]


def reference_run(spec: dict[str, Any]) -> dict[str, Any]:
    """Evaluates a reference policy (``name``: random, constant, feedback, planner) on ``env_id``.
    ``spec``: ``name``, ``env_id``, ``episodes``, ``planner`` (Planner keyword arguments), ``suite``."""
    from train import baselines
    from train.evaluate import evaluate, summarize

    t0, c0 = time.perf_counter(), time.process_time()
    name, env_id, episodes = str(spec["name"]), str(spec["env_id"]), int(spec["episodes"])
    task = skimmer.task_of(env_id)
    extra: dict[str, Any] = {}
    if name == "planner":
        from skimmer.tools.planner import Planner

        pl = Planner(env_id, **dict(spec.get("planner") or {}))
        ep, recs = pl.episodes(episodes, eval_seed(spec))
        res = summarize(env_id, ep)
        res.update({"policy": "planner", "seeds": [eval_seed(spec), eval_seed(spec) + episodes - 1]})
        ms = [r["ms_per_decision"] for r in recs]
        extra = {
            "planner": pl.settings(),
            "ms_per_decision": float(np.mean(ms)),
            "s_per_episode": float(np.mean([r["wall_s"] for r in recs])),
            "decisions_per_episode": float(np.mean([r["decisions"] for r in recs])),
            "fallbacks": int(sum(r["fallbacks"] for r in recs)),
            "per_episode_return": [r["ret"] for r in recs],
        }
        pl.close()
    elif name == "constant":  # the nominal task's best constant on every level of the task
        nominal = skimmer.nominal()[task]
        b = baselines.best_constant(nominal)
        from skimmer import controllers

        pol = controllers.Constant(
            b["q"], b["p"], skimmer.action_map(env_id), "constant", f"best constant of {nominal}"
        )
        res = evaluate(env_id, pol, episodes, eval_seed(spec), threads=1)
        extra = {"q": b["q"], "p": b["p"]}
    else:
        res = evaluate(env_id, name, episodes, eval_seed(spec), threads=1)
    return {
        "schema": SCHEMA,
        "kind": "reference",
        "run_id": f"{name}__{slug(env_id)}",
        "algo": name,
        "level": env_id,
        "task": task,
        "seed": None,
        "suite": spec.get("suite"),
        "provenance": provenance(env_id, spec),
        "wall_s": time.perf_counter() - t0,
        "cpu_s": time.process_time() - c0,
        "versions": versions(),
        "machine": machine(),
        "metrics": metrics_of(res),
        **extra,
    }
