"""The SB3 ``SkimmerVecEnv`` (python/skimmer/sb3.py, ``skimmer.make_vec(..., backend="sb3")``): the
whole VecEnv interface, same-step resets with terminal observations and episodes, infos equal to
a DummyVecEnv of Monitor-wrapped envs, bad actions, and SB3's wrappers, evaluation and PPO.

The reference everywhere is the single env: env i of a native batch reset with seed s must be
``gymnasium.make(id)`` reset with seed s + i, bit for bit, under gymnasium's own auto-reset
semantics (``SyncVectorEnv`` over single envs).
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Any, cast

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import skimmer
from vector_helpers import assert_bits, native, random_actions, same_bits  # pytest puts tests/ on sys.path

# ---------------------------------------------------------------------------------------------
# stable-baselines3


def sb3(n: int = 3, **kw: Any) -> Any:
    return skimmer.make_vec("skimmer/Takeoff-v1", n, backend="sb3", threads=1, **kw)


def test_sb3_is_a_vec_env_with_the_whole_interface() -> None:
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import VecEnv

    from skimmer.sb3 import SkimmerVecEnv

    n = 3
    v = sb3(n, seed=21)
    assert isinstance(v, VecEnv) and isinstance(v, SkimmerVecEnv)
    assert v.num_envs == n
    assert v.observation_space == gymnasium.make("skimmer/Takeoff-v1").observation_space
    assert v.action_space.shape == (2,)
    obs = np.asarray(v.reset())
    assert obs.shape == (n, 4) and obs.dtype == np.float32
    assert_bits(obs, native("skimmer/Takeoff-v1", n).reset(seed=21)[0])  # seed= is the first reset's
    assert len(v.reset_infos) == n
    # step == step_async + step_wait
    twin = sb3(n, seed=21)
    twin.reset()
    a = random_actions(n, 1)[0]
    v.step_async(a)
    got = v.step_wait()
    want = twin.step(a)
    for j in range(3):
        assert_bits(got[j], want[j])
    assert got[1].dtype == np.float32 and got[2].dtype == np.bool_
    assert isinstance(got[3], list) and len(got[3]) == n and _nan_equal(got[3], want[3])
    with pytest.raises(RuntimeError):
        v.step_wait()
    # seed(): a list, and the next reset reproduces it
    seeds = v.seed(100)
    assert seeds == [100, 101, 102]
    o1 = v.reset()
    v.step(a)
    assert v.seed(100) == seeds
    o2 = v.reset()
    assert_bits(o1, o2)
    assert_bits(o1, native("skimmer/Takeoff-v1", n).reset(seed=100)[0])
    o3 = v.reset()  # no seed: each env continues its stream
    assert not same_bits(o1, o3)
    assert isinstance(v.seed(), list)
    # set_options: the next reset only
    v.set_options({"ydot": np.array([0.01, 0.02, 0.03]), "x": 2e-3})
    v.reset()
    st = v.env_method("state")
    assert [s["ydot"] for s in st] == [0.01, 0.02, 0.03] and all(s["x"] == 2e-3 for s in st)
    v.set_options([{"xdot": 0.1}, {"xdot": 0.2}, {"xdot": 0.3}])
    v.reset()
    assert [s["xdot"] for s in v.env_method("state")] == [0.1, 0.2, 0.3]
    v.reset()
    assert all(s["x"] == 0.0 and s["xdot"] == 0.0 for s in v.env_method("state"))
    # get_attr / set_attr / env_method / env_is_wrapped
    assert v.get_attr("config")[0]["takeoff"]["horizon"] == 200
    assert len(v.get_attr("constants")) == n
    v.set_attr("tag", 7)
    v.set_attr("tag", 9, indices=[1])
    assert v.get_attr("tag") == [7, 9, 7]
    assert v.get_attr("tag", indices=2) == [7]
    assert v.env_method("state", indices=[1]) == [v.env_method("state")[1]]
    # Monitor: the infos carry its `episode` (test_sb3_infos_are_dummy_vec_envs_of_monitored_envs)
    assert v.env_is_wrapped(Monitor) == [True] * n
    assert v.env_is_wrapped(Monitor, indices=[0]) == [True]
    assert v.env_is_wrapped(gymnasium.wrappers.TimeLimit) == [False] * n
    v.close()
    twin.close()


def _nan_equal(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> bool:
    """== on info dicts where NaN equals NaN."""
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if x.keys() != y.keys():
            return False
        for k in x:
            vx, vy = x[k], y[k]
            if isinstance(vx, float) and isinstance(vy, float) and math.isnan(vx) and math.isnan(vy):
                continue
            if isinstance(vx, np.ndarray):
                if not same_bits(vx, vy):
                    return False
            elif isinstance(vx, dict):
                if {kk: vv for kk, vv in vx.items() if kk != "t"} != {kk: vv for kk, vv in vy.items() if kk != "t"}:
                    return False
            elif vx != vy:
                return False
    return True


def test_sb3_same_step_reset_terminal_observation_and_episode() -> None:
    n, horizon, seed = 3, 5, 31
    # episode["t"] is SB3 Monitor's: the wall time (s, rounded to 1 µs) from the VecEnv's
    # creation to the step that ended the episode. It is checked against clock readings taken
    # around the creation and around that step, so the bounds hold on a loaded machine too.
    import skimmer.sb3  # noqa: F401  (SB3's import is not part of the creation timed here)

    made_lo = time.perf_counter()
    v = sb3(n, seed=seed, horizon=horizon)
    made_hi = time.perf_counter()
    ref = native("skimmer/Takeoff-v1", n, autoreset_mode=AutoresetMode.SAME_STEP, horizon=horizon)
    v.reset()
    ref.reset(seed=seed)
    ret = np.zeros(n)
    acts = random_actions(n, 2 * horizon + 2, seed=4)
    for k, a in enumerate(acts):
        step_lo = time.perf_counter()
        obs, rew, done, infos = v.step(a)
        step_hi = time.perf_counter()
        robs, rrew, rterm, rtrunc, rinfo = ref.step(a)
        assert_bits(obs, robs)
        assert_bits(rew, rrew.astype(np.float32))
        assert_bits(done, rterm | rtrunc)
        ret += rrew
        for i in range(n):
            if (k + 1) % horizon == 0:
                assert done[i]
                d = infos[i]
                assert_bits(d["terminal_observation"], rinfo["final_obs"][i])
                assert not np.shares_memory(d["terminal_observation"], obs)
                assert d["TimeLimit.truncated"] is True
                assert set(d["episode"]) == {"r", "l", "t"}
                assert d["episode"]["r"] == pytest.approx(ret[i], rel=1e-12)
                assert d["episode"]["l"] == horizon
                rounding = 5e-7  # round(t, 6)
                assert step_lo - made_hi - rounding <= d["episode"]["t"] <= step_hi - made_lo + rounding
                ret[i] = 0.0
                # the returned obs is the new episode's first
                assert v.env_method("state", indices=[i])[0]["t"] == 0.0
            else:
                assert not done[i]
                assert "terminal_observation" not in infos[i] and "episode" not in infos[i]


def _dummy_monitored(env_id: str, n: int, seed: int, **kw: Any) -> Any:
    """What an SB3 user builds by hand: a DummyVecEnv of Monitor-wrapped ``gymnasium.make`` envs,
    env i seeded ``seed + i``."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    ref = DummyVecEnv([lambda: Monitor(gymnasium.make(env_id, **kw)) for _ in range(n)])
    ref.seed(seed)
    return ref


