"""Exact replay, pickling, subprocess vector envs and panic handling (issue 6, first slice)."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import SubprocVecEnv

import skimmer
from skimmer import _core

ACT = np.array([0.9, -0.4], dtype=np.float32)


def roll(env: skimmer.SkimmerEnv, n: int) -> list[tuple[bytes, float, bool, bool]]:
    out = []
    for _ in range(n):
        obs, r, te, tr, _ = env.step(ACT)
        out.append((obs.tobytes(), r, te, tr))
        if te or tr:
            env.reset()
    return out


@pytest.mark.parametrize("env_id", ["skimmer/Takeoff-v0", "skimmer/Skim-v0"])
def test_get_set_state_replays_bit_identically(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    env.reset(seed=11)
    roll(env, 5)
    state = env.get_state()
    first = roll(env, 40)
    env.set_state(state)
    assert roll(env, 40) == first
    other = gym.make(env_id).unwrapped
    other.reset(seed=0)
    other.set_state(state)
    assert roll(other, 40) == first


def test_pickle_and_deepcopy_single_env() -> None:
    env = gym.make("skimmer/Takeoff-v0").unwrapped
    env.reset(seed=2)
    roll(env, 3)
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    want = roll(env, 30)
    for t in twins:
        assert roll(t, 30) == want


def test_pickle_vector_envs() -> None:
    v = skimmer.make_vec("skimmer/Skim-v0", 5, seed=1)
    v.reset()
    a = np.tile(np.array([0.2, 0.5]), (5, 1))
    v.step(a)
    twin = pickle.loads(pickle.dumps(v))
    for _ in range(20):
        o1, r1, *_ = v.step(a)
        o2, r2, *_ = twin.step(a)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
    s = skimmer.make_vec("skimmer/Skim-v0", 3, seed=1, backend="sb3")
    s.reset()
    s2 = copy.deepcopy(s)
    z = np.zeros((3, 2))
    for _ in range(10):
        assert np.array_equal(s.step(z)[0], s2.step(z)[0])


def test_bad_state_bytes_raise_and_change_nothing() -> None:
    env = gym.make("skimmer/Takeoff-v0").unwrapped
    env.reset(seed=4)
    state = env.get_state()
    with pytest.raises(ValueError, match="not a skimmer env state"):
        env.set_state(b"garbage")
    assert env.get_state() == state


@pytest.mark.parametrize("method", ["forkserver", "spawn"])
def test_subproc_vec_env_runs(method: str) -> None:
    # "skimmer:" makes gymnasium import skimmer (which registers the ids) in the child process.
    venv = SubprocVecEnv([lambda: gym.make("skimmer:skimmer/Takeoff-v0") for _ in range(2)], start_method=method)
    try:
        venv.seed(5)
        obs = venv.reset()
        assert obs.shape == (2, 4)
        for _ in range(5):
            obs, rew, done, infos = venv.step(np.tile(ACT, (2, 1)))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
    finally:
        venv.close()


def test_rust_panic_becomes_runtime_error_and_env_stays_usable() -> None:
    env = gym.make("skimmer/Takeoff-v0").unwrapped
    env.reset(seed=1)
    with pytest.raises(RuntimeError, match="internal error"):
        _core._debug_panic("on purpose")
    obs, *_ = env.step(ACT)
    assert np.all(np.isfinite(obs))


def test_short_soak_has_no_nan_and_no_panic() -> None:
    from skimmer.soak import soak

    s = soak(40_000, n_envs=64, seed=3)
    assert s["wingbeats"] >= 40_000
    assert s["non_finite"] == 0 and s["panics"] == 0


DIGEST = """
import hashlib, numpy as np, skimmer
v = skimmer.make_vec("skimmer/Takeoff-v0", 16, seed=123, threads={threads})
v.reset()
rng = np.random.default_rng(9)
h = hashlib.sha256()
for _ in range(100):
    o, r, te, tr, _ = v.step(rng.uniform(-1, 1, (16, 2)))
    h.update(o.tobytes()); h.update(r.tobytes()); h.update(te.tobytes()); h.update(tr.tobytes())
print(h.hexdigest())
"""


def test_seeds_replay_bit_identically_across_processes_and_thread_counts() -> None:
    import subprocess
    import sys

    digests = {
        subprocess.run([sys.executable, "-c", DIGEST.format(threads=t)], capture_output=True, text=True,
                       check=True).stdout.strip()
        for t in (1, 2, 1)
    }
    assert len(digests) == 1
