"""Regression tests of the hardening issue's findings for the Python layer (python/skimmer/env.py,
vector.py, sb3.py), part 1: a restored env, vector env or SB3 VecEnv is the same env, its next
steps and resets bit for bit, through gymnasium's wrappers too, pickled and copied."""

from __future__ import annotations

import copy
import pickle
import warnings
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from numpy.typing import NDArray

import skimmer
from hardening_helpers import actions, same  # pytest puts tests/ on sys.path
from skimmer import env as skenv
from skimmer.sb3 import SkimmerVecEnv
from skimmer.vector import SkimmerVectorEnv

IDS = ["skimmer/Takeoff-v1", "skimmer/Skim-v1"]
TAKEOFF = "skimmer/Takeoff-v1"


def sb3_step(v: SkimmerVecEnv, a: NDArray[np.float32]) -> tuple[Any, ...]:
    """An SB3 step without the wall-clock ``episode["t"]``."""
    obs, rew, done, infos = v.step(a)
    for d in infos:
        if "episode" in d:
            d["episode"] = {k: x for k, x in d["episode"].items() if k != "t"}
    return obs, rew, done, infos


# ---------------------------------------------------------------------------------------------
# 1. a restored env is the same env: the next steps and the next (unseeded) resets


@pytest.mark.parametrize("env_id", IDS)
def test_restored_single_env_replays_steps_and_resets(env_id: str) -> None:
    task = skimmer.task_of(env_id)
    a = skimmer.SkimmerEnv(task)
    a.reset(seed=11)
    for act in actions(3):
        a.step(act)
    b = skimmer.SkimmerEnv(task)
    b.set_state(a.get_state())

    def play(steps: int, seed: int) -> None:
        for act in actions(steps, seed=seed):
            ra, rb = a.step(act), b.step(act)
            assert same(ra, rb)
            if ra[2] or ra[3]:
                break

    play(4, 1)
    for k in range(3):  # the next resets (unseeded: each continues the restored stream) and steps
        assert same(a.reset(), b.reset())
        play(3, 2 + k)
    # a seeded env restored from an unseeded one's state follows the state, not its own seed
    c = skimmer.SkimmerEnv(task)
    c.reset(seed=999)
    c.set_state(a.get_state())
    assert same(a.reset(), c.reset())


def test_restored_env_after_the_episode_ended_resets_the_same() -> None:
    a = skimmer.SkimmerEnv("takeoff", horizon=3)
    a.reset(seed=2)
    for act in actions(3):
        a.step(act)
    b = skimmer.SkimmerEnv("takeoff", horizon=3)
    b.set_state(a.get_state())
    with pytest.raises(RuntimeError):
        b.step(actions(1)[0])  # the episode ended in the restored state too
    assert same(a.reset(), b.reset())


def test_a_never_reset_state_restores_a_new_env() -> None:
    fresh = skimmer.SkimmerEnv("takeoff").get_state()
    e = skimmer.SkimmerEnv("takeoff")
    e.reset(seed=3)
    e.set_state(fresh)
    with pytest.raises(RuntimeError):
        e.step(actions(1)[0])  # needs a reset, as a new env
    # its first unseeded reset draws a seed from np_random, as a new env's does
    new = skimmer.SkimmerEnv("takeoff")
    e.np_random, _ = seeding.np_random(42)
    new.np_random, _ = seeding.np_random(42)
    first = e.reset()
    assert same(first, new.reset())
    # not the same default stream for every restored env: another np_random, another start
    other = skimmer.SkimmerEnv("takeoff")
    other.set_state(fresh)
    other.np_random, _ = seeding.np_random(43)
    assert not same(other.reset()[0], first[0])


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_restored_vector_env_replays_steps_and_resets(mode: str) -> None:
    n = 3
    a = SkimmerVectorEnv(n, "takeoff", seed=5, autoreset_mode=mode, horizon=4)
    a.reset()
    for act in actions(3, n):
        a.step(act)
    b = SkimmerVectorEnv(n, "takeoff", seed=77, autoreset_mode=mode, horizon=4)  # a pending seed: dropped
    b.set_state(a.get_state())
    for act in actions(9, n, seed=1):  # crosses auto-resets
        assert same(a.step(act), b.step(act))
    for _ in range(2):
        assert same(a.reset(), b.reset())
        for act in actions(5, n, seed=2):
            assert same(a.step(act), b.step(act))
    # the gymnasium.make_vec route, states as bytearrays
    c = gymnasium.make_vec(
        TAKEOFF, num_envs=n, vectorization_mode="vector_entry_point", seed=8, autoreset_mode=mode, horizon=4
    )
    c.set_state([bytearray(s) for s in a.get_state()])
    assert same(a.reset(), c.reset())


def test_a_never_reset_vector_state_restores_a_new_batch() -> None:
    n = 2
    fresh = SkimmerVectorEnv(n, "takeoff").get_state()
    v = SkimmerVectorEnv(n, "takeoff")
    v.reset(seed=1)
    v.set_state(fresh)
    w = SkimmerVectorEnv(n, "takeoff")
    v.np_random, _ = seeding.np_random(9)
    w.np_random, _ = seeding.np_random(9)
    assert same(v.reset(), w.reset())


