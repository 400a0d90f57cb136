"""The gymnasium ``SkimmerVectorEnv`` (python/skimmer/vector.py, ``skimmer.make_vec``):
registration, spaces and metadata, the autoreset modes, equivalence to single envs (seeds,
threads), ``RecordEpisodeStatistics``, and the infos of done envs.

The reference everywhere is the single env: env i of a native batch reset with seed s must be
``gymnasium.make(id)`` reset with seed s + i, bit for bit, under gymnasium's own auto-reset
semantics (``SyncVectorEnv`` over single envs).
"""

from __future__ import annotations

from typing import Any, cast

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import skimmer
from skimmer.vector import SkimmerVectorEnv
from vector_helpers import (  # pytest puts tests/ on sys.path
    IDS,
    MODES,
    SHORT,
    STATE_KEYS,
    assert_bits,
    native,
    random_actions,
    rollout,
    same_bits,
    states,
    sync,
)

# ---------------------------------------------------------------------------------------------
# registration, spaces, metadata


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_returns_the_native_vector_env(env_id: str) -> None:
    n = 5
    v = native(env_id, n)
    assert isinstance(v, skimmer.vector.SkimmerVectorEnv) and v.task == skimmer.task_of(env_id)
    assert isinstance(v, gymnasium.vector.VectorEnv)
    assert v.num_envs == n
    assert v.task == ("takeoff" if "Takeoff" in env_id else "skim")
    single = gymnasium.make(env_id)
    assert v.single_observation_space == single.observation_space
    assert v.single_action_space == single.action_space
    assert v.observation_space.shape == (n, 4) and v.observation_space.dtype == np.float32
    assert v.action_space.shape == (n, 2) and v.action_space.dtype == np.float32
    assert isinstance(v.observation_space, gymnasium.spaces.Box)
    assert isinstance(single.observation_space, gymnasium.spaces.Box)
    np.testing.assert_array_equal(v.observation_space.low, np.tile(single.observation_space.low, (n, 1)))
    assert v.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    obs, info = v.reset(seed=0)
    assert obs.shape == (n, 4) and obs.dtype == np.float32
    assert v.observation_space.contains(obs)
    for k in STATE_KEYS:
        assert info[k].shape == (n,) and info["_" + k].all()
    obs, rew, term, trunc, info = v.step(v.action_space.sample())
    assert obs.shape == (n, 4) and obs.dtype == np.float32
    assert rew.shape == (n,) and rew.dtype == np.float64
    assert term.dtype == np.bool_ and trunc.dtype == np.bool_
    # The default mode picks the vector entry point too, and skimmer.make_vec is the same class.
    assert isinstance(gymnasium.make_vec(env_id, num_envs=2), SkimmerVectorEnv)
    assert isinstance(skimmer.make_vec(env_id, 2), SkimmerVectorEnv)
    v.close()


def test_same_step_mode_and_config_kwargs() -> None:
    v = native("skimmer/Takeoff-v1", 3, autoreset_mode=AutoresetMode.SAME_STEP, horizon=4, threads=1)
    assert v.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert v.config["takeoff"]["horizon"] == 4
    assert v.threads == 1
    # the class default is untouched
    assert SkimmerVectorEnv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    v.reset(seed=1)
    for k in range(4):
        obs, rew, term, trunc, info = v.step(np.zeros((3, 2), np.float32))
        assert ("final_obs" in info) == (k == 3)
    assert trunc.all() and not term.any()
    assert info["_final_obs"].tolist() == [True] * 3 and info["_final_info"].tolist() == [True] * 3
    for i in range(3):
        assert info["final_obs"][i].shape == (4,) and info["final_obs"][i].dtype == np.float32
        assert not same_bits(info["final_obs"][i], obs[i])
    assert info["final_info"]["beat"].tolist() == [4, 4, 4]
    # after a same-step reset the envs are at the start of a new episode
    assert [s["t"] for s in states(v)] == [0.0, 0.0, 0.0]
    obs, rew, term, trunc, info = v.step(np.zeros((3, 2), np.float32))
    assert info["beat"].tolist() == [1, 1, 1] and "final_obs" not in info


def test_same_step_masks_only_done_envs() -> None:
    n = 6
    env_id = "skimmer/Skim-v1"
    v = native(env_id, n, autoreset_mode=AutoresetMode.SAME_STEP, horizon=SHORT[env_id])
    seen_partial = False
    for obs, rew, term, trunc, info in rollout(v, 3, random_actions(n, 40))[1:]:
        done = term | trunc
        if not done.any():
            assert "final_obs" not in info and "final_info" not in info
            continue
        seen_partial |= bool(done.any() and not done.all())
        assert info["_final_obs"].tolist() == done.tolist()
        assert info["_final_info"].tolist() == done.tolist()
        for i in range(n):
            assert (info["final_obs"][i] is None) == (not done[i])
    assert seen_partial, "the rollout should end some envs but not others in one step"