def _same_info(got: dict[str, Any], want: dict[str, Any], where: str) -> None:
    assert got.keys() == want.keys(), f"{where}: {sorted(set(got) ^ set(want))}"
    for k, w in want.items():
        g = got[k]
        if k == "episode":
            # r: the exact sum (Monitor rounds it to 6 decimals); t: wall time, each its own clock
            assert g.keys() == w.keys() == {"r", "l", "t"}, where
            assert round(g["r"], 6) == w["r"] and g["l"] == w["l"], (where, g, w)
            assert isinstance(g["t"], float) and g["t"] >= 0.0
        elif isinstance(w, np.ndarray):
            assert g.dtype == w.dtype and g.shape == w.shape, where
            assert_bits(g, w, f"{where}.{k}")
        else:
            assert type(g) is type(w) and same_bits(g, w), f"{where}.{k}: {g!r} != {w!r}"


@pytest.mark.parametrize("env_id, horizon", [("skimmer/Takeoff-v1", 5), ("skimmer/Skim-v1", 15)])
def test_sb3_infos_are_dummy_vec_envs_of_monitored_envs(env_id: str, horizon: int) -> None:
    """The SB3 VecEnv against DummyVecEnv([Monitor(gymnasium.make(id))] * n), step by step across
    autoresets (truncations; Skim's meniscus breaks terminate too): the same observations,
    rewards and dones, and the same infos: reset_infos (23 keys, after each autoreset the new
    episode's), step infos (23 keys and TimeLimit.truncated), a done env's terminal_observation
    and episode. Before, reset_infos were empty and step infos carried 10 of the 22 keys of then."""
    n, seed = 3, 41
    ours = skimmer.make_vec(env_id, n, backend="sb3", seed=seed, threads=1, horizon=horizon)
    ref = _dummy_monitored(env_id, n, seed, horizon=horizon)
    assert_bits(ours.reset(), ref.reset())
    for i in range(n):
        _same_info(ours.reset_infos[i], ref.reset_infos[i], f"reset_infos[{i}]")
        assert len(ours.reset_infos[i]) == 23
    ends = {"truncated": 0, "terminated": 0}
    for k, a in enumerate(random_actions(n, 3 * horizon + 1, seed=6)):
        obs, rew, done, infos = ours.step(a)
        robs, rrew, rdone, rinfos = ref.step(a)
        assert_bits(obs, robs, f"step {k} obs")
        assert_bits(rew, rrew, f"step {k} rewards")
        assert_bits(done, rdone, f"step {k} dones")
        for i in range(n):
            _same_info(infos[i], rinfos[i], f"step {k} infos[{i}]")
            _same_info(ours.reset_infos[i], ref.reset_infos[i], f"step {k} reset_infos[{i}]")
            if done[i]:
                ends["truncated" if infos[i]["TimeLimit.truncated"] else "terminated"] += 1
    assert ends["truncated"] > 0 and (env_id.startswith("skimmer/Takeoff") or ends["terminated"] > 0), ends
    # Monitor's statistics, through env_method as on a DummyVecEnv of Monitors
    for name in ("get_episode_rewards", "get_episode_lengths", "get_total_steps"):
        assert ours.env_method(name) == ref.env_method(name), name
    assert all(
        len(t) == len(r) for t, r in zip(ours.env_method("get_episode_times"), ref.env_method("get_episode_rewards"))
    )


