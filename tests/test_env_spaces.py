"""gymnasium API of ``skimmer/Takeoff-v1`` and ``skimmer/Skim-v1`` (python/skimmer/env.py):
registration, spaces, gymnasium's and SB3's env checkers, module attributes, rendering."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces

import skimmer
from env_helpers import IDS, SKIM_ACTION, make, takeoff_rule  # pytest puts tests/ on sys.path
from skimmer import _core

# ---------------------------------------------------------------------------------------------
# registration, spaces, checkers


@pytest.mark.parametrize("env_id", IDS)
def test_make_and_spaces(env_id: str) -> None:
    env = make(env_id)
    assert env_id in gymnasium.registry
    assert isinstance(env.unwrapped, skimmer.SkimmerEnv)
    # one class for every task; the task, its id and its description come from the core's registry
    spec = {t["id"]: t for t in skimmer.tasks()}[env_id]
    assert env.unwrapped.task == spec["name"] == skimmer.task_of(env_id)
    assert env.unwrapped.__doc__ == spec["doc"] and "Action space" in spec["doc"] and "Episode end" in spec["doc"]
    assert env.action_space == spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    obs_space = env.observation_space
    assert isinstance(obs_space, spaces.Box)
    assert obs_space.shape == (4,)
    assert obs_space.dtype == np.float32
    lim = np.float32(_core.OBS_LIMIT)
    np.testing.assert_array_equal(obs_space.low, np.array([-lim, -lim, -lim, 0.0], np.float32))
    np.testing.assert_array_equal(obs_space.high, np.array([lim, lim, lim, 1.0], np.float32))
    assert env.unwrapped.metadata["render_modes"] == ["human", "rgb_array"]
    env.close()


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
@pytest.mark.parametrize("env_id", IDS)
def test_checkers_pass_without_warnings(env_id: str, render_mode: str | None) -> None:
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(make(env_id, render_mode=render_mode).unwrapped)
        sb3_check_env(make(env_id, render_mode=render_mode).unwrapped)
    assert [f"{w.category.__name__}: {w.message}" for w in caught] == []


def test_module_attributes() -> None:
    assert isinstance(skimmer.__version__, str) and skimmer.__version__ == _core.__version__
    assert isinstance(_core.OBS_LIMIT, float) and _core.OBS_LIMIT == 100.0
    assert 'task = "takeoff"' in _core.builtin_config("takeoff")
    assert 'task = "skim"' in _core.builtin_config("skim")
    with pytest.raises(ValueError, match="nope"):
        _core.builtin_config("nope")


# ---------------------------------------------------------------------------------------------
# rendering


@pytest.mark.parametrize("env_id", IDS)
def test_render(env_id: str) -> None:
    plain = make(env_id)
    plain.reset(seed=0)
    assert plain.render() is None  # no render_mode
    env = make(env_id, render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    frames = [env.render()]
    for _ in range(5):
        obs, *_ = env.step(takeoff_rule(obs))
        frames.append(env.render())
    for f in frames:
        assert isinstance(f, np.ndarray) and f.shape == (320, 480, 3) and f.dtype == np.uint8
    assert len({f.tobytes() for f in frames}) > 1  # the picture follows the state


def test_render_collection_wrapper() -> None:
    from gymnasium.wrappers import RenderCollection

    env = RenderCollection(make("skimmer/Skim-v1", render_mode="rgb_array"))
    env.reset(seed=0)
    for _ in range(4):
        env.step(SKIM_ACTION)
    frames = env.render()
    assert isinstance(frames, list) and len(frames) == 5
    assert all(isinstance(f, np.ndarray) and f.shape == (320, 480, 3) and f.dtype == np.uint8 for f in frames)
    env.close()
