"""What the benchmark tests (tests/test_benchmark_*.py) share: the tiny suite, a normalization
constants file, the records of a finished suite, and faked training and reference runs (a
record as a run writes it, without the run). Their fixtures (``fixed_constants``,
``fake_runs``) are in tests/conftest.py."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("rliable")
pytest.importorskip("tqdm")

from train import provenance  # noqa: E402
from train.benchmark import run as bench_run  # noqa: E402

TINY: dict[str, Any] = {
    "name": "tiny",
    "levels": ["skimmer/Takeoff-v1"],
    "seeds": 2,
    "budget": {"takeoff": 2048, "skim": 2048},
    "eval_episodes": 40,
    "algorithms": {
        "ppo": {
            "algo": "ppo",
            "config": "train/configs/{task}_ppo.yml",
            "hyperparameters": {"eval_freq": 2048, "n_eval_episodes": 16},
        }
    },
    "references": {
        "names": ["random", "constant", "feedback", "planner"],
        "episodes": {"baselines": 40, "planner": {"takeoff": 1}},
    },
    "planner": {"takeoff": {"horizon": 4, "samples": 16, "iters": 1, "elites": 4}},
}


def constants_file(path: Path, spans: dict[str, tuple[float, float]], normalized: bool = True) -> Path:
    """A normalization constants file (train.benchmark.normalization's form) giving each level its
    (lower, upper), with the level's real fingerprint."""
    levels = {
        lv: {
            "level": lv,
            "fingerprint": provenance.level_fingerprint(lv),
            "lower": {"mean": lo, "n": 1000, "half_width": 0.0},
            "upper": {"mean": hi, "n": 100, "half_width": 0.0},
            "span": {"value": hi - lo},
            "normalized": normalized,
            "raw_because": None if normalized else "too few episodes (made so by the test)",
        }
        for lv, (lo, hi) in spans.items()
    }
    path.write_text(json.dumps({"schema": "skimmer-normalization/1", "levels": levels}))
    return path


def _records(out: Path) -> dict[str, dict[str, Any]]:
    return {p.name: json.loads(p.read_text()) for p in sorted((out / "runs").glob("*.json"))}


def _provenance(job: dict[str, Any]) -> dict[str, Any]:
    return {"level_fingerprint": provenance.level_fingerprint(job["env_id"])}


def _seeds(job: dict[str, Any]) -> dict[str, Any]:
    n_envs = int(job["hyperparameters"].get("n_envs", 16))
    return bench_run.record_seeds(
        provenance.run_seeds(job["algo_name"], job["env_id"], job["seed"]), {"n_envs": n_envs}
    )


def _fake_train(job: dict[str, Any]) -> dict[str, Any]:
    """A training record as train_run writes it, without the training."""
    ret = 10.0 + job["seed"]
    return {
        "kind": "train",
        "algo": job["algo_name"],
        "level": job["env_id"],
        "task": "takeoff",
        "seed": job["seed"],
        "config": json.loads(json.dumps(job["hyperparameters"], default=str)),
        "seeds": _seeds(job),
        "provenance": _provenance(job),
        "best_checkpoint_metrics": {"return_mean": ret + 1.0},
        "training_steps": 2048,
        "wall_s": 1.0,
        "cpu_s": 1.0,
        "metrics": {"return_mean": ret, "success_rate": 0.5, "episodes": job["eval_episodes"], "takeoff_ms_median": 9},
    }


def _fake_reference(job: dict[str, Any]) -> dict[str, Any]:
    ret = {"random": 0.0, "planner": 20.0}.get(job["name"], 5.0)
    metrics = {"return_mean": ret, "success_rate": 0.5, "episodes": job["episodes"], "takeoff_ms_median": 9}
    rec = {"kind": "reference", "algo": job["name"], "level": job["env_id"], "task": "takeoff", "seed": None}
    return {
        **rec,
        "provenance": _provenance(job),
        "wall_s": 1.0,
        "cpu_s": 1.0,
        "ms_per_decision": 1.0,
        "metrics": metrics,
    }