def test_sb3_without_stable_baselines3_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without SB3 installed the error was a bare ModuleNotFoundError; it names the extra."""
    import sys

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # what an absent package raises
    for name in [m for m in sys.modules if m.startswith("stable_baselines3.")] + ["skimmer.sb3"]:
        monkeypatch.delitem(sys.modules, name, raising=False)
    monkeypatch.delattr(skimmer, "sb3", raising=False)
    with pytest.raises(ModuleNotFoundError, match=r'pip install "skimmer-gym\[sb3\]"') as e:
        skimmer.make_vec("skimmer/Takeoff-v1", 2, backend="sb3")
    assert (e.value.name or "").split(".")[0] == "stable_baselines3"


def test_sb3_terminations_are_not_time_limits() -> None:
    n = 5
    v = cast(Any, skimmer.make_vec("skimmer/Skim-v1", n, backend="sb3", seed=3, threads=2, horizon=15))
    v.reset()
    ret = np.zeros(n)
    length = np.zeros(n, dtype=int)
    kinds = set()
    ref = native("skimmer/Skim-v1", n, autoreset_mode=AutoresetMode.SAME_STEP, horizon=15)
    ref.reset(seed=3)
    for a in random_actions(n, 40, seed=5):
        obs, rew, done, infos = v.step(a)
        _, rrew, rterm, rtrunc, _ = ref.step(a)
        ret += rrew
        length += 1
        for i in np.flatnonzero(done):
            d = infos[i]
            assert d["TimeLimit.truncated"] == bool(rtrunc[i] and not rterm[i])
            kinds.add(d["TimeLimit.truncated"])
            assert d["episode"]["l"] == length[i]
            assert d["episode"]["r"] == pytest.approx(ret[i], rel=1e-12)
            ret[i], length[i] = 0.0, 0
    assert kinds == {True, False}, "the rollout should both truncate and terminate"


def test_sb3_stored_observations_survive_later_steps() -> None:
    n = 4
    v = sb3(n, seed=0, horizon=3)
    first = v.reset()
    kept = first.copy()
    prev = first
    for a in random_actions(n, 7, seed=1):
        obs, _, done, infos = v.step(a)
        assert not np.shares_memory(obs, prev)
        assert_bits(prev, kept)  # the stored array did not change under us
        for i in np.flatnonzero(done):
            assert not np.shares_memory(infos[i]["terminal_observation"], obs)
        prev, kept = obs, obs.copy()
    assert_bits(first, first.copy())


def test_sb3_bad_actions_raise_and_change_no_env() -> None:
    n = 3
    v, twin = sb3(n, seed=2), sb3(n, seed=2)
    v.reset()
    twin.reset()
    a = random_actions(n, 1)[0]
    before = v.env_method("state")
    for bad in (np.zeros((n, 3)), np.array([[0.0, 0.0], [np.nan, 0.0], [0.0, 0.0]]), np.full((n, 2), np.inf)):
        with pytest.raises(ValueError):
            v.step(bad)
        assert v.env_method("state") == before
    assert_bits(v.step(a)[0], twin.step(a)[0])


def test_sb3_wrappers_evaluate_policy_and_ppo() -> None:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    torch.set_num_threads(1)
    n, horizon = 2, 6
    # VecMonitor works, and says what it says over Monitor-wrapped envs: its statistics replace theirs
    with pytest.warns(UserWarning, match="already wrapped with a `Monitor`"):
        mon = VecMonitor(sb3(n, seed=1, horizon=horizon))
    mon.reset()
    ret = np.zeros(n)
    for k in range(horizon):
        obs, rew, done, infos = mon.step(np.zeros((n, 2), np.float32))
        ret += rew
    assert done.all()
    for i in range(n):
        assert infos[i]["episode"]["l"] == horizon
        assert infos[i]["episode"]["r"] == pytest.approx(ret[i], rel=1e-5)

    norm = VecNormalize(sb3(n, seed=1, horizon=horizon))
    obs = np.asarray(norm.reset())
    assert obs.shape == (n, 4)
    for a in random_actions(n, 2 * horizon):
        step = norm.step(a)
        obs, rew, done, infos = np.asarray(step[0]), step[1], step[2], step[3]
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
    assert "terminal_observation" in infos[0]

    class Zero:
        def predict(self, obs: Any, state: Any = None, episode_start: Any = None, deterministic: bool = True) -> Any:
            return np.zeros((len(obs), 2), np.float32), None

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # it warned "not wrapped with a Monitor" on the bare VecEnv
        result = evaluate_policy(Zero(), sb3(n, seed=3, horizon=horizon), n_eval_episodes=4)
    mean, std = cast(tuple[float, float], result)
    assert math.isfinite(mean) and math.isfinite(std) and mean < 0.0
    with pytest.warns(UserWarning, match="already wrapped with a `Monitor`"):
        vec_monitored = VecMonitor(sb3(n, seed=3, horizon=horizon))
    result = evaluate_policy(Zero(), vec_monitored, n_eval_episodes=4)
    mean2, _ = cast(tuple[float, float], result)
    assert mean2 == pytest.approx(mean, rel=1e-5)

    model = PPO(
        "MlpPolicy", sb3(n, seed=0, horizon=20), n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu", verbose=0
    )
    model.learn(total_timesteps=64)
    assert model.num_timesteps >= 64
