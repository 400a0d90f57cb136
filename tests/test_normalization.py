"""The benchmark's fixed normalization constants (train.benchmark.normalization): their statistics, the
episodes behind them, the committed file, and seeds that no test episode shares (issue 22.1)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy import stats  # type: ignore[import-untyped]

import skimmer
from train import EVAL_CALLBACK_SEED, EVAL_SEED, GRID_SEED, SENSITIVITY_SEED, provenance
from train.benchmark import normalization
from train.evaluate import evaluate

TAKEOFF = "skimmer/Takeoff-v1"


def test_a_mean_interval_is_students_t_and_a_span_combines_both_ends() -> None:
    x = [1.0, 2.0, 4.0, 7.0]
    m = normalization.mean_interval(x)
    half = stats.t.ppf(0.975, 3) * np.std(x, ddof=1) / 2.0  # sqrt(4) = 2
    assert m["mean"] == 3.5 and m["n"] == 4 and m["sd"] == pytest.approx(np.std(x, ddof=1), rel=1e-15)
    assert m["half_width"] == pytest.approx(half, rel=1e-12) and m["ci95"] == pytest.approx([3.5 - half, 3.5 + half])
    assert normalization.mean_interval([2.0]) == {"mean": 2.0, "sd": None, "n": 1, "ci95": None, "half_width": None}
    assert normalization.mean_interval([])["mean"] is None
    lo = {"mean": -10.0, "half_width": 0.3}
    hi = {"mean": 30.0, "half_width": 0.4}
    s = normalization.span_interval(lo, hi)
    assert s is not None and s["value"] == 40.0 and s["half_width"] == pytest.approx(0.5, rel=1e-15)
    assert s["ci95"] == pytest.approx([39.5, 40.5]) and s["relative_half_width"] == pytest.approx(0.5 / 40.0)
    assert normalization.span_interval(lo, {"mean": 1.0, "half_width": None}) is None


def _rec(level: str, rets: list[float], reference: str = "planner") -> dict[str, Any]:
    return {
        "level": level,
        "reference": reference,
        "settings": {},
        "seed": normalization.NORMALIZATION_SEED,
        "fingerprint": "f",
        "episodes": {"ret": rets, "success": [True] * len(rets), "cpu_s": 1.0},
    }


def test_a_level_is_normalized_only_with_enough_episodes_a_span_and_a_narrow_interval() -> None:
    rng = np.random.default_rng(0)
    lower = _rec("L", list(rng.normal(-30.0, 1.0, 1000)), "random")
    tight = _rec("L", list(rng.normal(16.0, 0.2, 40)))
    c = normalization.constants(lower, tight)
    assert c["normalized"] and c["raw_because"] is None and c["span"]["relative_half_width"] < normalization.TARGET
    assert c["lower"]["seeds"] == [normalization.NORMALIZATION_SEED, normalization.NORMALIZATION_SEED + 999]
    few = normalization.constants(lower, _rec("L", [16.0] * (normalization.MIN_EPISODES - 1)))
    assert not few["normalized"] and few["raw_because"].startswith("too few episodes (1000 lower, 19 upper")
    close = normalization.constants(lower, _rec("L", list(rng.normal(-29.5, 0.1, 40))))
    assert not close["normalized"] and "beats the lower by 0." in close["raw_because"]
    wide = normalization.constants(lower, _rec("L", list(rng.normal(16.0, 40.0, 20))))
    assert not wide["normalized"] and "95 % interval is ±" in wide["raw_because"]
    assert "(target ±2 %)" in wide["raw_because"]


def test_run_draws_its_own_seeds_resumes_and_sets_aside_stale_records(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A tiny run on Takeoff-v1: the random policy's episodes are train.evaluate's on the
    constants' seed block, the planner's are Planner.episode's; a second run with no budget adds
    nothing; a record made with other settings is renamed .stale and started afresh."""
    from skimmer.tools.planner import Planner

    monkeypatch.setattr(normalization, "MIN_EPISODES", 3)
    monkeypatch.setattr(normalization, "RANDOM_CHUNK", 50)
    small = {"horizon": 4, "samples": 16, "iters": 1, "elites": 4, "nominal": False, "threads": 1}
    monkeypatch.setattr(normalization, "reference_settings", lambda env_id: dict(small))
    out = tmp_path / "norm"
    import time

    c0 = time.process_time()
    c = normalization.run(out, [TAKEOFF], cpu_hours=1.0, target=1.0, chunk={"takeoff": 3})
    spent = time.process_time() - c0
    assert c[TAKEOFF]["normalized"], c[TAKEOFF]["raw_because"]
    low = json.loads((out / "random__takeoff.json").read_text())
    up = json.loads((out / "planner__takeoff.json").read_text())
    assert low["fingerprint"] == up["fingerprint"] == provenance.level_fingerprint(TAKEOFF)
    want = evaluate(TAKEOFF, "random", 50, normalization.NORMALIZATION_SEED, threads=1, per_episode=True)
    assert low["episodes"]["ret"] == want["per_episode"]["ret"]
    pl = Planner(TAKEOFF, **small)
    mine = [pl.episode(normalization.NORMALIZATION_SEED + k) for k in range(3)]
    pl.close()
    assert up["episodes"]["ret"] == [e["ret"] for e in mine]
    assert up["episodes"]["success"] == [e["success"] for e in mine] and up["episodes"]["fallbacks"] == 0
    assert low["episodes"]["success"] == [bool(x) for x in want["per_episode"]["success"]]
    # CPU time: positive, and no more than the process used while the run ran
    assert 0 < up["episodes"]["cpu_s"] <= spent and 0 < low["episodes"]["cpu_s"] <= spent
    assert low["commit"] == up["commit"] == provenance.commit() and low["settings"] == {"policy": "random"}
    assert c[TAKEOFF]["upper"]["success_rate"] == float(np.mean(up["episodes"]["success"]))
    assert c[TAKEOFF]["upper"]["cpu_s"] == up["episodes"]["cpu_s"]
    before = (out / "planner__takeoff.json").read_bytes()
    normalization.run(out, [TAKEOFF], cpu_hours=1.0, target=1.0, chunk={"takeoff": 3})  # met: nothing to add
    assert (out / "planner__takeoff.json").read_bytes() == before
    # promote: every registered id gets an entry, the records are copied beside the file
    dst, recs = tmp_path / "normalization.json", tmp_path / "records"
    data = normalization.promote(out, dst, recs, target=1.0)
    assert set(data["levels"]) == {t["id"] for t in skimmer.tasks()}
    assert data["levels"][TAKEOFF]["normalized"] and not data["levels"]["skimmer/Skim-v1"]["normalized"]
    assert (recs / "random__takeoff.json").read_bytes() == (out / "random__takeoff.json").read_bytes()
    loaded = normalization.load_constants(dst)
    assert loaded["levels"][TAKEOFF]["normalized"] and loaded["sha256"]
    monkeypatch.setattr(normalization, "reference_settings", lambda env_id: {**small, "horizon": 3})
    normalization.run(out, [TAKEOFF], cpu_hours=0.0, target=1.0)
    assert (out / "planner__takeoff.json.stale").read_bytes() == before  # kept, not deleted
    said = capsys.readouterr().out
    assert (
        "planner__takeoff.json: made for another level, fingerprint or settings; set aside as planner__takeoff.json.stale"
        in said
    )


