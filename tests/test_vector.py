"""The native batched envs: gymnasium ``SkimmerVectorEnv`` (python/skimmer/vector.py), the SB3
``SkimmerVecEnv`` (python/skimmer/sb3.py), ``skimmer.make_vec`` and ``skimmer.simulate_batch``.

The reference everywhere is the single env: env i of a native batch reset with seed s must be
``gymnasium.make(id)`` reset with seed s + i, bit for bit, under gymnasium's own auto-reset
semantics (``SyncVectorEnv`` over single envs).
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Any, Callable, cast

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from numpy.typing import NDArray

import skimmer
from skimmer.vector import SkimmerVectorEnv

IDS = ["skimmer/Takeoff-v1", "skimmer/Skim-v1"]
MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP]
STATE_KEYS = ("t", "x", "xdot", "y", "ydot", "attached")
# Horizons short enough that a few dozen random steps cross several episode boundaries
# (Skim also terminates on meniscus breaks).
SHORT = {"skimmer/Takeoff-v1": 7, "skimmer/Skim-v1": 15}


def native(env_id: str, n: int, **kw: Any) -> SkimmerVectorEnv:
    v = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    assert isinstance(v, SkimmerVectorEnv)
    return v


def sync(env_id: str, n: int, mode: AutoresetMode, **kw: Any) -> SyncVectorEnv:
    fns: list[Callable[[], gymnasium.Env]] = [lambda: gymnasium.make(env_id, **kw) for _ in range(n)]
    return SyncVectorEnv(fns, autoreset_mode=mode)


def random_actions(n: int, steps: int, seed: int = 0) -> NDArray[np.float32]:
    """(steps, n, 2) actions, a little outside [-1, 1] (the env clips)."""
    return np.random.default_rng(seed).uniform(-1.1, 1.1, (steps, n, 2)).astype(np.float32)


def same_bits(a: Any, b: Any) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_bits(a: Any, b: Any, what: str = "") -> None:
    assert same_bits(a, b), f"{what}: {np.asarray(a)!r} != {np.asarray(b)!r}"


def rollout(venv: Any, seed: int, actions: NDArray[np.float32]) -> list[tuple[Any, ...]]:
    """[reset obs, then (obs, rew, term, trunc, info) per step]."""
    obs, _ = venv.reset(seed=seed)
    out: list[tuple[Any, ...]] = [(obs,)]
    for a in actions:
        out.append(venv.step(a))
    return out


def states(venv: Any) -> list[dict[str, Any]]:
    return [venv.state(i) for i in range(venv.num_envs)]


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
# bad input


BAD_ACTIONS: list[tuple[str, Callable[[int], Any]]] = [
    ("flat", lambda n: np.zeros(2 * n, np.float32)),
    ("one row", lambda n: np.zeros(2, np.float32)),
    ("three columns", lambda n: np.zeros((n, 3), np.float32)),
    ("extra env", lambda n: np.zeros((n + 1, 2), np.float32)),
    ("3-D", lambda n: np.zeros((n, 2, 1), np.float32)),
    ("scalar", lambda n: np.float32(0.0)),
    ("strings", lambda n: np.full((n, 2), "a")),
    ("objects", lambda n: np.zeros((n, 2), dtype=object)),
    ("complex", lambda n: np.zeros((n, 2), dtype=np.complex64)),
    ("nan", lambda n: np.array([[0.1, 0.2]] * (n - 1) + [[np.nan, 0.0]], np.float32)),
    ("inf", lambda n: np.array([[0.1, 0.2], [0.3, np.inf]] + [[0.0, 0.0]] * (n - 2), np.float32)),
    ("-inf float64", lambda n: np.array([[-np.inf, 0.2]] + [[0.0, 0.0]] * (n - 1), np.float64)),
]


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.name)
@pytest.mark.parametrize("name,bad", BAD_ACTIONS, ids=[b[0] for b in BAD_ACTIONS])
def test_bad_actions_raise_and_change_no_env(name: str, bad: Callable[[int], Any], mode: AutoresetMode) -> None:
    env_id = "skimmer/Takeoff-v1"
    n = 4
    v = native(env_id, n, autoreset_mode=mode, horizon=3, threads=2)
    twin = native(env_id, n, autoreset_mode=mode, horizon=3, threads=1)
    acts = random_actions(n, 8, seed=2)
    v.reset(seed=5)
    twin.reset(seed=5)
    for k, a in enumerate(acts):
        before = states(v)
        with pytest.raises(ValueError):
            v.step(bad(n))
        assert states(v) == before, f"step {k}: an env changed"
        got, want = v.step(a), twin.step(a)
        for j in range(4):
            assert_bits(got[j], want[j], f"{name}: step {k} item {j} differs from the twin")


def test_actions_lists_ints_and_strided_arrays_are_accepted() -> None:
    n = 3
    a = random_actions(n, 1)[0]
    v = [native("skimmer/Takeoff-v1", n) for _ in range(4)]
    for e in v:
        e.reset(seed=0)
    strided = np.asfortranarray(np.repeat(a, 2, axis=1))[:, ::2]
    outs = [v[0].step(a), v[1].step(a.tolist()), v[2].step(strided), v[3].step(a.astype(np.float64))]
    for o in outs[1:]:
        for j in range(4):
            assert_bits(outs[0][j], o[j])
    ints = [native("skimmer/Takeoff-v1", n) for _ in range(2)]
    for e in ints:
        e.reset(seed=0)
    assert_bits(ints[0].step(np.ones((n, 2), np.int64))[0], ints[1].step(np.ones((n, 2), np.float32))[0])


def test_core_batch_reads_actions_in_row_order_whatever_the_memory_order() -> None:
    # The binding's own input path (the vector envs make their actions C-contiguous first): a
    # Fortran-ordered (n, 2) array is contiguous too, but column-major.
    n = 5
    a = np.ascontiguousarray(random_actions(n, 3)[0], dtype=np.float64)
    b = [skimmer._core.BatchEnv("takeoff", n, None, None, 1) for _ in range(3)]
    for e in b:
        e.reset(0)
    outs = [b[0].step(a), b[1].step(np.asfortranarray(a)), b[2].step(np.ascontiguousarray(a.T).T)]
    for o in outs[1:]:
        for j in range(4):
            assert_bits(outs[0][j], o[j])


@pytest.mark.parametrize("make", ["gymnasium.make_vec", "skimmer.make_vec", "sb3"])
def test_unknown_config_kwarg_names_it(make: str) -> None:
    with pytest.raises(ValueError, match="not_a_key"):
        if make == "gymnasium.make_vec":
            native("skimmer/Takeoff-v1", 2, not_a_key=1)
        elif make == "skimmer.make_vec":
            skimmer.make_vec("skimmer/Skim-v1", 2, not_a_key=1)
        else:
            skimmer.make_vec("skimmer/Skim-v1", 2, backend="sb3", not_a_key=1)
    with pytest.raises(ValueError, match="horizon"):
        skimmer.make_vec("skimmer/Takeoff-v1", 2, horizon=-3)


def test_bad_constructor_arguments() -> None:
    with pytest.raises(ValueError, match="env_id"):
        skimmer.make_vec("skimmer/Nope-v0", 2)
    with pytest.raises(ValueError, match="backend"):
        skimmer.make_vec("skimmer/Takeoff-v1", 2, backend="torch")
    with pytest.raises(ValueError, match="n_envs"):
        skimmer.make_vec("skimmer/Takeoff-v1", 0)
    with pytest.raises(ValueError, match="threads"):
        skimmer.make_vec("skimmer/Takeoff-v1", 2, threads=0)
    with pytest.raises(ValueError):
        native("skimmer/Takeoff-v1", 2, autoreset_mode="sometimes")
    with pytest.raises(ValueError):
        native("skimmer/Takeoff-v1", 2, render_mode="rgb_array")


@pytest.mark.parametrize(
    "options,match",
    [
        ({"z": 0.0}, "z"),
        ({"seed": 3}, "seed"),
        ({"ydot": [0.0, 0.1]}, "broadcast|per env|shape"),  # 2 values for 3 envs
        ({"xdot": [0.0, np.nan, 0.0]}, "finite"),
        ({"y": np.inf}, "finite"),
        ({"y": [-1e-4, 1.0, -1e-4]}, "above|outside"),  # env 1 above the meniscus (or out of range)
    ],
)
def test_bad_reset_options_raise_and_change_no_env(options: dict[str, Any], match: str) -> None:
    v = native("skimmer/Takeoff-v1", 3)
    v.reset(seed=1)
    v.step(np.zeros((3, 2), np.float32))
    before = states(v)
    with pytest.raises(ValueError, match=match):
        v.reset(seed=2, options=options)
    assert states(v) == before


def test_reset_options_set_start_states() -> None:
    env_id = "skimmer/Takeoff-v1"
    n = 3
    ydot = np.array([-0.01, 0.0, 0.02])
    v = native(env_id, n)
    obs, info = v.reset(seed=4, options={"ydot": ydot, "x": 1e-3, "y": -2e-4, "xdot": [0.0, 0.05, 0.1]})
    for i in range(n):
        s = v.state(i)
        assert s["ydot"] == ydot[i] and s["x"] == 1e-3 and s["y"] == -2e-4
        assert s["xdot"] == [0.0, 0.05, 0.1][i]
        assert s["t"] == 0.0 and s["attached"] is True
        assert info["ydot"][i] == ydot[i]
        e = gymnasium.make(env_id)
        o, _ = e.reset(seed=4 + i, options={"ydot": ydot[i], "x": 1e-3, "y": -2e-4, "xdot": [0.0, 0.05, 0.1][i]})
        assert_bits(obs[i], o)
    # options apply to that reset only; unset keys are drawn per env from its own stream
    obs, _ = v.reset(seed=4, options={"ydot": 0.0})
    for i in range(n):
        e = gymnasium.make(env_id)
        assert_bits(obs[i], e.reset(seed=4 + i, options={"ydot": 0.0})[0])
        assert v.state(i)["ydot"] == 0.0 and v.state(i)["x"] == 0.0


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


# ---------------------------------------------------------------------------------------------
# simulate_batch


def _row_equal(batch: dict[str, Any], b: int, single: dict[str, Any]) -> None:
    for k in ("t", "x", "xdot", "y", "ydot", "attached"):
        assert_bits(batch[k][b], single[k], f"row {b} {k}")
    assert batch["takeoff_times"][b] == single["takeoff_times"], f"row {b} takeoff_times"
    assert batch["reattach_times"][b] == single["reattach_times"], f"row {b} reattach_times"


@pytest.mark.parametrize("threads", [1, 2])
def test_simulate_batch_rows_equal_simulate(threads: int) -> None:
    n = 40
    q = np.array([0.5, 1.5, 3.0, 6.5, 4.0, 2.5])
    p = np.array([0.0, 0.5, 1.0, 0.3, 2.0, 0.1])
    y0 = np.array([np.nan, -2e-4, np.nan, np.nan, -1e-4, np.nan])
    ydot0 = np.array([0.0, 0.01, -0.02, 0.0, 0.0, 0.03])
    out = skimmer.simulate_batch(q, p, n, y0=y0, ydot0=ydot0, xdot0=0.05, threads=threads)
    assert out["y"].shape == (6, n + 1) and out["attached"].shape == (6, n + 1)
    assert len(out["takeoff_times"]) == 6
    assert out["takeoff_times"][3], "q = 6.5 takes off"
    for b in range(6):
        single = skimmer.simulate(q[b], p[b], n, y0=None if np.isnan(y0[b]) else y0[b], ydot0=ydot0[b], xdot0=0.05)
        _row_equal(out, b, single)
    # a (B, n) schedule against a held p
    rng = np.random.default_rng(0)
    qs = rng.uniform(0.0, 7.0, (6, n))
    out = skimmer.simulate_batch(qs, p, n, threads=threads)
    assert any(out["takeoff_times"])
    for b in range(6):
        _row_equal(out, b, skimmer.simulate(qs[b], p[b], n))
    # both schedules, scalar p broadcast over rows
    out = skimmer.simulate_batch(qs, 0.4, n, threads=threads, rtol=1e-8)
    for b in (0, 5):
        _row_equal(out, b, skimmer.simulate(qs[b], 0.4, n, rtol=1e-8))


def test_simulate_batch_threads_identical() -> None:
    q = np.linspace(0.5, 7.0, 9)
    a = skimmer.simulate_batch(q, 0.5, 30, threads=1)
    b = skimmer.simulate_batch(q, 0.5, 30, threads=2)
    for k in ("t", "x", "xdot", "y", "ydot", "attached"):
        assert_bits(a[k], b[k])
    assert a["takeoff_times"] == b["takeoff_times"]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"q": np.ones((3, 4)), "p": np.zeros(3)},  # schedule length != n
        {"q": np.ones(3), "p": np.zeros(4)},  # rows disagree
        {"q": np.ones((3, 5, 1)), "p": np.zeros(3)},  # 3-D
        {"q": np.ones(3), "p": np.zeros(3), "y0": np.zeros(2)},
        {"q": np.ones(3), "p": np.zeros(3), "ydot0": np.zeros(4)},
        {"q": 1.0, "p": 0.5},  # no batch dimension
        {"q": np.ones(2), "p": np.zeros(2), "y0": np.array([-1e-4, 1.0])},  # row 1 above H
        {"q": np.array([1.0, np.nan]), "p": np.zeros(2)},
    ],
)
def test_simulate_batch_bad_input_raises_value_error(kwargs: dict[str, Any]) -> None:
    kw = dict(kwargs)
    with pytest.raises(ValueError):
        skimmer.simulate_batch(kw.pop("q"), kw.pop("p"), 5, **kw)


# ---------------------------------------------------------------------------------------------
# regressions of gaps found while writing this file (fixed in the source)


@pytest.mark.parametrize("n", [-1, 2.5])
def test_simulate_batch_validates_n_wingbeats_like_simulate(n: Any) -> None:
    with pytest.raises(ValueError):
        skimmer.simulate(1.0, 0.5, n)
    with pytest.raises(ValueError):
        skimmer.simulate_batch(np.ones(2), np.zeros(2), n)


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
