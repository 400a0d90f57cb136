"""gymnasium API of ``skimmer/Takeoff-v1`` and ``skimmer/Skim-v1`` (python/skimmer/env.py):
config keyword overrides, config files and the solver budget."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import skimmer
from env_helpers import SKIM_ACTION, act, make  # pytest puts tests/ on sys.path

ROOT = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------------------------------
# config keyword overrides


def test_kwargs_overrides_reach_config() -> None:
    env = make("skimmer/Takeoff-v1", n_legs=2, q_max=5.0, rtol=1e-8, **{"takeoff.horizon": 50})
    cfg = env.unwrapped.config
    assert cfg["task"] == "takeoff"
    assert cfg["physics"]["n_legs"] == 2
    assert cfg["action"]["q_max"] == 5.0
    assert cfg["solver"]["rtol"] == 1e-8
    assert cfg["takeoff"]["horizon"] == 50
    # untouched keys keep the built-in values
    assert cfg["physics"]["frequency"] == 116.0
    assert cfg["action"]["force_max"] == 4.0
    assert cfg["takeoff"]["success_beats"] == 20
    # ... and the overrides act: two legs lower the static threshold, q_max rescales q,
    # the horizon truncates after 50 wingbeats.
    assert env.unwrapped.constants["q_static"] == pytest.approx(3.39, abs=5e-3)
    env.reset(seed=0)
    _, _, _, _, info = env.step(act(0.0, -1.0))
    assert info["q"] == pytest.approx(2.5) and info["p"] == 0.0
    n = 1
    while True:
        _, _, term, trunc, info = env.step(act(-1.0, -1.0))  # q = 0: stays on the water
        n += 1
        if term or trunc:
            break
    assert (n, term, trunc, info["success"], info["beat"]) == (50, False, True, False, 50)


def test_kwargs_overrides_skim_and_numpy_values() -> None:
    env = make("skimmer/Skim-v1", **{"skim.horizon": 7, "physics.n_legs": np.int64(2)}, p_max=np.float64(1.5))
    cfg = env.unwrapped.config
    assert (cfg["skim"]["horizon"], cfg["physics"]["n_legs"], cfg["action"]["p_max"]) == (7, 2, 1.5)
    assert "takeoff" not in cfg
    obs, _ = env.reset(seed=1)
    for k in range(7):
        obs, _, term, trunc, info = env.step(act(-0.5, 0.0))
        assert term is False and trunc is (k == 6)
    assert info["success"] is True and info["p"] == pytest.approx(0.75)


@pytest.mark.parametrize(
    ("kwargs", "key", "exc"),
    [
        ({"foo": 1}, "foo", ValueError),
        ({"takeoff.foo": 1}, "foo", ValueError),
        ({"n_legs": 3}, "n_legs", ValueError),
        ({"r": 2.0}, "`r`", ValueError),
        ({"frequency": 0}, "frequency", ValueError),
        ({"mass": -1}, "mass", ValueError),
        ({"n_legs": "four"}, "n_legs", (ValueError, TypeError)),
        ({"n_legs": None}, "n_legs", (ValueError, TypeError)),
        ({"n_legs": object()}, "n_legs", (ValueError, TypeError)),
        ({"horizon": 1.5}, "horizon", (ValueError, TypeError)),
        ({"horizon": 0}, "horizon", ValueError),
        ({"rtol": 0.5}, "rtol", ValueError),
        ({"q_max": -1.0}, "q_max", ValueError),
        ({"start_y": [1.0, 0.0]}, "start_y", ValueError),
        ({"meniscus": "curvy"}, "meniscus", (ValueError, TypeError)),
    ],
)
def test_bad_kwargs_name_the_key(kwargs: dict[str, Any], key: str, exc: Any) -> None:
    with pytest.raises(exc) as ei:
        make("skimmer/Takeoff-v1", **kwargs)
    assert key in str(ei.value)


def test_config_path_and_task_mismatch(tmp_path: Path) -> None:
    env = make("skimmer/Skim-v1", config_path=str(ROOT / "envs" / "skim.toml"), horizon=3)
    assert env.unwrapped.config["skim"]["horizon"] == 3
    with pytest.raises(ValueError, match="task"):
        make("skimmer/Takeoff-v1", config_path=str(ROOT / "envs" / "skim.toml"))
    with pytest.raises(ValueError, match="nonexistent"):
        make("skimmer/Takeoff-v1", config_path=str(tmp_path / "nonexistent.toml"))
    with pytest.raises(ValueError, match="render_mode"):
        skimmer.SkimmerEnv("takeoff", render_mode="ansi")  # "human" is a render mode now (tests/test_play.py)


def test_batch_config_path_must_match_task() -> None:
    """The native batch checks the file's task as the single env does."""
    from skimmer.vector import SkimmerVectorEnv

    skim = str(ROOT / "envs" / "skim.toml")
    v = SkimmerVectorEnv(2, "skim", config_path=skim)
    assert v.config["task"] == "skim"
    v.close()
    with pytest.raises(ValueError, match="task"):
        SkimmerVectorEnv(2, "takeoff", config_path=skim)


def test_integrator_budget_truncates(tmp_path: Path) -> None:
    """A config file may set the solver budget; running out truncates the episode."""
    text = (ROOT / "envs" / "skim.toml").read_text().replace("rtol = 1e-6", "rtol = 1e-6\nmax_steps_per_beat = 3", 1)
    path = tmp_path / "skim_budget.toml"
    path.write_text(text)
    env = make("skimmer/Skim-v1", config_path=str(path))
    assert env.unwrapped.config["solver"]["max_steps_per_beat"] == 3
    env.reset(seed=0)
    _, _, term, trunc, info = env.step(SKIM_ACTION)
    assert (term, trunc, info["budget_exceeded"], info["success"]) == (False, True, True, False)
    assert info["failure"] == 1  # the step budget; 0 on a wingbeat that was integrated
    with pytest.raises(RuntimeError):
        env.step(SKIM_ACTION)
    env = make("skimmer/Skim-v1")
    env.reset(seed=0)
    assert env.step(SKIM_ACTION)[4]["failure"] == 0


def test_solver_keys_shown_in_config_can_be_overridden() -> None:
    env = make(
        "skimmer/Takeoff-v1",
        max_steps_per_beat=1000,
        **{"solver.capture_speed": 2e-4, "max_events_per_beat": 100},
    )
    solver = env.unwrapped.config["solver"]
    assert (solver["max_steps_per_beat"], solver["capture_speed"], solver["max_events_per_beat"]) == (
        1000,
        2e-4,
        100,
    )


def test_numpy_bool_override() -> None:
    env = make("skimmer/Takeoff-v1", wetted=np.True_)
    assert env.unwrapped.config["physics"]["wetted"] is True
