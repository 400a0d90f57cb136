"""gymnasium API of ``skimmer/Takeoff-v1`` and ``skimmer/Skim-v1`` (python/skimmer/env.py):
v0 ids and states are refused naming v1, and each spec's ``max_episode_steps`` is the horizon
the env truncates at."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import pytest

import skimmer
from env_helpers import IDS  # pytest puts tests/ on sys.path


@pytest.mark.filterwarnings("ignore:.*out of date:DeprecationWarning")
@pytest.mark.parametrize("env_id", [t["id"] for t in skimmer.tasks()])
def test_v0_ids_point_to_v1(env_id: str) -> None:
    # The v1 step sequence moved every trajectory: v0 is no longer built, and both entry
    # points say which id replaced it.
    assert env_id.endswith("-v1")
    old = env_id[:-1] + "0"
    with pytest.raises(gymnasium.error.DeprecatedEnv, match=env_id):
        gymnasium.make(old)
    with pytest.raises(ValueError, match=f"old version.*{env_id}"):
        skimmer.make_vec(old, 2)
    with pytest.raises(ValueError, match="unknown env_id"):
        skimmer.make_vec(env_id[:-3] + "Nope-v1", 2)


def test_v0_states_are_refused() -> None:
    env = gymnasium.make("skimmer/Takeoff-v1")
    env.reset(seed=0)
    state = bytearray(skimmer.get_state(env))
    state[:4] = b"SKS2"
    with pytest.raises(ValueError, match="v0 env"):
        skimmer.set_state(env, bytes(state))


# --- the spec: max_episode_steps is the horizon the env truncates at ------------------------------
def _episode_length(env: Any, seed: int = 0) -> tuple[int, bool, bool]:
    env.reset(seed=seed)
    n = 0
    while True:
        n += 1
        _, _, term, trunc, _ = env.step(np.array([-1.0, -1.0], dtype=np.float32))  # q = 0: never takes off
        if term or trunc:
            return n, bool(term), bool(trunc)


def _spec(env_id: str) -> dict[str, Any]:
    return next(t for t in skimmer.tasks() if t["id"] == env_id)


@pytest.mark.parametrize("env_id", [t["id"] for t in skimmer.tasks()])
def test_every_spec_gives_the_horizon_as_max_episode_steps(env_id: str) -> None:
    """``env.spec.max_episode_steps`` was None for every id; it is the env's horizon (from its
    TOML through the core's config), for the single env and the native vector env."""
    env = gymnasium.make(env_id)
    horizon = env.unwrapped.config[skimmer.task_of(env_id)]["horizon"]
    assert env.spec is not None and env.spec.max_episode_steps == horizon
    assert horizon == next(a for a in _spec(env_id)["arguments"] if a["key"] == "horizon")["default"]
    vec = gymnasium.make_vec(env_id, 2, vectorization_mode="vector_entry_point")
    assert vec.spec is not None and vec.spec.max_episode_steps == horizon
    # the registry's is None on purpose: make() would add a TimeLimit at it (docs/tasks.md)
    assert gymnasium.spec(env_id).max_episode_steps is None
    assert gymnasium.spec(env_id).reward_threshold is None


@pytest.mark.parametrize("env_id", IDS)
def test_a_horizon_override_moves_max_episode_steps_and_adds_no_time_limit(env_id: str) -> None:
    """A longer ``horizon=`` is not cut short by a TimeLimit at the default, and the spec says
    where the episode ends."""
    env = gymnasium.make(env_id, horizon=230)
    assert env.spec is not None and env.spec.max_episode_steps == 230
    assert not isinstance(env, gymnasium.wrappers.TimeLimit)
    assert _episode_length(env) == (230, False, True)
    short = gymnasium.make(env_id, horizon=7)
    assert short.spec is not None and short.spec.max_episode_steps == 7
    assert _episode_length(short) == (7, False, True)
    # the spec recreates the same env: its TimeLimit and the env's horizon end the episode together
    again = gymnasium.make(short.spec)
    assert isinstance(again, gymnasium.wrappers.TimeLimit) and again.spec == short.spec
    assert _episode_length(again) == (7, False, True)
    vec = gymnasium.make_vec(env_id, 2, vectorization_mode="vector_entry_point", horizon=9)
    assert vec.spec is not None and vec.spec.max_episode_steps == 9
    again_vec = gymnasium.make_vec(vec.spec)  # gymnasium passes max_episode_steps=9 to the entry point
    assert again_vec.spec is not None and again_vec.spec.max_episode_steps == 9


def test_max_episode_steps_below_the_horizon_is_gymnasiums_time_limit() -> None:
    env = gymnasium.make("skimmer/Takeoff-v1", max_episode_steps=6)
    assert env.spec is not None and env.spec.max_episode_steps == 6
    assert _episode_length(env) == (6, False, True)


def test_a_vector_env_refuses_a_max_episode_steps_that_is_not_its_horizon() -> None:
    """gymnasium.make_vec passes ``max_episode_steps`` to the vector entry point; the native batch
    ends episodes at its horizon, so another value would be a spec that lies."""
    with pytest.raises(ValueError, match=r"max_episode_steps=50 is not the env's horizon \(200 .*horizon=50"):
        gymnasium.make_vec("skimmer/Skim-v1", 2, vectorization_mode="vector_entry_point", max_episode_steps=50)
    vec = gymnasium.make_vec("skimmer/Skim-v1", 2, vectorization_mode="vector_entry_point", max_episode_steps=200)
    assert vec.spec is not None and vec.spec.max_episode_steps == 200


def test_a_spec_whose_max_episode_steps_is_not_the_horizon_is_refused() -> None:
    env = skimmer.SkimmerEnv("takeoff")
    spec = gymnasium.spec("skimmer/Takeoff-v1")
    import dataclasses

    with pytest.raises(ValueError, match=r"max_episode_steps=500 is not the env's horizon \(200"):
        env.spec = dataclasses.replace(spec, max_episode_steps=500)
    assert env.spec is None
    env.spec = dataclasses.replace(spec, max_episode_steps=200)
    assert env.spec is not None and env.spec.max_episode_steps == 200


@pytest.mark.parametrize("env_id", [t["id"] for t in skimmer.tasks()])
def test_survival_is_what_reaching_the_horizon_reports(env_id: str) -> None:
    """The registry's ``survival`` (what the planner and the reports read instead of a task's
    name) says what the env does at its horizon: ``info["success"]`` when nothing else ended it."""
    spec = _spec(env_id)
    assert spec["survival"] == next(t for t in skimmer.tasks() if t["name"] == spec["task"])["survival"]
    vec = skimmer.make_vec(env_id, 1, seed=0)
    vec.reset(seed=0)
    # no lift: Skim never breaks, Takeoff never flies
    a0 = skimmer.action_map(env_id).to_action(np.zeros(1), np.zeros(1)).astype(np.float32)
    info: dict[str, Any] = {}
    term = trunc = np.zeros(1, dtype=bool)
    for _ in range(200):
        _, _, term, trunc, info = vec.step(a0)
        if term[0] or trunc[0]:
            break
    assert trunc[0] and not term[0]
    assert bool(info["success"][0]) == spec["survival"]
    vec.close()
