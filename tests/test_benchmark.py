"""The benchmark (train.benchmark): a tiny real slice (training, evaluation, rliable aggregation),
resumability, the report, and the suites' shape."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

pytest.importorskip("rliable")
pytest.importorskip("tqdm")

from test_files import hold_lock  # noqa: E402  (pytest puts tests/ on sys.path)
from train import benchmark, provenance  # noqa: E402
from train.benchmark import (
    jobs,  # noqa: E402
    normalization,  # noqa: E402
)
from train.benchmark import run as bench_run  # noqa: E402
from train.benchmark.leaderboard import END, START  # noqa: E402
from train.evaluate import evaluate  # noqa: E402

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


@pytest.fixture(autouse=True)
def fixed_constants(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Every suite of these tests reads these constants (0 and 20 on both tasks), not the
    committed file: the tests check the pipeline, not today's constants."""
    path = constants_file(
        tmp_path / "normalization.json", {lv: (0.0, 20.0) for lv in ("skimmer/Takeoff-v1", "skimmer/Skim-v1")}
    )
    monkeypatch.setattr(normalization, "CONSTANTS", path)
    return path


def _records(out: Path) -> dict[str, dict[str, Any]]:
    return {p.name: json.loads(p.read_text()) for p in sorted((out / "runs").glob("*.json"))}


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


def test_a_record_from_other_settings_is_rerun(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Resuming skips a run only when its record answers the suite as it is now: a changed budget,
    hyperparameter or reference episode count re-runs it (and says why)."""
    jobs = benchmark.plan_jobs(dict(TINY), tmp_path, 1)
    train = next(j for j in jobs if j["kind"] == "train")
    ref = next(j for j in jobs if j["kind"] == "reference")
    assert not benchmark.is_current(train)  # no record yet
    config = {**json.loads(json.dumps(train["hyperparameters"])), "threads": 1, "checkpoint_freq": 0}
    made = {"provenance": _provenance(train), "seeds": _seeds(train), "best_checkpoint_metrics": {}}
    Path(train["record"]).parent.mkdir(parents=True)
    Path(train["record"]).write_text(json.dumps({**made, "config": config}))
    assert benchmark.is_current(train)  # what a run sets for itself (threads, checkpoints) is not compared
    Path(train["record"]).write_text(json.dumps({**made, "config": {**config, "n_timesteps": 4096}}))
    assert benchmark.stale_reason(train, {**made, "config": {**config, "n_timesteps": 4096}}) == (
        "hyperparameters changed: n_timesteps"
    )
    assert not benchmark.is_current(train)
    assert "re-running ppo__takeoff__s0: hyperparameters changed: n_timesteps" in capsys.readouterr().err
    at = {"provenance": _provenance(ref)}
    assert benchmark.stale_reason(ref, {**at, "metrics": {"episodes": ref["episodes"]}}) is None
    assert benchmark.stale_reason(ref, {**at, "metrics": {"episodes": 3}}) == (
        f"episodes changed: 3 -> {ref['episodes']}"
    )


def _provenance(job: dict[str, Any]) -> dict[str, Any]:
    return {"level_fingerprint": provenance.level_fingerprint(job["env_id"])}


def _seeds(job: dict[str, Any]) -> dict[str, Any]:
    n_envs = int(job["hyperparameters"].get("n_envs", 16))
    return bench_run.record_seeds(
        provenance.run_seeds(job["algo_name"], job["env_id"], job["seed"]), {"n_envs": n_envs}
    )


@pytest.mark.parametrize("suite", ["default", "reduced", "quick", "sbx_agreement"])
def test_no_two_runs_of_a_suite_share_a_random_stream(suite: str, tmp_path: Path) -> None:
    """Issue 22.3: the training envs of run s were seeded s ... s + n_envs - 1, so runs s and s + 1
    shared all but one env stream. Each run's streams now come from a SeedSequence of (run seed,
    algorithm, level): no two runs' env seed ranges overlap, none reaches the seed blocks of the
    evaluations (below 2**32), and no two runs share a learner seed."""
    jobs = benchmark.plan_jobs(benchmark.load_suite(benchmark.SUITES / f"{suite}.yml"), tmp_path, 2)
    train = [j for j in jobs if j["kind"] == "train"]
    spans = sorted(tuple(_seeds(j)["envs"]) for j in train)
    assert len(spans) == len(train) > 1
    for (_, last), (first, _) in zip(spans, spans[1:]):
        assert first > last, "two runs share env streams"
    assert all(2**62 <= a <= b < 2**63 for a, b in spans)
    models = [_seeds(j)["model"] for j in train]
    assert len(set(models)) == len(models) and all(0 <= m < 2**32 for m in models)


def test_a_runs_seeds_are_its_own_and_reproducible() -> None:
    one = provenance.run_seeds("ppo", "skimmer/Takeoff-v1", 3)
    assert one == provenance.run_seeds("ppo", "skimmer/Takeoff-v1", 3)  # the same run, the same streams
    assert one == provenance.run_seeds("ppo", "skimmer/Takeoff-v2", 3)  # a re-versioned level keeps them
    others = [
        provenance.run_seeds("ppo", "skimmer/Takeoff-v1", 4),
        provenance.run_seeds("sac", "skimmer/Takeoff-v1", 3),
        provenance.run_seeds("ppo", "skimmer/Takeoff-Weak-v1", 3),
    ]
    for o in others:
        assert o["model_seed"] != one["model_seed"] and abs(o["env_seed"] - one["env_seed"]) > 2**40


def test_a_record_of_a_changed_level_is_rerun(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 22: a record says what produced it (the level's fingerprint, the suite's digest, the
    commit), and one whose level changed, in its spec or in its dynamics, is re-run."""
    jobs = benchmark.plan_jobs(dict(TINY), tmp_path, 1)
    ref = next(j for j in jobs if j["kind"] == "reference")
    rec = {"metrics": {"episodes": ref["episodes"]}}
    assert benchmark.stale_reason(ref, rec) == "no level fingerprint (a record from before records carried one)"
    assert benchmark.stale_reason(ref, {**rec, "provenance": {"level_fingerprint": "0" * 64}}).startswith(
        "the level changed (its spec or dynamics): fingerprint 000000000000 -> "
    )
    fp = provenance.level_fingerprint("skimmer/Takeoff-v1")
    assert len({fp, provenance.level_fingerprint("skimmer/Takeoff-Weak-v1")}) == 2  # another spec
    # the same spec with other dynamics (here: one observation one float32 step off, once)
    import gymnasium as gym

    class Nudged(gym.Wrapper):  # type: ignore[type-arg]
        def step(self, action: Any) -> Any:
            obs, *rest = self.env.step(action)
            return (np.nextafter(obs, np.float32(np.inf)), *rest)

    make = gym.make
    monkeypatch.setattr(gym, "make", lambda *a, **k: Nudged(make(*a, **k)))
    provenance.level_fingerprint.cache_clear()
    try:
        assert provenance.level_fingerprint("skimmer/Takeoff-v1") != fp
    finally:
        monkeypatch.undo()
        provenance.level_fingerprint.cache_clear()
    assert provenance.level_fingerprint("skimmer/Takeoff-v1") == fp  # and reproducible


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


