"""Every benchmark level is registered from the core, documented, and passes both env checkers;
its vector env and its SB3 VecEnv step; a level's name resolves to its task."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import skimmer

LEVELS = skimmer.levels()


def test_levels_are_registered_with_their_task() -> None:
    assert len(LEVELS) >= 10
    assert set(skimmer.levels("takeoff")) | set(skimmer.levels("skim")) == set(LEVELS)
    for env_id in LEVELS:
        spec = {t["id"]: t for t in skimmer.tasks()}[env_id]
        assert spec["level"] and env_id in gym.registry
        assert skimmer.task_of(env_id) == spec["task"] and skimmer.env_name(env_id) == spec["name"]
        for part in ("Action space", "Observation space", "Rewards", "Starting state", "Episode end", "Level"):
            assert part in spec["doc"], (env_id, part)


@pytest.mark.parametrize("env_id", LEVELS)
def test_every_level_passes_both_checkers(env_id: str) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(gym.make(env_id), warn=True)
    env.reset(seed=1)
    a = np.array([0.2, -0.3], np.float32)
    copy = pickle.loads(pickle.dumps(env.unwrapped))
    o1 = env.step(a)
    o2 = copy.step(a)
    assert np.array_equal(o1[0], o2[0]) and o1[1] == o2[1]


@pytest.mark.parametrize("env_id", LEVELS)
def test_levels_batch_like_their_single_env(env_id: str) -> None:
    """Issue 24.4: this covered 5 of the 13 levels, env 0 of the batch only, and the SB3 VecEnv's
    shape only. Now every level: each env i of the native vector env (seed 11 + i) and of the SB3
    VecEnv (seed 3 + i) steps bit-identically to a single env of that seed, until an episode ends."""
    acts = np.random.default_rng(0).uniform(-1, 1, (8, 3, 2)).astype(np.float32)
    vec = skimmer.make_vec(env_id, 3, seed=11, threads=2)
    sb3 = skimmer.make_vec(env_id, 3, seed=3, backend="sb3")
    for batch, seed in ((vec, 11), (sb3, 3)):
        singles = [gym.make(env_id) for _ in range(3)]
        first = [s.reset(seed=seed + i)[0] for i, s in enumerate(singles)]
        obs = batch.reset()
        assert np.array_equal(obs[0] if batch is vec else obs, np.stack(first)), env_id
        for a in acts:
            if batch is vec:
                ov, rv, tv, trv, _ = vec.step(a)
                ended = tv | trv
            else:
                ov, rv, ended, _ = sb3.step(a)
            for i, s in enumerate(singles):
                o, r, te, tr, _ = s.step(a[i])
                if not ended[i]:  # an ended env's row is already its next episode's (SB3)
                    assert np.array_equal(ov[i], o) and rv[i] == r, (env_id, i)
                assert rv[i] == r and bool(ended[i]) == (te or tr), (env_id, i)
            if ended.any():
                break


def test_each_tasks_nominal_id_comes_from_the_registry() -> None:
    """Issue 25.3: one source for "the nominal env id of a task": the core's registry."""
    import train

    ids = {t["task"]: t["id"] for t in skimmer.tasks() if not t["level"]}
    assert skimmer.nominal() == ids
    # the two of the paper come first, in the registry's order (a new task is added after them)
    assert list(ids.items())[:2] == [("takeoff", "skimmer/Takeoff-v1"), ("skim", "skimmer/Skim-v1")]
    assert train.ENV_IDS == tuple(ids.values())
    assert all(skimmer.task_of(lv) in ids for lv in skimmer.levels())
