"""Exact replay, pickling, subprocess vector envs and panic handling (issue 6, first slice)."""

from __future__ import annotations

import copy
import pickle
from typing import Any, Optional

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


@pytest.mark.parametrize("env_id", ["skimmer/Takeoff-v1", "skimmer/Skim-v1"])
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
    env = gym.make("skimmer/Takeoff-v1").unwrapped
    env.reset(seed=2)
    roll(env, 3)
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    want = roll(env, 30)
    for t in twins:
        assert roll(t, 30) == want


def test_pickle_vector_envs() -> None:
    v = skimmer.make_vec("skimmer/Skim-v1", 5, seed=1)
    v.reset()
    a = np.tile(np.array([0.2, 0.5]), (5, 1))
    v.step(a)
    twin = pickle.loads(pickle.dumps(v))
    for _ in range(20):
        o1, r1, *_ = v.step(a)
        o2, r2, *_ = twin.step(a)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
    s = skimmer.make_vec("skimmer/Skim-v1", 3, seed=1, backend="sb3")
    s.reset()
    s2 = copy.deepcopy(s)
    z = np.zeros((3, 2))
    for _ in range(10):
        assert np.array_equal(s.step(z)[0], s2.step(z)[0])


def test_bad_state_bytes_raise_and_change_nothing() -> None:
    env = gym.make("skimmer/Takeoff-v1").unwrapped
    env.reset(seed=4)
    state = env.get_state()
    with pytest.raises(ValueError, match="not a skimmer env state"):
        env.set_state(b"garbage")
    assert env.get_state() == state


# "skimmer:" makes gymnasium import skimmer (which registers the ids) in the child process.
_SUBPROC_IDS = ["skimmer:skimmer/Takeoff-Noisy-v1", "skimmer:skimmer/Skim-Ripples-v1"]


def _vec_rollout(venv: Any, seed: Optional[int]) -> list[bytes]:
    """40 steps of fixed random actions (the episodes end and autoreset): every observation,
    reward, done flag, info (the unclipped state, q, p, ...: exact reprs) and terminal
    observation, as bytes. Rewards as float32: SB3's DummyVecEnv keeps them so, its
    SubprocVecEnv as float64 (the infos carry the state exactly)."""
    out = []
    try:
        if seed is not None:
            venv.seed(seed)
        out.append(venv.reset().tobytes())
        for a in np.random.default_rng(8).uniform(-1, 1, (40, 2, 2)).astype(np.float32):
            obs, rew, done, infos = venv.step(a)
            out += [obs.tobytes(), rew.astype(np.float32).tobytes(), done.tobytes()]
            out += [repr(sorted((k, v) for k, v in i.items() if k != "terminal_observation")).encode() for i in infos]
            out += [infos[i]["terminal_observation"].tobytes() for i in np.flatnonzero(done)]
    finally:
        venv.close()
    return out


