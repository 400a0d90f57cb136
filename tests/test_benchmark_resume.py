"""Resuming the benchmark (train.benchmark): which records are current (the settings, the
level's fingerprint, the scored policy), each run's own random streams, and damaged records,
unique temporaries, the folder's lock and a truncated benchmark.json (faked runs)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rliable")
pytest.importorskip("tqdm")

from benchmark_helpers import TINY, _provenance, _seeds  # noqa: E402  (pytest puts tests/ on sys.path)
from test_files import hold_lock  # noqa: E402
from train import benchmark, provenance  # noqa: E402
from train.benchmark.leaderboard import END, START  # noqa: E402

# every test reads the fixed constants (conftest.py), not the committed file
pytestmark = pytest.mark.usefixtures("fixed_constants")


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


# --- damaged records, unique temporaries, the lock, an empty report (no training: fake runs) -----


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