def test_a_budget_of_one_chunk_runs_one_chunk_of_the_cheapest_level(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No CPU budget: nothing runs. A budget smaller than a chunk: the lower ends (one chunk each),
    then one chunk of the upper end of the level that costs least to finish, ties by id (here the
    two levels cost the same guess, and "skimmer/Takeoff-Weak-v1" sorts first)."""
    monkeypatch.setattr(normalization, "MIN_EPISODES", 3)
    monkeypatch.setattr(normalization, "RANDOM_CHUNK", 50)
    small = {"horizon": 4, "samples": 16, "iters": 1, "elites": 4, "nominal": False, "threads": 1}
    monkeypatch.setattr(normalization, "reference_settings", lambda env_id: dict(small))
    weak = "skimmer/Takeoff-Weak-v1"
    out = tmp_path / "norm"
    normalization.run(out, [TAKEOFF, weak], cpu_hours=0.0, target=1.0, chunk={"takeoff": 2})
    assert sorted(p.name for p in out.glob("*.json")) == []
    normalization.run(out, [TAKEOFF, weak], cpu_hours=1e-7, target=1.0, chunk={"takeoff": 2})
    names = sorted(p.name for p in out.glob("*.json"))
    assert names == ["planner__takeoff-weak.json", "random__takeoff-weak.json", "random__takeoff.json"]
    up = json.loads((out / "planner__takeoff-weak.json").read_text())
    assert len(up["episodes"]["ret"]) == 2  # one chunk
    for r in ("random__takeoff.json", "random__takeoff-weak.json"):
        assert len(json.loads((out / r).read_text())["episodes"]["ret"]) == 50


def test_the_cheapest_level_to_finish_runs_first() -> None:
    """The scheduler's estimate of what a level still costs: the minimum's episodes at their
    measured (or, before any, the task's guessed) cost; past it, the episodes the target needs
    beyond those run, at their mean cost; 0 once met; inf where it cannot be met."""
    lo = {"mean": -30.0, "half_width": 0.01}
    none = _rec(TAKEOFF, [])
    assert normalization._cost_left(none, lo, 0.02) == normalization.MIN_EPISODES * normalization.PRIOR_CPU_S["takeoff"]
    skim = _rec("skimmer/Skim-v1", [])
    assert normalization._cost_left(skim, lo, 0.02) == normalization.MIN_EPISODES * normalization.PRIOR_CPU_S["skim"]
    part = _rec(TAKEOFF, [16.0, 16.2])  # cpu_s 1.0 for both: 0.5 s each
    assert normalization._cost_left(part, lo, 0.02) == (normalization.MIN_EPISODES - 2) * 0.5
    rets = [16.0 + 0.5 * ((-1) ** k) for k in range(40)]
    rec = _rec(TAKEOFF, rets)
    rec["episodes"]["cpu_s"] = 40.0  # 1 s each
    hi = normalization.mean_interval(rets)
    span = hi["mean"] - lo["mean"]
    for target in (0.001, 0.002):  # a tight target: more episodes needed
        need = 40 * hi["half_width"] ** 2 / ((target * span) ** 2 - lo["half_width"] ** 2)
        assert normalization._cost_left(rec, lo, target) == pytest.approx(max(need - 40, 0.0) * 1.0, rel=1e-12)
    assert normalization._cost_left(rec, lo, 0.02) == 0.0  # met
    assert (
        normalization._cost_left(rec, {"mean": -30.0, "half_width": 100.0}, 0.02) == math.inf
    )  # the lower end alone is too wide
    assert normalization._cost_left(rec, {"mean": 15.9, "half_width": 0.1}, 0.02) == math.inf  # no span


# --- the committed file ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def committed() -> dict[str, Any]:
    path = normalization.CONSTANTS
    if not path.exists():
        pytest.fail(f"{path} is missing: python -m train.benchmark.normalization promote runs/normalization")
    return dict(json.loads(path.read_text()))


def test_the_committed_constants_cover_every_id_and_are_current(committed: dict[str, Any]) -> None:
    """Every id has an entry, made on the level as it is now and with the suite's planner settings
    now (a change of dynamics, spec or settings makes the constants stale: remake them,
    `python -m train.benchmark.normalization run` then `promote`)."""
    assert set(committed["levels"]) == {t["id"] for t in skimmer.tasks()}
    for lv, c in committed["levels"].items():
        assert c["fingerprint"] == provenance.level_fingerprint(lv), f"{lv}: its constants are stale"
        assert c["upper"]["settings"] == normalization.reference_settings(lv), f"{lv}: made with other planner settings"


def test_the_committed_constants_recompute_from_their_records(committed: dict[str, Any]) -> None:
    """Each normalized level's ends and interval come from the committed episode records, and meet
    the target; the records are the seeds' block, in order."""
    folder = normalization.ROOT / committed["records"]
    normalized = 0
    for lv, c in committed["levels"].items():
        slug = lv.split("/", 1)[1].rsplit("-v", 1)[0].lower()
        paths = {r: folder / f"{r}__{slug}.json" for r in ("random", "planner")}
        if not c["normalized"]:
            assert c["raw_because"]
            continue
        normalized += 1
        low, up = (json.loads(paths[r].read_text()) for r in ("random", "planner"))
        assert normalization.constants(low, up, committed["target"]) == c
        assert c["span"]["relative_half_width"] <= committed["target"] == normalization.TARGET
        assert c["span"]["value"] >= normalization.MIN_SPAN
        assert c["upper"]["settings"]["nominal"] is False  # the exact state, on every level
        assert c["upper"]["mean"] == pytest.approx(float(np.mean(up["episodes"]["ret"])), rel=1e-12)
    assert normalized >= 2, "the two tasks at least"


def test_the_constants_seeds_are_no_other_episodes_seeds(committed: dict[str, Any]) -> None:
    """The constants' episodes share no seed with the held-out test episodes, the validation
    episodes, the constant grid, the sensitivity episodes or any training env."""
    used = [c[end]["seeds"] for c in committed["levels"].values() for end in ("lower", "upper") if c[end]["seeds"]]
    lo, hi = min(s[0] for s in used), max(s[1] for s in used)
    assert lo >= normalization.NORMALIZATION_SEED == committed["seed"]
    for block in (EVAL_CALLBACK_SEED, EVAL_SEED, GRID_SEED, SENSITIVITY_SEED):
        assert block + 1_000_000 <= lo or block >= hi + 1, block  # each block spans under 10^6 seeds
    assert hi < 2**62  # the training envs' seeds (train.provenance.run_seeds) lie above


def test_the_normalization_rule_at_its_boundaries() -> None:
    """Exactly MIN_EPISODES episodes, a span of exactly MIN_SPAN, an interval of exactly the
    target: each is enough. Two episodes give a spread; a span of 1 is a span."""
    two = normalization.mean_interval([1.0, 3.0])
    assert two["n"] == 2 and two["sd"] == pytest.approx(math.sqrt(2.0)) and two["half_width"] is not None
    one = normalization.span_interval({"mean": 0.0, "half_width": 0.03}, {"mean": 1.0, "half_width": 0.04})
    assert one is not None and one["relative_half_width"] == pytest.approx(0.05)
    n = normalization.MIN_EPISODES
    lower = _rec("L", [-1.0, 1.0] * (n // 2), "random")  # mean 0
    upper = _rec("L", [normalization.MIN_SPAN] * n)  # the span: exactly MIN_SPAN
    c = normalization.constants(lower, upper, target=1.0)
    assert c["normalized"], c["raw_because"]  # n = MIN_EPISODES both, span = MIN_SPAN exactly
    assert c["span"]["value"] == normalization.MIN_SPAN
    rel = c["span"]["relative_half_width"]
    assert normalization.constants(lower, upper, target=rel)["normalized"]  # at the target exactly
    wide = normalization.constants(lower, upper, target=rel * 0.999)
    assert wide["raw_because"] == (
        f"the span's 95 % interval is ±{100 * rel:.1f} % of the span after {n} upper episodes (target ±{100 * rel * 0.999:g} %)"
    )
    short = normalization.constants(_rec("L", [-1.0, 1.0] * (n // 2 - 1) + [0.0], "random"), upper, target=1.0)
    assert short["raw_because"].startswith(f"too few episodes ({n - 1} lower, {n} upper")
    assert c["lower"]["seeds"] == [normalization.NORMALIZATION_SEED, normalization.NORMALIZATION_SEED + n - 1]
    assert c["upper"]["success_rate"] == 1.0


def test_status_names_every_level_even_one_with_no_episode(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A level whose planner has not started yet is listed too (it used to be left out)."""
    import skimmer

    assert normalization.main(["status", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    ids = [t["id"] for t in skimmer.tasks()]
    assert len(lines) == len(ids) and all(any(ln.startswith(i + " ") for ln in lines) for i in ids)
    assert all(ln.endswith("no random and planner episodes yet") for ln in lines)


def test_status_of_the_committed_records_states_the_committed_constants(capsys: pytest.CaptureFixture[str]) -> None:
    """Each level's status line gives what the constants file holds: both ends' means and episode
    counts, the span's interval and whether the level is normalized (or why not)."""
    import math

    assert normalization.main(["status", str(normalization.RECORDS)]) == 0
    lines = {ln.split()[0]: ln for ln in capsys.readouterr().out.splitlines()}
    committed = json.loads(normalization.CONSTANTS.read_text())["levels"]
    assert sorted(lines) == sorted(committed)
    for lv, c in committed.items():
        ln = lines[lv]
        lo, hi = c["lower"], c["upper"]
        assert f"lower {lo['mean']:9.2f} (n {lo['n']:5d})" in ln and f"upper {hi['mean']:9.2f} (n {hi['n']:4d}," in ln
        assert f"{hi['cpu_s'] / 3600:.2f} CPU-h)" in ln
        rel = c["span"]["relative_half_width"]
        assert f"span ±{100 * rel:.1f} %" in ln and not math.isnan(rel)
        assert ln.endswith("  normalized") if c["normalized"] else ln.endswith("  raw: " + str(c["raw_because"]))
