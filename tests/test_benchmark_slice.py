"""The benchmark (train.benchmark): a tiny real slice (training, evaluation, rliable aggregation,
resuming, the report), the suites' shape, seed offsets and the reproduction check, Ray tasks,
which policy a run is scored by, and the front door's names."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

pytest.importorskip("rliable")
pytest.importorskip("tqdm")

from benchmark_helpers import TINY, _records, _seeds  # noqa: E402  (pytest puts tests/ on sys.path)
from train import benchmark, provenance  # noqa: E402
from train.benchmark import run as bench_run  # noqa: E402
from train.benchmark.leaderboard import END, START  # noqa: E402
from train.evaluate import evaluate  # noqa: E402

# every test reads the fixed constants (conftest.py), not the committed file
pytestmark = pytest.mark.usefixtures("fixed_constants")


def test_tiny_benchmark_records_resume_and_aggregate(tmp_path: Path) -> None:
    suite = tmp_path / "tiny.yml"
    suite.write_text(yaml.safe_dump(TINY))
    out = tmp_path / "bench"
    argv = ["--suite", str(suite), "--out", str(out), "--jobs", "1", "--reps", "200"]
    t0 = time.perf_counter()
    agg = benchmark.main(argv)
    elapsed = time.perf_counter() - t0
    assert agg["counts"] == {"done": 6, "skipped": 0, "failed": 0}
    recs = _records(out)
    assert sorted(recs) == ["ppo__takeoff__s0.json", "ppo__takeoff__s1.json"]
    for r in recs.values():
        assert r["algo"] == "ppo" and r["level"] == "skimmer/Takeoff-v1" and r["kind"] == "train"
        assert r["training_steps"] >= 2048 and r["budget_steps"] == 2048
        # A run's wall time is the whole run: its training and its evaluation (clock readings
        # taken inside it, so this holds exactly, however loaded the machine is) ...
        assert 0 < r["train_wall_s"] and 0 < r["eval_wall_s"]
        assert r["train_wall_s"] + r["eval_wall_s"] <= r["wall_s"]
        assert r["config"]["n_steps"] == 64 and r["versions"]["stable_baselines3"]
        assert r["metrics"]["episodes"] == 40 and r["metrics"]["seeds"] == [2_000_000, 2_000_039]
        assert "return_mean" in r["metrics"] and "success_rate" in r["metrics"]
        assert r["seeds"] == _seeds({**r, "algo_name": r["algo"], "env_id": r["level"], "hyperparameters": r["config"]})
        assert r["provenance"]["level_fingerprint"] == provenance.level_fingerprint(r["level"])
        assert r["provenance"]["commit"] == provenance.commit()["commit"] and r["provenance"]["suite_sha256"]
        # scored: the final policy (issue 22.4), the EvalCallback's pick beside it, its steps counted
        model = out / "work" / r["run_id"] / "model"
        assert r["eval_protocol"]["model"].startswith("final_model.zip")
        assert r["metrics"]["return_mean"] == evaluate(r["level"], str(model / "final_model.zip"), 40)["return_mean"]
        assert (
            r["best_checkpoint_metrics"]["return_mean"]
            == (evaluate(r["level"], str(model / "best_model.zip"), 40)["return_mean"])
        )
        assert r["validation_steps"] == int(np.load(model / "evaluations.npz")["ep_lengths"].sum()) > 0
    refs = sorted(p.name for p in (out / "reference").glob("*.json"))
    assert refs == [f"{n}__takeoff.json" for n in ("constant", "feedback", "planner", "random")]
    # ... and, with one job, the runs follow one another inside the call: their wall times add
    # up to at most the suite's, which is at most the call's, measured around it.
    walls = [r["wall_s"] for r in recs.values()]
    walls += [json.loads(p.read_text())["wall_s"] for p in (out / "reference").glob("*.json")]
    (suite_wall,) = [i["wall_s"] for i in json.loads((out / benchmark.META).read_text())["invocations"]]
    assert min(walls) > 0 and sum(walls) <= suite_wall <= elapsed
    planner = json.loads((out / "reference" / "planner__takeoff.json").read_text())
    assert planner["ms_per_decision"] > 0 and planner["planner"]["horizon"] == 4
    # the aggregate: normalized by the fixed constants (0 and 20 here), rliable IQM with an interval
    a = json.loads((out / "aggregate.json").read_text())
    assert a["normalization"]["skimmer/Takeoff-v1"] == {"lower": 0.0, "upper": 20.0}
    assert a["constants"]["sha256"] and a["not_normalized"] == {} and a["raw"] == {}
    lvl = a["per_level"]["skimmer/Takeoff-v1"]["ppo"]
    assert lvl["runs"] == 2 and lvl["ci95"][0] <= lvl["iqm"] <= lvl["ci95"][1]
    assert set(a["overall"]["ppo"]) >= {"iqm", "median", "mean", "optimality_gap"}
    assert (out / "aggregate.png").exists() and (out / "performance_profile.png").exists()
    assert (out / "sample_efficiency.png").exists() and a["sample_efficiency"]["skimmer/Takeoff-v1"]["ppo"]["runs"] == 2
    board = (out / "leaderboard.md").read_text()
    assert "| Takeoff-v1 |" in board and "planner" in board and "ppo" in board
    assert "Cost: 6 records; their wall times add up to" in board and "on a quiet machine" in board
    # resumable: a second invocation skips every finished run and rewrites nothing
    mtimes = {p: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    again = benchmark.main(argv)
    assert again["counts"] == {"done": 0, "skipped": 6, "failed": 0}
    assert {p: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")} == mtimes
    # a lost record is redone, the others are kept
    (out / "runs" / "ppo__takeoff__s1.json").unlink()
    third = benchmark.main(argv + ["--no-plots"])
    assert third["counts"] == {"done": 1, "skipped": 5, "failed": 0}
    assert (
        _records(out)["ppo__takeoff__s1.json"]["metrics"]["return_mean"]
        == recs["ppo__takeoff__s1.json"]["metrics"]["return_mean"]
    )  # same seed, same machine: the same run
    # the report from the JSON alone, into a docs file's leaderboard block
    docs = tmp_path / "doc.md"
    docs.write_text(f"# title\n\n{START}\nold\n{END}\n\nafter\n")
    benchmark.main(["--report", str(out), "--docs", str(docs), "--no-plots", "--reps", "100"])
    text = docs.read_text()
    assert "old" not in text and "| Takeoff-v1 |" in text and text.endswith("after\n")


def test_suites_shape_and_shared_hyperparameters(tmp_path: Path) -> None:
    full = benchmark.load_suite(benchmark.DEFAULT_SUITE)
    jobs = benchmark.plan_jobs(full, tmp_path, 2)
    train = [j for j in jobs if j["kind"] == "train"]
    by_algo: dict[str, list[dict[str, Any]]] = {}
    for j in train:
        by_algo.setdefault(j["algo_name"], []).append(j)
    assert sorted(by_algo) == ["ppo", "recurrent_ppo", "sac", "td3"]
    for algo in ("ppo", "sac", "td3"):  # 10 seeds on the two default levels, 5 on the 13 others
        assert len(by_algo[algo]) == 2 * 10 + 13 * 5
    assert {j["env_id"] for j in by_algo["recurrent_ppo"]} == {"skimmer/Takeoff-Partial-v1", "skimmer/Skim-Partial-v1"}
    # no per-level tuning: every level of a task gets the same hyperparameters
    for algo, js in by_algo.items():
        for task in ("Takeoff", "Skim"):
            hps = [json.dumps(j["hyperparameters"], sort_keys=True) for j in js if f"/{task}" in j["env_id"]]
            assert len(set(hps)) == 1, (algo, task)
    assert len([j for j in jobs if j["kind"] == "reference"]) == 15 * 4
    quick = benchmark.plan_jobs(benchmark.load_suite(benchmark.QUICK_SUITE), tmp_path, 2)
    assert len([j for j in quick if j["kind"] == "train"]) == 2 * 2 * 2
    with pytest.raises(ValueError, match="unknown key"):
        bad = tmp_path / "bad.yml"
        bad.write_text("algorithms: {ppo: {}}\nseed: 3\n")
        benchmark.load_suite(bad)


def test_seed_offset_and_reproduction_check(tmp_path: Path) -> None:
    quick = benchmark.load_suite(benchmark.QUICK_SUITE)
    seeds = sorted(
        {j["seed"] for j in benchmark.plan_jobs(quick, tmp_path, 2, seed_offset=100) if j["kind"] == "train"}
    )
    assert seeds == [100, 101]  # other seeds, the same cells
    old = {"per_level": {"L": {"ppo": {"iqm": 0.9, "ci95": [0.8, 1.0], "runs": 10}}}}
    new = {
        "per_level": {
            "L": {"ppo": {"iqm": 0.85, "ci95": [0.8, 0.9], "runs": 10}, "sac": {"iqm": 0.1, "ci95": [0, 1], "runs": 2}},
            "M": {"ppo": {"iqm": 0.5, "ci95": [0.4, 0.6], "runs": 2}},
        }
    }
    rows = benchmark.check_reproduction(new, old)
    assert [(r["level"], r["algo"], r["inside"]) for r in rows] == [("L", "ppo", True)]
    new["per_level"]["L"]["ppo"]["iqm"] = 0.7
    assert not benchmark.check_reproduction(new, old)[0]["inside"]


def test_ray_tasks(ray_session: Any, tmp_path: Path) -> None:
    """Each run a task of a local Ray (only where Ray is installed: .venv-rllib); run_jobs joins
    the tests' Ray session (conftest) instead of starting one it would leave running."""
    suite = tmp_path / "tiny.yml"
    tiny = dict(TINY, references={"names": ["random"], "episodes": {"baselines": 20}})
    suite.write_text(yaml.safe_dump(tiny))
    out = tmp_path / "bench"
    res = benchmark.main(["--suite", str(suite), "--out", str(out), "--ray", "local", "--no-report"])
    assert res["counts"] == {"done": 3, "skipped": 0, "failed": 0}
    assert sorted(_records(out)) == ["ppo__takeoff__s0.json", "ppo__takeoff__s1.json"]