def test_restored_sb3_vec_env_replays_steps_and_resets() -> None:
    n = 3
    a = SkimmerVecEnv(n, "takeoff", seed=5, horizon=4)
    a.reset()
    for act in actions(3, n):
        a.step(act)
    b = SkimmerVecEnv(n, "takeoff", seed=77, horizon=4)
    b.seed(123)
    b.set_options({"x": 1e-3})  # pending seed and options: not part of the state, dropped
    b.set_state(a.get_state())
    for act in actions(9, n, seed=1):  # crosses auto-resets
        got, want = sb3_step(b, act), sb3_step(a, act)
        assert same(got[:3], want[:3])
        # all but the episode statistics, which count from the restore
        assert same(
            [{k: v for k, v in d.items() if k != "episode"} for d in got[3]],
            [{k: v for k, v in d.items() if k != "episode"} for d in want[3]],
        )
    for _ in range(2):
        assert same(a.reset(), b.reset())
        for act in actions(5, n, seed=2):
            assert same(sb3_step(a, act), sb3_step(b, act))
    # the states are those of the gymnasium vector env: they move between the two
    g = SkimmerVectorEnv(n, "takeoff", autoreset_mode="same_step", horizon=4)
    g.set_state(a.get_state())
    assert same(g.reset()[0], a.reset())
    a.set_state([memoryview(s) for s in g.get_state()])
    for act in actions(5, n, seed=3):
        assert same(g.step(act)[0], a.step(act)[0])


def test_sb3_set_state_rejects_bad_states_and_changes_nothing() -> None:
    v = SkimmerVecEnv(2, "takeoff", seed=1)
    v.reset()
    before = v.get_state()
    with pytest.raises(ValueError):
        v.set_state(before[:1])
    with pytest.raises(ValueError):
        v.set_state([before[0], b"junk"])
    with pytest.raises(TypeError):
        v.set_state(before[0])  # one state, not a list
    assert v.get_state() == before


def test_wrapper_path_set_state_on_gym_make_steps_at_once() -> None:
    a = gymnasium.make(TAKEOFF)
    a.reset(seed=4)
    for act in actions(3):
        a.step(act)
    state = skenv.get_state(a)
    assert state == a.unwrapped.get_state()
    b = gymnasium.make(TAKEOFF)  # never reset: OrderEnforcing and the env checker know nothing yet
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        skenv.set_state(b, state)
        for act in actions(4, seed=1):
            assert same(a.step(act), b.step(act))
        assert same(a.reset(), b.reset())
        for act in actions(3, seed=2):
            assert same(a.step(act), b.step(act))
    # the bare env takes the helper too
    c = skimmer.SkimmerEnv("takeoff")
    skenv.set_state(c, state)
    with pytest.raises(TypeError):
        skenv.set_state(gymnasium.make("CartPole-v1"), state)


def test_unwrapped_set_state_on_gym_make() -> None:
    a = gymnasium.make(TAKEOFF)
    a.reset(seed=4)
    for act in actions(2):
        a.step(act)
    state = a.unwrapped.get_state()
    b = gymnasium.make(TAKEOFF)
    b.reset(seed=0)  # a reset wrapped env: env.unwrapped.set_state is all it takes
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        b.unwrapped.set_state(state)
        for act in actions(3, seed=1):
            assert same(a.step(act), b.step(act))
        assert same(a.reset(), b.reset())
    c = gymnasium.make(TAKEOFF)
    c.unwrapped.set_state(state)
    with pytest.raises(ResetNeeded):  # gymnasium's order enforcing: use skimmer.env.set_state(env, ...)
        c.step(actions(1)[0])
    c.get_wrapper_attr("set_state")(state)  # reaches SkimmerEnv.set_state through the wrappers
    assert c.unwrapped.get_state() == state
    skenv.set_state(c, state)
    ref = skimmer.SkimmerEnv("takeoff")
    ref.set_state(state)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for act in actions(2, seed=3):
            assert same(ref.step(act), c.step(act))


def test_wrapper_path_set_state_sets_the_time_limit_count() -> None:
    a = gymnasium.make(TAKEOFF, max_episode_steps=6)
    a.reset(seed=2)
    for act in actions(4):
        a.step(act)
    b = gymnasium.make(TAKEOFF, max_episode_steps=6)
    skenv.set_state(b, skenv.get_state(a))
    for act in actions(2, seed=1):
        ra, rb = a.step(act), b.step(act)
        assert same(ra, rb)
    assert ra[3] is True  # both truncated by TimeLimit at its 6th step


def test_restored_envs_pickle_and_copy() -> None:
    a = skimmer.SkimmerEnv("takeoff")
    a.reset(seed=6)
    a.step(actions(1)[0])
    b = skimmer.SkimmerEnv("takeoff")
    b.set_state(a.get_state())
    for c in (copy.deepcopy(b), pickle.loads(pickle.dumps(b))):
        assert same(c.reset(), copy.deepcopy(a).reset())