# ---------------------------------------------------------------------------------------------
# equivalence to single envs


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.name)
@pytest.mark.parametrize("env_id", IDS)
def test_equals_sync_vector_env_of_single_envs(env_id: str, mode: AutoresetMode) -> None:
    n, seed, steps = 4, 1234, 40
    kw = {"horizon": SHORT[env_id]}
    actions = random_actions(n, steps, seed=7)
    nat = rollout(native(env_id, n, autoreset_mode=mode, **kw), seed, actions)
    ref = rollout(sync(env_id, n, mode, **kw), seed, actions)
    assert_bits(nat[0][0], ref[0][0], "reset obs")
    ends = 0
    for k, ((o, r, te, tr, info), (o2, r2, te2, tr2, info2)) in enumerate(zip(nat[1:], ref[1:])):
        assert_bits(o, o2, f"step {k} obs")
        assert_bits(r, r2, f"step {k} rewards")
        assert_bits(te, te2, f"step {k} terminated")
        assert_bits(tr, tr2, f"step {k} truncated")
        done = te | tr
        ends += int(done.sum())
        if mode == AutoresetMode.NEXT_STEP:
            # state keys of every env: a reset env's info is its reset state
            for key in STATE_KEYS:
                assert_bits(info[key], np.asarray(info2[key], dtype=info[key].dtype), f"step {k} info[{key}]")
            for key in ("q", "p", "effort", "breaks", "success"):
                if key not in info2:  # every env was resetting
                    assert (info["beat"] == 0).all()
                    continue
                m = info2["_" + key]
                assert_bits(info[key][m], np.asarray(info2[key], dtype=info[key].dtype)[m], f"step {k} {key}")
        else:
            assert ("final_obs" in info) == ("final_obs" in info2) == bool(done.any())
            for i in np.flatnonzero(done):
                assert_bits(info["final_obs"][i], info2["final_obs"][i], f"step {k} final_obs[{i}]")
                for key in ("t", "y", "q", "p", "beat", "success", "budget_exceeded"):
                    want = info2["final_info"][key][i]
                    assert info["final_info"][key][i] == want, f"step {k} final_info[{key}][{i}]"
    assert ends >= n, "the rollout should cross episode boundaries"


@pytest.mark.parametrize("env_id", IDS)
def test_env_i_is_gymnasium_make_seeded_s_plus_i(env_id: str) -> None:
    """NEXT_STEP by hand: the step after a done resets (reward 0, flags false, action ignored)."""
    n, seed, steps = 3, 99, 30
    kw: dict[str, Any] = {"horizon": SHORT[env_id]}
    actions = random_actions(n, steps, seed=3)
    nat = rollout(native(env_id, n, **kw), seed, actions)
    for i in range(n):
        e = gymnasium.make(env_id, **kw)
        o, _ = e.reset(seed=seed + i)
        assert_bits(nat[0][0][i], o, f"env {i} reset")
        ended = False
        for k, a in enumerate(actions):
            obs, rew, term, trunc, info = nat[k + 1]
            if ended:
                o, _ = e.reset()
                assert rew[i] == 0.0 and not term[i] and not trunc[i] and info["beat"][i] == 0
                ended = False
            else:
                o, r, te, tr, _ = e.step(a[i])
                assert rew[i].tobytes() == np.float64(r).tobytes() and (term[i], trunc[i]) == (te, tr)
                ended = te or tr
            assert_bits(obs[i], o, f"env {i} step {k}")


def test_threads_and_partition_do_not_change_a_bit() -> None:
    env_id = "skimmer/Skim-v1"
    n, seed = 8, 555
    actions = random_actions(n, 40, seed=11)
    kw = {"horizon": SHORT[env_id]}
    for mode in MODES:
        one = rollout(native(env_id, n, threads=1, autoreset_mode=mode, **kw), seed, actions)
        two = rollout(native(env_id, n, threads=2, autoreset_mode=mode, **kw), seed, actions)
        solo = rollout(native(env_id, 1, threads=1, autoreset_mode=mode, **kw), seed + 3, actions[:, 3:4])
        assert_bits(one[0][0], two[0][0])
        assert_bits(one[0][0][3:4], solo[0][0])
        for k in range(1, len(one)):
            for j in range(4):
                assert_bits(one[k][j], two[k][j], f"{mode.name} step {k} item {j}")
                assert_bits(one[k][j][3:4], solo[k][j], f"{mode.name} step {k} item {j}: env 3 of 8")
            for key in ("t", "x", "y", "effort", "beat"):
                assert_bits(one[k][4][key], two[k][4][key])
                assert_bits(one[k][4][key][3:4], solo[k][4][key])
            if "final_obs" in one[k][4]:
                assert one[k][4]["_final_obs"].tolist() == two[k][4]["_final_obs"].tolist()
                fo = one[k][4]["final_obs"]
                if fo[3] is not None:
                    assert_bits(fo[3], solo[k][4]["final_obs"][0])