@pytest.mark.parametrize("method", ["forkserver", "spawn"])
def test_a_subproc_vec_env_steps_bit_identically_to_an_in_process_one(method: str) -> None:
    """Issue 24.4: this was checked for shape and finiteness only. SB3's SubprocVecEnv, with envs
    built in each worker from the same seeds, and with envs built, seeded and stepped here and sent
    whole (pickled) to the workers, gives bit for bit the observations, rewards, dones and terminal
    observations of a DummyVecEnv of the same envs in this process (levels whose random stream
    matters, with an override, over autoresets)."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    fns = [lambda env_id=env_id: gym.make(env_id, horizon=12) for env_id in _SUBPROC_IDS]
    remote = _vec_rollout(SubprocVecEnv(fns, start_method=method), seed=5)
    assert remote == _vec_rollout(DummyVecEnv(fns), seed=5)
    envs = []
    for k, env_id in enumerate(_SUBPROC_IDS):
        env = gym.make(env_id, horizon=12)
        env.reset(seed=20 + k)
        for _ in range(3 + k):
            env.step(ACT)
        envs.append(env)
    # The workers get pickled copies of the envs as they are now (an unseeded reset continues
    # each env's stream); the in-process one then steps the originals.
    sent = SubprocVecEnv([lambda env=env: env for env in envs], start_method=method)
    remote = _vec_rollout(sent, seed=None)
    assert remote == _vec_rollout(DummyVecEnv([lambda env=env: env for env in envs]), seed=None)


def test_rust_panic_becomes_runtime_error_and_env_stays_usable() -> None:
    env = gym.make("skimmer/Takeoff-v1").unwrapped
    env.reset(seed=1)
    with pytest.raises(RuntimeError, match="internal error"):
        _core._debug_panic("on purpose")
    obs, *_ = env.step(ACT)
    assert np.all(np.isfinite(obs))


def test_short_soak_has_no_nan_and_no_panic() -> None:
    from skimmer.tools.soak import soak

    s = soak(40_000, n_envs=64, seed=3, max_seconds=120)
    assert s["wingbeats"] >= 40_000 and not s["timed_out"]
    assert s["non_finite"] == 0 and s["panics"] == 0
    # the unclipped state (infos), not just the clipped observation: finite and physical
    assert s["unphysical"] == 0, s["first_unphysical"]
    assert s["ok"] and s["aborted"] is None
    assert s["episodes"] > 0  # the episode ends (and the same-step resets) were exercised


class _Wrapped:
    """A real vector env whose step is replaced (to feed the soak a failure it must catch)."""

    def __init__(self, real: Any, step: Any) -> None:
        self._real, self._step = real, step

    def __getattr__(self, name: str) -> Any:
        return getattr(self._real, name)

    def step(self, a: Any) -> Any:
        return self._step(self._real, a)


def _patched_make_vec(monkeypatch: pytest.MonkeyPatch, step: Any) -> None:
    import skimmer.tools.soak as soak_module

    real_make_vec = skimmer.make_vec
    monkeypatch.setattr(soak_module, "make_vec", lambda *a, **k: _Wrapped(real_make_vec(*a, **k), step))


def test_soak_fails_fast_on_a_systematic_runtime_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """It used to re-draw the starts and retry forever; now 3 errors in a row abort it."""
    import time

    from skimmer.tools.soak import soak

    def broken(real: Any, a: Any) -> Any:
        raise RuntimeError("internal error: always")

    _patched_make_vec(monkeypatch, broken)
    t0 = time.perf_counter()
    s = soak(10**9, n_envs=4, seed=0, max_seconds=60)
    assert time.perf_counter() - t0 < 10
    assert s["aborted"] and "3 consecutive" in s["aborted"] and "always" in s["aborted"]
    assert s["panics"] == 3 and not s["ok"] and s["wingbeats"] == 0
    with pytest.raises(SystemExit):  # the command exits 1
        from skimmer.tools import soak as soak_mod

        soak_mod.main(["--wingbeats", "1000", "--n-envs", "4"])


def test_soak_stops_at_its_time_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    import time

    from skimmer.tools.soak import soak

    def slow(real: Any, a: Any) -> Any:
        time.sleep(0.02)
        return real.step(a)

    _patched_make_vec(monkeypatch, slow)
    t0 = time.perf_counter()
    s = soak(10**9, n_envs=4, seed=0, max_seconds=0.3)
    assert time.perf_counter() - t0 < 5
    assert s["timed_out"] and 0 < s["wingbeats"] < 10**9
    assert s["ok"]  # running out of time is not a failure of the env


@pytest.mark.parametrize("corrupt", ["inf_y", "nan_xdot", "t_off_grid", "speed_jump", "attached_above_h"])
def test_soak_catches_what_a_clipped_observation_hides(monkeypatch: pytest.MonkeyPatch, corrupt: str) -> None:
    """The observation clips ±inf to ±100 and so hides an infinite state: the soak must check the
    unclipped state of the infos (finite, on the time grid, within the force bounds, a possible
    contact state)."""
    from skimmer.tools.soak import soak

    def step(real: Any, a: Any) -> Any:
        obs, rew, term, trunc, info = real.step(a)
        info = dict(info)
        obs = np.array(obs, copy=True)
        col = {"inf_y": "y", "nan_xdot": "xdot", "t_off_grid": "t", "speed_jump": "ydot", "attached_above_h": "y"}[
            corrupt
        ]
        v = np.array(info[col], dtype=np.float64, copy=True)
        H = real.constants["H"]
        if corrupt == "inf_y":
            v[0], obs[0, 0] = np.inf, 100.0  # what the clipped observation shows
        elif corrupt == "nan_xdot":
            v[0] = np.nan
        elif corrupt == "t_off_grid":
            v[0] += 0.5 * real.constants["period"]
        elif corrupt == "speed_jump":
            v[0] += 100.0 * real.constants["ydot_scale"] * np.sign(v[0] or 1.0)
            obs[0, 1] = np.clip(v[0] / real.constants["ydot_scale"], -100, 100)
        else:
            v[0] = 1.5 * H
            att = np.array(info["attached"], copy=True)
            att[0] = True
            info["attached"] = att
            obs[0, 0], obs[0, 3] = 1.5, 1.0
        info[col] = v
        return obs, rew, term, trunc, info

    _patched_make_vec(monkeypatch, step)
    s = soak(2_000, n_envs=8, seed=1, max_seconds=60)
    assert s["non_finite"] == 0  # the observation itself stays finite...
    assert s["unphysical"] > 0 and not s["ok"], s  # ...but the state is caught


DIGEST = """
import hashlib, numpy as np, skimmer
v = skimmer.make_vec("skimmer/Takeoff-v1", 16, seed=123, threads={threads})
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
        subprocess.run(
            [sys.executable, "-c", DIGEST.format(threads=t)], capture_output=True, text=True, check=True
        ).stdout.strip()
        for t in (1, 2, 1)
    }
    assert len(digests) == 1
