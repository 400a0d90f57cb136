"""The benchmark's statistics (train.benchmark.stats): normalized scores and the aggregate against
a hand computation, the aggregate recomputed from its records (train.benchmark.verify), whether
a level separates its algorithms, and sample-efficiency curves."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

pytest.importorskip("rliable")
pytest.importorskip("tqdm")

from benchmark_helpers import TINY, _fake_reference, _fake_train  # noqa: E402  (pytest puts tests/ on sys.path)
from train import benchmark  # noqa: E402
from train.benchmark import (
    jobs,  # noqa: E402
)

# every test reads the fixed constants (conftest.py), not the committed file
pytestmark = pytest.mark.usefixtures("fixed_constants")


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


def test_verify_computes_the_iqm_as_scipy_trim_mean_defines_it() -> None:
    """verify's IQM is numpy (scipy's call overhead was most of the check's time); it must be
    scipy.stats.trim_mean(x, 0.25) for every size, whatever the cut rounds to."""
    from scipy.stats import trim_mean

    from train.benchmark import verify as bench_verify

    rng = np.random.default_rng(0)
    for n in range(1, 41):
        x = rng.standard_normal(n) * 10.0 ** rng.integers(-3, 4)
        assert bench_verify._iqm(x) == pytest.approx(float(trim_mean(x, 0.25)), rel=1e-13, abs=1e-300), n
    m = rng.standard_normal((5, 3))  # a runs x levels matrix: the IQM of all its scores
    assert bench_verify._iqm(m) == pytest.approx(float(trim_mean(m.ravel(), 0.25)), rel=1e-13)


def test_the_committed_v0_aggregate_still_agrees_with_its_records() -> None:
    """results/benchmark/ predates the fixed constants (its references set the scale): the check
    reads it the way it was made."""
    from train import RESULTS
    from train.benchmark import verify as bench_verify

    assert bench_verify.verify(RESULTS / "benchmark") == []