def test_seed_argument_and_seed_lists() -> None:
    env_id = "skimmer/Takeoff-v1"
    a, _ = native(env_id, 4).reset(seed=42)
    b, _ = cast(Any, skimmer.make_vec(env_id, 4, seed=42)).reset()  # the constructor's seed: first reset
    c, _ = native(env_id, 4).reset(seed=[42, 43, 44, 45])
    assert_bits(a, b)
    assert_bits(a, c)
    with pytest.raises(ValueError, match="consecutive"):
        native(env_id, 4).reset(seed=[42, 1, 2, 3])
    v = native(env_id, 4)
    o1, _ = v.reset(seed=42)
    o2, _ = v.reset()  # continues every env's stream
    assert not same_bits(o1, o2)
    s = sync(env_id, 4, AutoresetMode.NEXT_STEP)
    s.reset(seed=42)
    assert_bits(o2, s.reset()[0])


# ---------------------------------------------------------------------------------------------
# RecordEpisodeStatistics


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.name)
def test_record_episode_statistics(mode: AutoresetMode) -> None:
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    if mode == AutoresetMode.SAME_STEP and tuple(int(v) for v in gymnasium.__version__.split(".")[:2]) < (1, 4):
        # gymnasium < 1.4's wrapper zeroes the first reward after a SAME_STEP reset (it treats
        # every mode as NEXT_STEP); ray[rllib] 2.61 pins gymnasium 1.2.2 (make pytest-rllib)
        pytest.xfail(f"RecordEpisodeStatistics SAME_STEP bug in gymnasium {gymnasium.__version__}")

    env_id = "skimmer/Skim-v1"
    n = 5
    env = RecordEpisodeStatistics(native(env_id, n, autoreset_mode=mode, horizon=SHORT[env_id]))
    env.reset(seed=8)
    ret = np.zeros(n)
    length = np.zeros(n, dtype=int)
    prev_done = np.zeros(n, dtype=bool)
    episodes = 0
    for a in random_actions(n, 60, seed=5):
        obs, rew, term, trunc, info = env.step(a)
        done = term | trunc
        for i in range(n):
            if mode == AutoresetMode.NEXT_STEP and prev_done[i]:
                assert rew[i] == 0.0 and not done[i]  # the reset step
                ret[i], length[i] = 0.0, 0
                continue
            ret[i] += rew[i]
            length[i] += 1
        if done.any():
            assert info["_episode"].tolist() == done.tolist()
            beats = info["final_info"]["beat"] if mode == AutoresetMode.SAME_STEP else info["beat"]
            for j in np.flatnonzero(done):
                assert info["episode"]["r"][j] == pytest.approx(ret[j], rel=1e-12, abs=1e-12)
                assert info["episode"]["l"][j] == length[j] == beats[j]
                assert info["episode"]["t"][j] >= 0.0
                episodes += 1
                if mode == AutoresetMode.SAME_STEP:
                    ret[j], length[j] = 0.0, 0
        else:
            assert "episode" not in info
        prev_done = done
    assert episodes >= n
    assert len(env.return_queue) == episodes


# ---------------------------------------------------------------------------------------------
# regressions of gaps found while writing the batched-env tests (fixed in the source)


def test_same_step_info_of_a_done_env_is_its_reset_info() -> None:
    env_id = "skimmer/Takeoff-v1"
    n = 2
    nat = native(env_id, n, autoreset_mode=AutoresetMode.SAME_STEP, horizon=3)
    ref = sync(env_id, n, AutoresetMode.SAME_STEP, horizon=3)
    a = random_actions(n, 3)
    for x, y in zip(rollout(nat, 0, a)[1:], rollout(ref, 0, a)[1:]):
        for key in STATE_KEYS:
            assert_bits(x[4][key], np.asarray(y[4][key], dtype=x[4][key].dtype), key)


def test_vector_info_has_the_single_env_info_keys() -> None:
    env_id = "skimmer/Skim-v1"
    e = gymnasium.make(env_id)
    e.reset(seed=0)
    single_keys = set(e.step(np.zeros(2, np.float32))[4])
    v = native(env_id, 2)
    v.reset(seed=0)
    info = v.step(np.zeros((2, 2), np.float32))[4]
    assert single_keys <= {k for k in info if not k.startswith("_")}