# --- damaged records, unique temporaries, the lock, an empty report (no training: fake runs) -----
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


@pytest.fixture()
def fake_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, fixed_constants: Path) -> list[str]:
    """The tiny suite's command line (one job at a time), with every job faked; the suite names
    the test's constants file (so a subprocess reads it too)."""
    monkeypatch.setattr(jobs, "train_run", _fake_train)
    monkeypatch.setattr(jobs, "reference_run", _fake_reference)
    suite = tmp_path / "tiny.yml"
    suite.write_text(yaml.safe_dump({**TINY, "normalization": str(fixed_constants)}))
    return ["--suite", str(suite), "--out", str(tmp_path / "bench"), "--jobs", "1", "--no-plots", "--reps", "50"]


DAMAGED = {
    "empty": b"",
    "truncated": b'{"config": {"n_steps": 6',
    "null": b"null",
    "a list": b"[1, 2]",
    "binary": b"\xff\xfe\x00",
    "a wrong section": b'{"config": 5, "metrics": [1]}',
}


def test_a_damaged_record_is_rerun_not_fatal(
    fake_runs: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Resuming reads every record first: one that cannot be read is re-run, with a warning, and
    the others still run (before, the first such file stopped the suite before any job ran)."""
    jobs = benchmark.plan_jobs(dict(TINY), tmp_path / "bench", 1)
    assert len(jobs) == len(DAMAGED)
    for job, data in zip(jobs, DAMAGED.values()):
        Path(job["record"]).parent.mkdir(parents=True, exist_ok=True)
        Path(job["record"]).write_bytes(data)
    res = benchmark.main(fake_runs + ["--no-report"])
    assert res["counts"] == {"done": len(DAMAGED), "skipped": 0, "failed": 0}
    err = capsys.readouterr().err
    for job in jobs:
        assert f"re-running {job['id']}: damaged record" in err
        assert isinstance(json.loads(Path(job["record"]).read_text()), dict)
    again = benchmark.main(fake_runs + ["--no-report"])
    assert again["counts"] == {"done": 0, "skipped": len(DAMAGED), "failed": 0}


def test_a_report_skips_damaged_records_and_refuses_without_any(
    fake_runs: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "bench"
    agg = benchmark.main(fake_runs)
    assert agg["per_level"]["skimmer/Takeoff-v1"]["ppo"]["runs"] == 2
    for name, data in DAMAGED.items():
        (out / "runs" / f"ppo__takeoff__{name.replace(' ', '_')}.json").write_bytes(data)
    (out / "reference" / "feedback__skim.json").write_text('{"algo": "feedback"}')  # parses, but no metrics
    capsys.readouterr()
    agg = benchmark.main(["--report", str(out), "--no-plots", "--reps", "50"])
    assert agg["per_level"]["skimmer/Takeoff-v1"]["ppo"]["runs"] == 2
    err = capsys.readouterr().err
    assert (
        err.count("skipping damaged record") == len(DAMAGED) + 1
        and "feedback__skim.json: no level, task, wall_s, metrics.return_mean" in err
    )
    # an empty folder (or one with only damaged records) refuses, and the docs' leaderboard stays
    docs = tmp_path / "doc.md"
    docs.write_text(f"# title\n\n{START}\nthe committed leaderboard\n{END}\n")
    for folder in (tmp_path / "empty", tmp_path / "damaged"):
        (folder / "runs").mkdir(parents=True)
        if folder.name == "damaged":
            (folder / "runs" / "ppo__takeoff__s0.json").write_text("")
        with pytest.raises(SystemExit, match="no usable record .*: nothing to report; .*doc.md is left as it is"):
            benchmark.main(["--report", str(folder), "--docs", str(docs), "--no-plots"])
        assert "the committed leaderboard" in docs.read_text()
        assert not (folder / "leaderboard.md").exists() and not (folder / "aggregate.json").exists()


def test_a_truncated_benchmark_json_is_set_aside_not_fatal(
    fake_runs: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """What a kill left when benchmark.json was written in place: both the report and the next
    run go on (the run keeps the damaged file as benchmark.json.damaged and starts a new history)."""
    out = tmp_path / "bench"
    benchmark.main(fake_runs + ["--no-report"])
    whole = (out / "benchmark.json").read_bytes()
    (out / "benchmark.json").write_bytes(whole[: len(whole) // 2])
    agg = benchmark.main(["--report", str(out), "--no-plots", "--reps", "50"])
    assert agg["benchmark"] == {} and "warning: damaged" in capsys.readouterr().err
    benchmark.main(fake_runs + ["--no-report"])
    assert (out / "benchmark.json.damaged").read_bytes() == whole[: len(whole) // 2]
    meta = json.loads((out / "benchmark.json").read_text())
    assert len(meta["invocations"]) == 1 and meta["suite"]["name"] == "tiny"
    (out / "benchmark.json").write_text('{"invocations": 3}')  # a variant: valid JSON of the wrong shape
    benchmark.main(fake_runs + ["--no-report"])
    assert len(json.loads((out / "benchmark.json").read_text())["invocations"]) == 1


def test_records_are_written_through_unique_temporaries(fake_runs: list[str], tmp_path: Path) -> None:
    """The temporary every process used to share (``<record>.tmp``), taken: by a half-written
    file of another process, or by anything else (here a folder), is no obstacle; nothing is left
    beside the records."""
    jobs = benchmark.plan_jobs(dict(TINY), tmp_path / "bench", 1)
    for job in jobs[:2]:
        Path(job["record"]).parent.mkdir(parents=True, exist_ok=True)
        Path(job["record"] + ".tmp").mkdir()
    res = benchmark.main(fake_runs + ["--no-report"])
    assert res["counts"] == {"done": len(jobs), "skipped": 0, "failed": 0}
    names = {p.name for folder in ("runs", "reference") for p in (tmp_path / "bench" / folder).iterdir()}
    assert names == {Path(j["record"]).name for j in jobs} | {Path(j["record"]).name + ".tmp" for j in jobs[:2]}


def test_a_second_run_on_one_folder_is_refused(fake_runs: list[str], tmp_path: Path) -> None:
    """Two processes on one output folder: the second stops before any job, naming the folder and
    the process that holds it; once that one ends, the folder is free."""
    out = tmp_path / "bench"
    other = hold_lock(out, benchmark.LOCK)
    try:
        with pytest.raises(SystemExit, match=f"{out} is in use by another process \\(pid {other.pid} "):
            benchmark.main(fake_runs)
        assert not (out / "runs").exists() and not (out / "benchmark.json").exists()
    finally:
        assert other.stdin is not None
        other.stdin.close()
        other.wait()
    assert benchmark.main(fake_runs + ["--no-report"])["counts"]["done"] == 6


# --- a suite with a failed run, or an empty aggregate, fails (exit status 1) ---------------------
_FAILING_SUITE = """
import runpy, sys
sys.path[:0] = [sys.argv[1], sys.argv[2]]  # tests/ and the repository root
import test_benchmark as tb
from train.benchmark import jobs

def failing(job):
    if job["seed"] == 1:
        raise RuntimeError("injected failure")
    return tb._fake_train(job)

jobs.train_run, jobs.reference_run = failing, tb._fake_reference
sys.argv = ["train.benchmark", *sys.argv[3:]]
runpy.run_module("train.benchmark", run_name="__main__")  # the package's __main__
"""


def test_a_suite_with_a_failed_run_exits_non_zero(fake_runs: list[str], tmp_path: Path) -> None:
    """``python -m train.benchmark`` with one run raising: the others run and are reported, and
    the process exits with status 1 (it printed "… 1 failed" and exited 0 before)."""
    import subprocess
    import sys

    script = tmp_path / "failing.py"
    script.write_text(_FAILING_SUITE)
    tests = Path(__file__).resolve().parent
    r = subprocess.run(
        [sys.executable, str(script), str(tests), str(tests.parent), *fake_runs],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 1, (r.returncode, r.stdout, r.stderr)
    assert "5 runs done, 0 skipped (finished before), 1 failed" in r.stdout
    assert "FAILED ppo__takeoff__s1: RuntimeError: injected failure" in r.stdout + r.stderr
    assert "train.benchmark: 1 of 6 runs failed" in r.stderr
    agg = json.loads((tmp_path / "bench" / "aggregate.json").read_text())  # the others are reported
    assert agg["per_level"]["skimmer/Takeoff-v1"]["ppo"]["runs"] == 1


def test_a_failed_run_fails_in_process_too_with_and_without_a_report(
    fake_runs: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def failing(job: dict[str, Any]) -> dict[str, Any]:
        if job["seed"] == 0:
            raise RuntimeError("injected failure")
        return _fake_train(job)

    monkeypatch.setattr(jobs, "train_run", failing)
    for extra in (["--no-report"], []):
        with pytest.raises(SystemExit, match=r"train.benchmark: 1 of 6 runs failed") as e:
            benchmark.main(fake_runs + extra)
        assert e.value.code != 0
    monkeypatch.setattr(jobs, "train_run", _fake_train)  # the retry runs the failed one only
    assert benchmark.main(fake_runs)["counts"] == {"done": 1, "skipped": 5, "failed": 0}


def test_an_empty_aggregate_fails_and_leaves_the_docs(
    fake_runs: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """References but no training record: no score of any run, so nothing measured."""
    docs = tmp_path / "doc.md"
    docs.write_text(f"# title\n\n{START}\nthe committed leaderboard\n{END}\n")
    benchmark.main(fake_runs + ["--no-report"])
    for p in (tmp_path / "bench" / "runs").glob("*.json"):
        p.unlink()
    with pytest.raises(SystemExit, match=r"nothing to report|the aggregate of .* is empty"):
        benchmark.main(["--report", str(tmp_path / "bench"), "--no-plots", "--reps", "50", "--docs", str(docs)])
    assert "the committed leaderboard" in docs.read_text()


def test_a_level_without_sound_constants_is_reported_in_raw_returns(
    fake_runs: list[str], tmp_path: Path, fixed_constants: Path
) -> None:
    """Issue 22.1: a level whose constants the file does not normalize (too few episodes, a wide
    interval, a changed fingerprint) is scored in raw returns, with the reason, and stays out of
    every normalized aggregate; the leaderboard says so."""
    constants_file(fixed_constants, {"skimmer/Takeoff-v1": (0.0, 20.0)}, normalized=False)
    benchmark.main(fake_runs)
    a = json.loads((tmp_path / "bench" / "aggregate.json").read_text())
    assert a["per_level"] == {} and a["overall"] == {} and a["normalization"] == {}
    assert a["not_normalized"] == {"skimmer/Takeoff-v1": "too few episodes (made so by the test)"}
    assert a["raw"]["skimmer/Takeoff-v1"]["ppo"]["returns"] == [10.0, 11.0]  # _fake_train: 10 + seed
    board = (tmp_path / "bench" / "leaderboard.md").read_text()
    assert "| *Takeoff-v1* | 10.50 [" in board and "Reported in raw returns" in board
    # a fingerprint that is not the level's now: the same
    constants_file(fixed_constants, {"skimmer/Takeoff-v1": (0.0, 20.0)})
    data = json.loads(fixed_constants.read_text())
    data["levels"]["skimmer/Takeoff-v1"]["fingerprint"] = "0" * 64
    fixed_constants.write_text(json.dumps(data))
    benchmark.main(["--report", str(tmp_path / "bench"), "--no-plots", "--reps", "50"])
    a = json.loads((tmp_path / "bench" / "aggregate.json").read_text())
    assert a["not_normalized"]["skimmer/Takeoff-v1"].startswith("the level changed since its constants were made")
    assert a["per_level"] == {} and "skimmer/Takeoff-v1" in a["raw"]


def test_a_level_the_reference_does_not_reach_is_reported_in_raw_returns(
    fake_runs: list[str], tmp_path: Path, fixed_constants: Path
) -> None:
    """Issue 22.1: where every run scores above the upper constant (its IQM interval wholly above
    1), the ratio would pretend: the level is reported in raw returns and says why."""
    constants_file(fixed_constants, {"skimmer/Takeoff-v1": (0.0, 5.0)})  # runs return 10 and 11
    benchmark.main(fake_runs)
    a = json.loads((tmp_path / "bench" / "aggregate.json").read_text())
    assert a["not_normalized"] == {"skimmer/Takeoff-v1": "the reference does not reach ppo (IQM interval above 1)"}
    assert a["per_level"] == {} and a["raw"]["skimmer/Takeoff-v1"]["ppo"]["runs"] == 2


# --- the statistics against a hand computation ---------------------------------------------------
def _run(level: str, seed: int, ret: float) -> dict[str, Any]:
    return {"algo": "a", "level": level, "seed": seed, "metrics": {"return_mean": ret}}


def test_normalize_score_matrix_and_the_aggregate_against_a_hand_computation() -> None:
    """Two levels, random 0 / planner 10 on L1 and random −4 / planner 4 on L2, four seeds:
    normalized scores by hand, and IQM, median, mean and optimality gap of them."""
    from scipy.stats import trim_mean  # type: ignore[import-untyped]

    from train.benchmark import stats as bench_stats

    assert bench_stats.normalize(5.0, (0.0, 10.0)) == 0.5
    assert bench_stats.normalize(-4.0, (-4.0, 4.0)) == 0.0 and bench_stats.normalize(8.0, (-4.0, 4.0)) == 1.5
    assert math.isnan(bench_stats.normalize(1.0, (2.0, 2.0)))

    def level(lo: float, hi: float, why: Any = None) -> dict[str, Any]:
        return {"lower": {"mean": lo}, "upper": {"mean": hi}, "normalized": why is None, "raw_because": why}

    constants = {"levels": {"L1": level(0.0, 10.0), "L2": level(-4.0, 4.0), "L3": level(1.0, 1.5, "span 0.50 < 1")}}
    norms = bench_stats.normalizers(constants)
    assert norms == {"L1": (0.0, 10.0), "L2": (-4.0, 4.0)}
    # seeds given out of order: the matrix is sorted by seed
    l1 = {3: 10.0, 0: 2.0, 2: 7.0, 1: 4.0}  # -> 0.2, 0.4, 0.7, 1.0
    l2 = {1: 0.0, 0: -2.0, 3: 8.0, 2: 2.0}  # -> 0.25, 0.5, 0.75, 1.5
    runs = [_run("L1", s, r) for s, r in l1.items()] + [_run("L2", s, r) for s, r in l2.items()]
    runs.append(_run("L3", 0, 1.2))
    want = np.array([[0.2, 0.25], [0.4, 0.5], [0.7, 0.75], [1.0, 1.5]])
    m = bench_stats.score_matrix(runs, norms, "a", ["L1", "L2"], 4)
    assert m is not None and np.allclose(m, want, rtol=0, atol=1e-15)
    assert bench_stats.score_matrix(runs, norms, "a", ["L1", "L2"], 5) is None  # too few seeds
    assert bench_stats.score_matrix(runs, norms, "a", ["L3"]) is None  # not normalized
    assert np.allclose(bench_stats.score_matrix(runs, norms, "a", ["L1"], 2), [[0.2], [0.4]])

    agg = bench_stats.aggregate(runs, constants, reps=200, plots=False)
    assert agg["not_normalized"] == {"L3": "span 0.50 < 1"}
    assert agg["raw"]["L3"]["a"]["returns"] == [1.2] and agg["raw"]["L3"]["a"]["iqm"] == 1.2
    assert sorted(agg["per_level"]) == ["L1", "L2"]
    # per level: IQM over 4 runs = mean of the middle two (rliable's trim_mean(x, 0.25))
    for level, col, iqm in (("L1", 0, (0.4 + 0.7) / 2), ("L2", 1, (0.5 + 0.75) / 2)):
        cell = agg["per_level"][level]["a"]
        assert cell["iqm"] == pytest.approx(iqm, abs=1e-12) == trim_mean(want[:, col], 0.25)
        assert cell["runs"] == 4 and cell["scores"] == pytest.approx(want[:, col].tolist(), abs=1e-15)
        assert cell["ci95"][0] <= cell["iqm"] <= cell["ci95"][1]
    # overall, over the 8 scores: sorted 0.2 0.25 0.4 0.5 0.7 0.75 1.0 1.5
    o = agg["overall"]["a"]
    assert o["levels"] == ["L1", "L2"] and o["runs_per_level"] == 4
    assert o["iqm"]["value"] == pytest.approx((0.4 + 0.5 + 0.7 + 0.75) / 4, abs=1e-12)
    assert o["iqm"]["value"] == pytest.approx(trim_mean(want.ravel(), 0.25), abs=1e-12)
    # median and mean: over the levels, of each level's mean score (0.575 and 0.75)
    assert o["median"]["value"] == pytest.approx((0.575 + 0.75) / 2, abs=1e-12)
    assert o["mean"]["value"] == pytest.approx(5.3 / 8, abs=1e-12)
    # optimality gap: mean of 1 − min(x, 1): (0.8 + 0.75 + 0.6 + 0.5 + 0.3 + 0.25 + 0 + 0) / 8
    assert o["optimality_gap"]["value"] == pytest.approx(3.2 / 8, abs=1e-12)
    for k in ("iqm", "median", "mean", "optimality_gap"):
        lo, hi = o[k]["ci95"]
        assert lo <= o[k]["value"] <= hi, k


# --- the aggregate, recomputed from the records (train.benchmark.verify) ----------------------------
def _skewed_train(job: dict[str, Any]) -> dict[str, Any]:
    """A faked run whose return grows with the square of its seed: an IQM unlike the mean."""
    rec = _fake_train(job)
    rec["metrics"] = {**rec["metrics"], "return_mean": 10.0 + float(job["seed"]) ** 2}
    return rec


def _broken(monkeypatch: pytest.MonkeyPatch, how: str) -> None:
    from rliable import metrics

    from train.benchmark import stats as bench_stats

    if how == "normalization shifted by -1":
        normalize = bench_stats.normalize
        monkeypatch.setattr(bench_stats, "normalize", lambda ret, norm: normalize(ret, norm) - 1.0)
    elif how == "IQM replaced by the mean":
        monkeypatch.setattr(metrics, "aggregate_iqm", lambda x: float(np.mean(x)))
    elif how == "a run dropped":
        score_matrix = bench_stats.score_matrix
        monkeypatch.setattr(
            bench_stats, "score_matrix", lambda *a: (lambda m: m if m is None else m[1:])(score_matrix(*a))
        )
    elif how == "the median of all scores":
        four = bench_stats.four_aggregates
        monkeypatch.setattr(
            bench_stats, "four_aggregates", lambda x: np.concatenate([four(x)[:1], [np.median(x)], four(x)[2:]])
        )


BROKEN = ["normalization shifted by -1", "IQM replaced by the mean", "a run dropped", "the median of all scores"]


@pytest.mark.parametrize("how", [None, *BROKEN])
def test_the_aggregate_is_checked_against_its_records(
    how: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 22.6 / 24: an aggregate that a broken bench_stats wrote (the mutations the audit found
    passing every test, and two more) disagrees with the records recomputed without bench_stats
    (scipy's trim_mean, numpy, rliable's interval estimates called directly); a sound one agrees."""
    from train.benchmark import verify as bench_verify

    suite = {**TINY, "seeds": 6, "levels": ["skimmer/Takeoff-v1", "skimmer/Skim-v1"]}
    path = tmp_path / "six.yml"
    path.write_text(yaml.safe_dump(suite))
    monkeypatch.setattr(jobs, "train_run", _skewed_train)
    monkeypatch.setattr(jobs, "reference_run", _fake_reference)
    if how is not None:
        _broken(monkeypatch, how)
    out = tmp_path / "bench"
    argv = ["--suite", str(path), "--out", str(out), "--jobs", "1", "--no-plots", "--reps", "50"]
    benchmark.main(argv)
    problems = bench_verify.verify(out)
    assert (problems == []) == (how is None), problems
    if how is None:
        benchmark.main(argv + ["--verify"])  # passes
    else:  # and --verify fails the suite
        with pytest.raises(SystemExit, match="disagrees with its records"):
            benchmark.main(argv + ["--verify"])


def test_quick_trains_afresh_and_verifies(
    fake_runs: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 22.6: a second ``--quick`` into one folder trained nothing and passed; --quick now
    refuses a folder that holds records, and ends with the check of its aggregate (exit status 1
    on a mismatch)."""
    out = tmp_path / "quick"
    argv = ["--quick", "--out", str(out), "--jobs", "1", "--no-plots", "--reps", "50"]
    agg = benchmark.main(argv)
    assert agg["counts"]["skipped"] == agg["counts"]["failed"] == 0 < agg["counts"]["done"]
    with pytest.raises(SystemExit, match=r"holds \d+ records already, and --quick trains every run afresh"):
        benchmark.main(argv)
    _broken(monkeypatch, "normalization shifted by -1")
    with pytest.raises(SystemExit, match="disagrees with its records"):
        benchmark.main(["--quick", "--out", str(tmp_path / "quick2"), "--jobs", "1", "--no-plots", "--reps", "50"])


def test_a_record_that_scored_the_best_checkpoint_is_rerun(tmp_path: Path) -> None:
    """Issue 22.4: runs were scored with the checkpoint the EvalCallback picked on validation
    episodes the budget does not count; a record from then is re-run, not mixed in."""
    train = next(j for j in benchmark.plan_jobs(dict(TINY), tmp_path, 1) if j["kind"] == "train")
    config = {**json.loads(json.dumps(train["hyperparameters"])), "threads": 1, "checkpoint_freq": 0}
    rec = {"provenance": _provenance(train), "seeds": _seeds(train), "config": config}
    assert (
        benchmark.stale_reason(train, rec)
        == "it scored the best checkpoint, not the final policy (a record from before)"
    )
    assert benchmark.stale_reason(train, {**rec, "best_checkpoint_metrics": {}}) is None


def _cells(**scores: list[float]) -> dict[str, dict[str, Any]]:
    from scipy.stats import trim_mean

    return {a: {"scores": x, "iqm": float(trim_mean(x, 0.25)), "runs": len(x)} for a, x in scores.items()}


def test_a_level_says_whether_it_separates_its_algorithms() -> None:
    """Issue 22.5: each level reports the spread between algorithms against the spread between
    seeds; one that does not separate them (a Kruskal–Wallis p of 0.05 or more, or IQMs within
    0.05 of each other: saturated) says so."""
    from train.benchmark import leaderboard as bench_report
    from train.benchmark import stats as bench_stats

    apart = bench_stats.discrimination(_cells(a=[0.1, 0.2, 0.15, 0.12, 0.18], b=[0.9, 0.95, 0.92, 0.97, 0.91]))
    assert apart is not None and apart["separates"] and apart["why"] is None
    assert apart["between_algorithms"] == pytest.approx(0.92 - 0.15, abs=0.02) and apart["kruskal_p"] < 0.05
    assert apart["between_seeds"] == pytest.approx(
        float(np.median([np.std([0.1, 0.2, 0.15, 0.12, 0.18], ddof=1), np.std([0.9, 0.95, 0.92, 0.97, 0.91], ddof=1)]))
    )
    mixed = bench_stats.discrimination(_cells(a=[0.1, 0.9, 0.5, 0.3, 0.7], b=[0.2, 0.8, 0.6, 0.4, 0.65]))
    assert mixed is not None and not mixed["separates"] and mixed["why"].startswith("Kruskal–Wallis p = ")
    close = bench_stats.discrimination(_cells(a=[0.99, 0.991, 0.992, 0.993], b=[1.0, 1.001, 1.002, 1.003]))
    assert close is not None and close["kruskal_p"] < 0.05 and not close["separates"]
    assert close["why"] == "IQMs within 0.010 < 0.05 (saturated)"
    tied = bench_stats.discrimination(_cells(a=[1.0, 1.0], b=[1.0, 1.0]))
    assert tied is not None and tied["kruskal_p"] == 1.0 and not tied["separates"]
    assert bench_stats.discrimination(_cells(a=[1.0, 0.5])) is None  # one algorithm: nothing to compare
    board = bench_report.leaderboard([], [], {"discrimination": {"skimmer/Skim-v1": close}}, {})
    assert "| Skim-v1 | a, b | 0.01 |" in board and "**no**: IQMs within 0.010 < 0.05 (saturated)" in board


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


# --- a submitted agent (train.benchmark.submission) -------------------------------------------------------
def _overspending_agent(env_id: str, *, make_env: Any, budget: int, seed: int) -> Any:
    venv = make_env(4)
    venv.reset()
    while True:  # never stops by itself: the budget stops it
        venv.step(np.zeros((4, 2), np.float32))


def _peeking_agent(env_id: str, *, make_env: Any, budget: int, seed: int) -> Any:
    venv = make_env(2)
    venv.reset()
    venv.get_state()  # privileged: refused
    return lambda obs: np.zeros((len(obs), 2), np.float32)


def test_a_submitted_agent_runs_under_the_protocol(tmp_path: Path) -> None:
    """Issue 22: ``--agent module:factory`` runs any agent with train.benchmark.submission's interface on
    the suite's levels, seeds, budget, held-out episodes and references, in place of the suite's
    algorithms; its records are scored and resumed like every run's."""
    suite = tmp_path / "tiny.yml"
    suite.write_text(yaml.safe_dump(TINY))
    out = tmp_path / "bench"
    argv = ["--suite", str(suite), "--out", str(out), "--jobs", "1", "--no-plots", "--reps", "50"]
    agent = ["--agent", "examples.submission_agent:constant_search"]
    agg = benchmark.main(argv + agent + ["--verify"])
    assert agg["counts"] == {"done": 6, "skipped": 0, "failed": 0}
    recs = _records(out)
    assert sorted(recs) == ["constant_search__takeoff__s0.json", "constant_search__takeoff__s1.json"]
    for r in recs.values():
        assert r["lib"] == "agent" and r["agent"] == "examples.submission_agent:constant_search"
        assert r["training_steps"] == (2048 // (25 * 16)) * 25 * 16 <= r["budget_steps"] == 2048
        assert r["metrics"]["episodes"] == 40 and r["metrics"]["seeds"] == [2_000_000, 2_000_039]
        assert r["seeds"] == bench_run.record_seeds(
            provenance.run_seeds("constant_search", r["level"], r["seed"]), {"n_envs": 16}
        )
    assert "constant_search" in agg["per_level"]["skimmer/Takeoff-v1"]
    assert benchmark.main(argv + agent)["counts"] == {"done": 0, "skipped": 6, "failed": 0}  # resumed


@pytest.mark.parametrize(
    "agent, why",
    [("_overspending_agent", "BudgetExceeded: the agent asked for env steps"), ("_peeking_agent", "get_state")],
)
def test_an_agent_past_its_budget_or_its_rules_fails_its_run(
    agent: str, why: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A step past the budget, or a privileged call (the exact state), fails the run, naming it."""
    suite = tmp_path / "tiny.yml"
    suite.write_text(yaml.safe_dump({**TINY, "seeds": 1, "references": {"names": ["random"]}}))
    argv = ["--suite", str(suite), "--out", str(tmp_path / "b"), "--jobs", "1", "--no-report"]
    with pytest.raises(SystemExit, match="1 of 2 runs failed"):
        benchmark.main(argv + ["--agent", f"test_benchmark:{agent}"])
    printed = capsys.readouterr()
    assert why in printed.out + printed.err
    assert not list((tmp_path / "b" / "runs").glob("*.json"))
    with pytest.raises(ValueError, match="module:factory"):
        benchmark.main(argv + ["--agent", "no_colon"])


def test_sample_efficiency_curves_per_level_from_the_learning_curves(tmp_path: Path) -> None:
    """Issue 22: per level and algorithm, the IQM over runs of the normalized validation return at
    each evaluation step (only the steps every run reached), with a bootstrap interval; the plot
    has a panel per level."""
    from scipy.stats import trim_mean

    from train.benchmark import stats as bench_stats

    def run(seed: int, rets: list[float], steps: list[int]) -> dict[str, Any]:
        curve = {"timesteps": steps, "return_mean": rets}
        return {"algo": "ppo", "level": "L", "seed": seed, "learning_curve": curve}

    rets = [[1.0, 5.0, 9.0], [2.0, 4.0, 8.0], [0.0, 6.0, 10.0], [3.0, 3.0, 7.0]]
    runs = [run(k, r, [1000, 2000, 3000]) for k, r in enumerate(rets)]
    runs.append(run(9, [5.0, 5.0], [1000, 2000]))  # stopped early: the 3000-step point is left out
    runs.append({"algo": "sac", "level": "L", "seed": 0, "learning_curve": None})  # none: no sac curve
    curves = bench_stats.sample_efficiency(runs, {"L": (0.0, 10.0)}, reps=200)
    c = curves["L"]["ppo"]
    assert c["timesteps"] == [1000, 2000] and c["runs"] == 5 and "sac" not in curves["L"]
    for k in range(2):
        x = np.array([r[k] for r in rets] + [5.0]) / 10.0
        assert c["iqm"][k] == pytest.approx(float(trim_mean(x, 0.25)), abs=1e-12)
        assert c["ci95"][0][k] <= c["iqm"][k] <= c["ci95"][1][k]
    from train.benchmark import aggregate_plots

    assert aggregate_plots.curve_plot(tmp_path, curves) == ["sample_efficiency.png"]
    assert (tmp_path / "sample_efficiency.png").stat().st_size > 0


def test_an_aggregate_names_its_constants_and_a_changed_file_fails_the_check(
    fake_runs: list[str], tmp_path: Path, fixed_constants: Path
) -> None:
    """Issue 22.1: the aggregate records which constants file (and its sha256) scaled it;
    train.benchmark.verify reads that file, so constants edited after the report are caught."""
    from train.benchmark import verify as bench_verify

    benchmark.main(fake_runs)
    out = tmp_path / "bench"
    agg = json.loads((out / "aggregate.json").read_text())
    assert agg["constants"]["path"] == str(fixed_constants) and len(agg["constants"]["sha256"]) == 64
    assert bench_verify.verify(out) == []
    data = json.loads(fixed_constants.read_text())
    data["levels"]["skimmer/Takeoff-v1"]["upper"]["mean"] = 21.0
    fixed_constants.write_text(json.dumps(data))
    problems = bench_verify.verify(out)
    assert any("sha256 differs" in p for p in problems), problems
    assert any(p.startswith("normalization of skimmer/Takeoff-v1: upper") for p in problems), problems


def test_the_committed_v0_aggregate_still_agrees_with_its_records() -> None:
    """results/benchmark/ predates the fixed constants (its references set the scale): the check
    reads it the way it was made."""
    from train import RESULTS
    from train.benchmark import verify as bench_verify

    assert bench_verify.verify(RESULTS / "benchmark") == []


def test_the_front_doors_names_are_not_module_names() -> None:
    """``from train.benchmark import X`` must give the module X where one exists: a front-door
    name equal to a module's would shadow it until something imported the module first."""
    import pkgutil

    modules = {m.name for m in pkgutil.iter_modules(benchmark.__path__)}
    assert modules and not set(benchmark.__all__) & modules
    assert all(getattr(benchmark, name) is not None for name in benchmark.__all__)
