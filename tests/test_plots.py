"""The pictures: the median episode's seed, axes that fit the data, PNG and PDF side by side,
learning curves over training seeds."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from skimmer import controllers  # noqa: E402
from skimmer.figures.episode import draw_height, median_seed, takeoff_score  # noqa: E402
from skimmer.rollout import rollout  # noqa: E402
from skimmer.tools import demo  # noqa: E402

TAKEOFF = "skimmer/Takeoff-v1"


def test_median_seed_is_the_middle_rank() -> None:
    assert median_seed([3.0, np.inf, 1.0, 2.0, 5.0], 10) == 10  # ranks 1, 2, [3], 5, inf
    assert median_seed([4.0, 1.0, 3.0, 2.0], 0) == 3  # even: the lower middle one (2)
    assert median_seed([1.0, 1.0, 1.0], 7) == 8  # ties by seed
    s = takeoff_score([True, False, True], [0.05, 0.01, np.nan])
    assert s[0] == 0.05 and np.isinf(s[1]) and np.isinf(s[2])  # a failure ranks last
    with pytest.raises(ValueError):
        median_seed([np.nan], 0)


def test_the_height_axes_hold_the_whole_trajectory() -> None:
    import matplotlib.pyplot as plt

    t = np.linspace(0, 200, 500)
    y = np.where(t < 40, -2.3 * np.sin(t / 6), 0.9 * (t - 40))
    fig, (hi, lo) = plt.subplots(2, 1)
    (lo0, lo1), (hi0, hi1) = draw_height(hi, lo, t, y, t < 40, [40.0])
    assert lo.get_ylim() == (lo0, lo1) and hi.get_ylim() == (hi0, hi1)
    assert lo0 < y.min() and hi1 > y.max() and lo1 == hi0  # broken at one height, nothing clipped
    plt.close(fig)


def test_the_demo_shows_its_median_take_off_as_png_and_pdf(tmp_path: Path) -> None:
    demo.main(["--out", str(tmp_path), "--episodes", "9"])
    assert (tmp_path / "takeoff_trajectory.pdf").read_bytes()[:5] == b"%PDF-"
    example = json.loads((tmp_path / "summary.json").read_text())["example"]
    ep = rollout(TAKEOFF, controllers.make("resonance_pumping", TAKEOFF), 9, 10_000)
    times = np.sort(ep.last_break_time[ep.success])
    chosen = rollout(TAKEOFF, controllers.make("resonance_pumping", TAKEOFF), 1, example["seed"])
    assert chosen.last_break_time[0] == times[4] and "median" in example["rule"]


def _records() -> list[dict[str, Any]]:
    recs = []
    for algo, level in (("ppo", "skimmer/Takeoff-v1"), ("sac", "skimmer/Takeoff-v1"), ("ppo", "skimmer/Skim-v1")):
        for seed in range(4):
            curve = {"timesteps": [1000, 2000, 3000], "return_mean": [seed - 5.0, seed + 1.0, seed + 10.0]}
            task = "takeoff" if "Takeoff" in level else "skim"
            recs.append({"algo": algo, "level": level, "task": task, "seed": seed, "learning_curve": curve})
    recs.append({"algo": "ppo", "level": "skimmer/Takeoff-Noisy-v1", "task": "takeoff", "seed": 0})  # a level
    return recs


def test_learning_curves_over_training_seeds(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("scipy")
    from train import learning_curves

    monkeypatch.setattr(learning_curves, "make_baseline", lambda name, env_id: controllers.make("feedback", env_id))
    curves = learning_curves.benchmark_curves(_records(), "takeoff")
    assert sorted(curves) == ["ppo", "sac"] and len(curves["ppo"]["curves"]) == 4  # not the level
    m, lo, hi = learning_curves.seed_band(np.array([[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]]), reps=50)
    assert np.allclose(m, [1, 2]) and np.allclose(lo, m) and np.allclose(hi, m)
    paths = learning_curves.plot_learning_curves([], tmp_path, _records(), reps=50)
    assert paths is not None and sorted(p.name for p in paths) == ["learning_curves.pdf", "learning_curves.png"]
    assert all(p.stat().st_size > 1000 for p in paths)


def test_the_example_episode_is_the_median(monkeypatch: pytest.MonkeyPatch) -> None:
    from train import plots

    pol = controllers.make("resonance_pumping", TAKEOFF)
    traj, rule = plots.median_example(TAKEOFF, pol, 2_000_000, 7)
    ep = rollout(TAKEOFF, pol, 7, 2_000_000)
    assert float(traj.info["last_break_time"][-1]) == float(np.sort(ep.last_break_time)[3])
    assert rule == "median of 7 episodes by takeoff_ms_median, a failure last"  # the task's headline
