"""Every report reads a task's metrics from the core's registry (``skimmer.registry.metrics``), not
its name: evaluate's results and table, the leaderboard's and the sensitivity table's headline,
the planner's default terminal value and summary, which controllers a task has, the datasets'
medium policy (issue 25.1). The throwaway task of tests/test_new_task.py runs them on a task the
code has never heard of."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import skimmer
from skimmer import _core, controllers, registry
from skimmer.rollout import Episodes

TAKEOFF, SKIM = "skimmer/Takeoff-v1", "skimmer/Skim-v1"


def _episodes(env_id: str, **arrays: Any) -> Episodes:
    n = len(next(iter(arrays.values())))
    base: dict[str, Any] = {k: np.zeros(n) for k in Episodes.PER_EPISODE}
    base.update(success=np.zeros(n, bool), broke=np.zeros(n, bool), budget_exceeded=np.zeros(n, bool))
    base.update(arrays)
    return Episodes.of(env_id, 0, base, skimmer.constants(), {})


def test_every_episode_value_a_metric_may_name_is_computed() -> None:
    ep = _episodes(SKIM, t=np.array([0.5, 0.0, 2.0]), x=np.array([0.1, 0.0, 1.0]), ret=np.array([1.0, 2.0, 3.0]))
    for of in _core.EPISODE_VALUES:
        assert ep.value(of).shape == (3,), of
    assert list(ep.value("speed")) == [0.2, 0.0, 0.5]  # x / t, and 0 for an episode of no time
    assert list(ep.value("ret")) == [1.0, 2.0, 3.0]
    with pytest.raises(KeyError, match="not a per-episode value"):
        ep.value("height")


def test_a_metric_filters_scales_and_aggregates_as_it_says() -> None:
    f = skimmer.constants()["frequency"]
    ep = _episodes(
        TAKEOFF,
        success=np.array([True, False, True, True]),
        last_break_time=np.array([0.01, 0.5, 0.03, 0.02]),
    )
    by = {m["name"]: m for m in registry.metrics(TAKEOFF)}
    # over successes only; per the period (s -> wingbeats); factor 1e3 (s -> ms)
    assert list(ep.metric_values(by["takeoff_ms_median"])) == pytest.approx([10.0, 30.0, 20.0])
    assert ep.metric(by["takeoff_ms_median"]) == pytest.approx(20.0)
    assert ep.metric(by["takeoff_ms_p90"]) == pytest.approx(float(np.quantile([10.0, 30.0, 20.0], 0.9)))
    assert ep.metric(by["takeoff_beats_median"]) == pytest.approx(0.02 * f)
    assert ep.metric(by["success_rate"]) == 0.75
    none = _episodes(TAKEOFF, success=np.zeros(2, bool), last_break_time=np.full(2, np.nan))
    assert none.metric(by["takeoff_ms_median"]) is None  # no success: nothing to take the median of


def test_summarize_reports_exactly_the_tasks_metrics() -> None:
    from train.evaluate import ci_key, summarize

    assert [ci_key(n) for n in ("success_rate", "speed_ms_mean", "takeoff_ms_p90")] == [
        "success_ci95",
        "speed_ms_ci95",
        "takeoff_ms_p90_ci95",
    ]
    ep = _episodes(
        SKIM,
        t=np.array([1.0, 1.0]),
        x=np.array([0.2, 0.3]),
        broke=np.array([False, True]),
        success=np.array([True, False]),
    )
    r = summarize(SKIM, ep)
    for m in registry.metrics(SKIM):
        assert m["name"] in r and ci_key(m["name"]) in r, m["name"]
    assert not any(k.startswith("takeoff_") for k in r)  # Takeoff's metrics are Takeoff's
    assert r["speed_ms_mean"] == pytest.approx(0.25)
    assert r["speed_cmin_mean"] == pytest.approx(0.25 / skimmer.constants()["c_min"])
    assert r["break_rate"] == 0.5 and r["success_rate"] == 0.5 and r["successes"] == 1
    assert r["distance_mm_mean"] == 0.0  # x_before_break, in mm


def test_the_table_has_a_column_per_metric() -> None:
    from train.evaluate import summarize, table

    ep = _episodes(TAKEOFF, success=np.array([True, True]), last_break_time=np.array([0.01, 0.02]))
    r = {"policy": "p", "env_id": TAKEOFF, **summarize(TAKEOFF, ep)}
    head = table([r]).splitlines()[0]
    for m in registry.metrics(TAKEOFF):
        assert m["name"] in head
    assert "effort_mean" in head and "wing_energy_uj_mean µJ" in head
    assert "success_rate % [95 % CI]" in head
    assert "| 100.0 [" in table([r])  # a rate in per cent


def test_headline_is_one_per_task_and_drives_the_leaderboard() -> None:
    from train.benchmark.leaderboard import _task_metric

    for env_id in registry.nominal().values():
        assert sum(m["headline"] for m in registry.metrics(env_id)) == 1
    assert registry.headline(TAKEOFF)["name"] == "takeoff_ms_median"
    assert registry.headline(SKIM)["name"] == "speed_ms_mean"
    # over runs: the median of a median, the mean of a mean
    assert _task_metric("takeoff", [{"takeoff_ms_median": v} for v in (10.0, 30.0, 11.0)]) == "11"
    assert _task_metric("skim", [{"speed_ms_mean": v} for v in (0.1, 0.2, 0.6)]) == "0.3"
    assert _task_metric("skim", [{}]) == "—"


def test_planner_default_value_comes_from_what_the_task_does(monkeypatch: pytest.MonkeyPatch) -> None:
    from skimmer.tools import planner

    assert planner._default_value(TAKEOFF) == "shaped"  # a bonus after success_beats airborne
    assert planner._default_value("skimmer/Skim-Shaky-v1") == "survival"  # reaching the horizon
    spec = dict(registry.task_spec("takeoff"))
    spec["arguments"] = [a for a in spec["arguments"] if a["key"] != "success_bonus"]
    monkeypatch.setattr(planner.registry, "task_spec", lambda name: spec)
    assert planner._default_value(TAKEOFF) == "none"  # a dense reward of its own


def test_controllers_say_which_tasks_they_are_designed_for(monkeypatch: pytest.MonkeyPatch) -> None:
    assert controllers.defined_for("feedback", "skimmer/Takeoff-Noisy-v1")
    assert controllers.defined_for("random", SKIM)
    assert set(controllers.TASKS_OF) == set(controllers.NAMES)
    assert controllers.TASKS_OF["feedback"] == tuple(registry.nominal())
    monkeypatch.setitem(controllers.TASKS_OF, "feedback", ("skim",))  # as for a task it has no law for
    assert not controllers.defined_for("feedback", TAKEOFF) and controllers.defined_for("feedback", SKIM)
    with pytest.raises(ValueError, match="defined for the tasks skim, not 'takeoff'"):
        controllers.make("feedback", TAKEOFF)


def test_datasets_medium_falls_back_to_the_best_constant(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("stable_baselines3")
    from train import baselines, datasets

    monkeypatch.setattr(datasets.controllers, "defined_for", lambda name, env_id: False)
    monkeypatch.setattr(
        baselines, "make", lambda name, env_id, **kw: controllers.Constant(1.0, 0.5, skimmer.action_map(SKIM), "c")
    )
    pol, what = datasets.make_policy("medium", SKIM)
    assert isinstance(pol, controllers.Constant) and what.startswith("medium: the best constant action")
    assert set(datasets.TASKS) == set(registry.nominal())