def test_a_run_is_scored_by_its_final_policy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 22.4: the score is the policy the budget produced (``final_model.zip``), the
    EvalCallback's pick (``best_model.zip``) is reported beside it, and the validation episodes'
    steps are counted (training and evaluation faked: which file is scored is the point)."""
    import train.evaluate
    import train.train as tt

    def fake_train(env_id: str, algo: str, **kw: Any) -> dict[str, Any]:
        out = Path(kw["out"])
        out.mkdir(parents=True)
        for name in ("final_model.zip", "best_model.zip"):
            (out / name).write_bytes(b"")
        np.savez(out / "evaluations.npz", timesteps=[1, 2], results=[[0.0] * 3] * 2, ep_lengths=[[5, 6, 7], [8, 9, 10]])
        return {"num_timesteps": 2048}

    def fake_evaluate(env_id: str, policy: Any, episodes: int, seed: int, **kw: Any) -> dict[str, Any]:
        return {
            "return_mean": {"final_model.zip": 1.0, "best_model.zip": 2.0}[Path(str(policy)).name],
            "episodes": episodes,
        }

    monkeypatch.setattr(tt, "train", fake_train)
    monkeypatch.setattr(train.evaluate, "evaluate", fake_evaluate)
    job = next(j for j in benchmark.plan_jobs(dict(TINY), tmp_path, 1) if j["kind"] == "train")
    rec = bench_run.train_run(job)
    assert rec["metrics"]["return_mean"] == 1.0 and rec["best_checkpoint_metrics"]["return_mean"] == 2.0
    assert rec["validation_steps"] == 45 and rec["training_steps"] == 2048


def test_the_front_doors_names_are_not_module_names() -> None:
    """``from train.benchmark import X`` must give the module X where one exists: a front-door
    name equal to a module's would shadow it until something imported the module first."""
    import pkgutil

    modules = {m.name for m in pkgutil.iter_modules(benchmark.__path__)}
    assert modules and not set(benchmark.__all__) & modules
    assert all(getattr(benchmark, name) is not None for name in benchmark.__all__)
