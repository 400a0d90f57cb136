"""A benchmark suite with a failed run or an empty aggregate fails (exit status 1), and a level
without sound normalization constants is reported in raw returns (train.benchmark, faked runs)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("rliable")
pytest.importorskip("tqdm")

from benchmark_helpers import _fake_train, constants_file  # noqa: E402  (pytest puts tests/ on sys.path)
from train import benchmark  # noqa: E402
from train.benchmark import (
    jobs,  # noqa: E402
)
from train.benchmark.leaderboard import END, START  # noqa: E402

# every test reads the fixed constants (conftest.py), not the committed file
pytestmark = pytest.mark.usefixtures("fixed_constants")


# --- a suite with a failed run, or an empty aggregate, fails (exit status 1) ---------------------
_FAILING_SUITE = """
import runpy, sys
sys.path[:0] = [sys.argv[1], sys.argv[2]]  # tests/ and the repository root
import benchmark_helpers as tb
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
