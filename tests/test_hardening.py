"""Regression tests of the hardening issue's findings for the Python layer (python/skimmer/env.py,
vector.py, sb3.py): exact replay across resets and through gymnasium's wrappers, seed and option
validation with nothing changed on error, numpy config values, bytes-like states, the render
gauges."""

from __future__ import annotations

import copy
import math
import pickle
import warnings
from pathlib import Path
from typing import Any, Callable, Optional

import gymnasium
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from numpy.typing import NDArray

import skimmer
from skimmer import env as skenv
from skimmer.render import render_side_view, state_of
from skimmer.sb3 import SkimmerVecEnv
from skimmer.vector import SkimmerVectorEnv

IDS = ["skimmer/Takeoff-v1", "skimmer/Skim-v1"]
TAKEOFF = "skimmer/Takeoff-v1"


def actions(steps: int, n: Optional[int] = None, seed: int = 0) -> NDArray[np.float32]:
    shape = (steps, 2) if n is None else (steps, n, 2)
    return np.random.default_rng(seed).uniform(-1.0, 1.0, shape).astype(np.float32)


def same(a: Any, b: Any) -> bool:
    """Bit-identical results: arrays by dtype, shape and bytes; tuples, lists and dicts item by
    item (NaN == NaN); everything else by == and type."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.dtype == object or b.dtype == object:
            return a.shape == b.shape and all(same(x, y) for x, y in zip(a.ravel(), b.ravel()))
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b) and type(a) is type(b)


def rng_state(env: Any) -> Any:
    return None if env._np_random is None else (env._np_random.bit_generator.state, env._np_random_seed)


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


# ---------------------------------------------------------------------------------------------
# 2. SB3 seed() / set_options(): checked when given, SB3's semantics


@pytest.mark.parametrize(
    "seed,exc",
    [
        (-1, ValueError),
        (2**64, ValueError),
        (2**64 - 2, ValueError),
        (1.5, TypeError),
        (True, TypeError),
        ("3", TypeError),
    ],
)
def test_sb3_bad_seeds_raise_and_change_nothing(seed: Any, exc: type[Exception]) -> None:
    v, twin = SkimmerVecEnv(4, "takeoff"), SkimmerVecEnv(4, "takeoff")
    v.seed(10)
    with pytest.raises(exc) as ei:
        v.seed(seed)
    if exc is ValueError:
        assert str(seed) in str(ei.value)
    assert v._seeds == [10, 11, 12, 13]
    twin.seed(10)
    assert same(v.reset(), twin.reset())
    assert same(v.reset(), twin.reset())  # later resets work too


def test_sb3_largest_seed_and_numpy_seeds() -> None:
    v = SkimmerVecEnv(2, "takeoff")
    assert v.seed(2**64 - 2) == [2**64 - 2, 2**64 - 1]
    v.reset()
    assert v.seed(np.uint64(7)) == [7, 8]
    with pytest.raises(ValueError, match="-5"):
        SkimmerVecEnv(2, "takeoff", seed=-5)
    with pytest.raises(ValueError):
        skimmer.make_vec(TAKEOFF, 2, seed=2**64 - 1, backend="sb3")


@pytest.mark.parametrize(
    "options,match",
    [
        ({"y": math.nan}, "'y'.*finite"),
        ({"ydot": math.inf}, "'ydot'.*finite"),
        ({"z": 0.0}, "'z'"),
        ({"y": "0.0"}, "'y'"),
        ({"xdot": [0.0, 0.1]}, "'xdot'"),  # 2 values for 4 envs
        ([{"y": 0.0}], "1 per-env options for 4 envs"),  # one dict for 4 envs
        ([{"y": 0.0}, {}, {}, {"y": math.nan}], "env 3.*'y'"),
        ([{}, {"q": 1.0}, {}, {}], "env 1.*'q'"),
        ([{}, 3.0, {}, {}], "env 1"),
        ({"y": 1.0}, "start y"),  # the core's check: far above the meniscus
        ("y=0", "options"),
    ],
)
def test_sb3_bad_options_raise_and_change_nothing(options: Any, match: str) -> None:
    v, twin = SkimmerVecEnv(4, "takeoff", seed=3), SkimmerVecEnv(4, "takeoff", seed=3)
    v.set_options({"x": 2e-3})
    twin.set_options({"x": 2e-3})
    with pytest.raises(ValueError, match=match):
        v.set_options(options)
    assert same(v.reset(), twin.reset())  # the earlier options still apply, once
    assert [s["x"] for s in v.env_method("state")] == [2e-3] * 4
    assert same(v.reset(), twin.reset())
    assert [s["x"] for s in v.env_method("state")] == [0.0] * 4


def test_sb3_per_env_options_match_dummy_vec_env_semantics() -> None:
    """Env i of ``seed(s); set_options([o_0, o_1, …]); reset()`` is the single env reset with
    ``seed=s + i, options=o_i``, whatever keys each o_i has; the options apply once."""
    n = 4
    per_env: list[Optional[dict[str, float]]] = [{"y": -1e-4}, {}, {"xdot": 0.1, "x": 1e-3}, None]
    v = SkimmerVecEnv(n, "takeoff")
    v.seed(20)
    v.set_options(per_env)
    obs = v.reset()
    singles = [skimmer.SkimmerEnv("takeoff") for _ in range(n)]
    for i, (e, o) in enumerate(zip(singles, per_env)):
        o1, _ = e.reset(seed=20 + i, options=o)
        assert same(obs[i], o1), i
        assert v.env_method("state", indices=i)[0] == e._core.state()
    # unseeded: each env continues its stream, with the options of this reset
    v.set_options(per_env)
    obs = v.reset()
    for i, (e, o) in enumerate(zip(singles, per_env)):
        assert same(obs[i], e.reset(options=o)[0]), i
    # the options were used once
    obs = v.reset()
    for i, e in enumerate(singles):
        assert same(obs[i], e.reset()[0]), i
    # steps agree too
    for act in actions(3, n):
        out = v.step(act)
        for i, e in enumerate(singles):
            assert same(out[0][i], e.step(act[i])[0])


def test_sb3_dict_options_apply_to_every_env_and_none_clears() -> None:
    v = SkimmerVecEnv(3, "takeoff", seed=1)
    v.set_options({"ydot": np.float32(0.0), "x": 1})
    v.reset()
    assert all(s["ydot"] == 0.0 and s["x"] == 1.0 for s in v.env_method("state"))
    v.set_options({"x": 2e-3})
    v.set_options(None)
    v.reset()
    assert all(s["x"] == 0.0 for s in v.env_method("state"))
    v.set_options(({"x": 1e-3}, {"x": 2e-3}, {"x": 3e-3}))  # a tuple is a per-env sequence too
    v.reset()
    assert [s["x"] for s in v.env_method("state")] == [1e-3, 2e-3, 3e-3]


# ---------------------------------------------------------------------------------------------
# 3. out-of-range seeds are rejected before anything changes


@pytest.mark.parametrize("seed,exc", [(2**64, ValueError), (-1, ValueError), (1.0, TypeError), (False, TypeError)])
def test_single_env_bad_seed_changes_nothing(seed: Any, exc: type[Exception]) -> None:
    e, twin = skimmer.SkimmerEnv("takeoff"), skimmer.SkimmerEnv("takeoff")
    for x in (e, twin):
        x.reset(seed=1)
        x.step(actions(1)[0])
    before, rng = e.get_state(), rng_state(e)
    with pytest.raises(exc):
        e.reset(seed=seed)
    assert e.get_state() == before and rng_state(e) == rng and e.np_random_seed == 1
    assert same(e.reset(), twin.reset())


def test_single_env_seed_range_and_numpy_seeds() -> None:
    e = skimmer.SkimmerEnv("takeoff")
    e.reset(seed=2**64 - 1)
    assert e.np_random_seed == 2**64 - 1
    assert same(e.reset(seed=np.int64(3)), e.reset(seed=3))
    assert same(e.reset(seed=np.uint64(2**64 - 1)), e.reset(seed=2**64 - 1))


def test_single_env_failed_first_reset_draws_nothing() -> None:
    e, twin = skimmer.SkimmerEnv("takeoff"), skimmer.SkimmerEnv("takeoff")
    e.np_random, _ = seeding.np_random(5)
    twin.np_random, _ = seeding.np_random(5)
    rng = rng_state(e)
    with pytest.raises(ValueError, match="start y"):
        e.reset(options={"y": 1.0})  # rejected by the core
    assert rng_state(e) == rng
    assert same(e.reset(), twin.reset())  # still the first reset: the same seed drawn


@pytest.mark.parametrize("seed", [2**64, 2**64 - 2, -1, [2**64 - 1, 2**64, 2**64 + 1], [0, 1, 3], [0, 1]])
def test_vector_env_bad_seed_changes_nothing(seed: Any) -> None:
    v, twin = SkimmerVectorEnv(3, "takeoff"), SkimmerVectorEnv(3, "takeoff")
    for x in (v, twin):
        x.reset(seed=1)
        x.step(actions(1, 3)[0])
    before, rng = v.get_state(), rng_state(v)
    with pytest.raises(ValueError):
        v.reset(seed=seed)
    assert v.get_state() == before and rng_state(v) == rng
    assert same(v.reset(), twin.reset())


def test_vector_env_seed_checks() -> None:
    v = SkimmerVectorEnv(3, "takeoff")
    v.reset(seed=2**64 - 3)  # env 2 gets 2**64 - 1
    assert same(v.reset(seed=[4, 5, 6]), v.reset(seed=np.int64(4)))
    with pytest.raises(ValueError, match="-2"):
        SkimmerVectorEnv(3, "takeoff", seed=-2)
    with pytest.raises(ValueError):
        skimmer.make_vec(TAKEOFF, 3, seed=2**64 - 2)
    # a pending seed survives a rejected reset, and a failed core reset undoes nothing it did not do
    w, twin = SkimmerVectorEnv(3, "takeoff", seed=8), SkimmerVectorEnv(3, "takeoff", seed=8)
    with pytest.raises(ValueError):
        w.reset(seed=-1)
    with pytest.raises(ValueError):
        w.reset(options={"y": 1.0})
    assert same(w.reset(), twin.reset())


# ---------------------------------------------------------------------------------------------
# 4. numpy config values, bytes-like states


def test_numpy_config_values() -> None:
    lists = skimmer.SkimmerEnv("takeoff", start_y=[0.0, 0.1], q_max=8.0, horizon=50)
    arrays = skimmer.SkimmerEnv("takeoff", start_y=np.array([0, 0.1]), q_max=np.float32(8.0), horizon=np.int64(50))
    assert arrays.config == lists.config
    assert arrays.config["takeoff"]["start_y"] == [0.0, 0.1] and arrays.config["takeoff"]["horizon"] == 50
    assert same(arrays.reset(seed=1), lists.reset(seed=1))
    via_make = gymnasium.make(TAKEOFF, start_y=np.array([0.0, 0.1]), success_bonus=np.float64(5.0))
    assert via_make.unwrapped.config["takeoff"]["start_y"] == [0.0, 0.1]
    v = skimmer.make_vec(TAKEOFF, 2, start_y=np.array([0.0, 0.1]), start_ydot=(np.float64(-0.1), 0.1))
    assert v.config["takeoff"]["start_y"] == [0.0, 0.1] and v.config["takeoff"]["start_ydot"] == [-0.1, 0.1]
    s = skimmer.make_vec(TAKEOFF, 2, backend="sb3", start_y=np.array([0.0, 0.1]))
    assert s.get_attr("config")[0]["takeoff"]["start_y"] == [0.0, 0.1]


def test_bytes_like_states() -> None:
    a = skimmer.SkimmerEnv("takeoff")
    a.reset(seed=3)
    a.step(actions(1)[0])
    state = a.get_state()
    for like in (bytearray(state), memoryview(state), np.frombuffer(state, dtype=np.uint8)):
        b = skimmer.SkimmerEnv("takeoff")
        b.set_state(like)
        assert b.get_state() == state
    b = skimmer.SkimmerEnv("takeoff")
    before = b.get_state()
    for bad in ("state", 3, [1, 2]):
        with pytest.raises(TypeError):
            b.set_state(bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        b.set_state(bytearray(state[:-1]))
    assert b.get_state() == before
    v = SkimmerVectorEnv(2, "takeoff")
    v.reset(seed=1)
    w = SkimmerVectorEnv(2, "takeoff")
    w.set_state([bytearray(x) for x in v.get_state()])
    assert w.get_state() == v.get_state()
    w.set_state(tuple(memoryview(x) for x in v.get_state()))
    with pytest.raises(TypeError):
        w.set_state(v.get_state()[0])  # one state, not one per env


# ---------------------------------------------------------------------------------------------
# 5. render gauges use the env's action limits


def test_render_gauges_use_the_env_action_limits() -> None:
    env = gymnasium.make("skimmer/Skim-v1", render_mode="rgb_array", q_max=8.0, force_max=9.0)
    env.reset(seed=0)
    env.step(np.array([0.5, 0.5], dtype=np.float32))
    core: Any = env.unwrapped
    frame: Any = env.render()
    q, p = core._last_qp
    action = core.config["action"]
    assert action["q_max"] == 8.0
    assert np.array_equal(frame, render_side_view(state_of(core._core.state(), core.constants, q, p, action)))
    assert not np.array_equal(frame, render_side_view(state_of(core._core.state(), core.constants, q, p)))


# ---------------------------------------------------------------------------------------------
# 6. vector env reset options: checked as the single env's, nothing changed on error


@pytest.mark.parametrize(
    "options,match",
    [
        ({"y": "0.0"}, "'y'"),
        ({"y": True}, "'y'"),
        ({"y": [[0.0, 0.0, 0.0]]}, "'y'.*shape"),
        ({"y": [0.0]}, "'y'.*shape"),  # one value for 3 envs
        ({"ydot": [0.0, 0.1, 0.2, 0.3]}, "'ydot'.*shape"),
        ({"xdot": [0.0, None, 0.0]}, "'xdot'"),
        ({"x": [0.0, math.inf, 0.0]}, "'x'.*finite"),
        ({"Y": 0.0}, "'Y'"),
        ([("y", 0.0)], "dict"),
    ],
)
def test_vector_env_bad_options_change_nothing(options: Any, match: str) -> None:
    v, twin = SkimmerVectorEnv(3, "takeoff", seed=4), SkimmerVectorEnv(3, "takeoff", seed=4)
    with pytest.raises(ValueError, match=match):
        v.reset(options=options)
    assert v._np_random is None and v._pending_seed == 4  # not even the pending seed was used
    assert same(v.reset(), twin.reset())
    for x in (v, twin):
        x.step(actions(1, 3)[0])
    before, rng = v.get_state(), rng_state(v)
    with pytest.raises(ValueError, match=match):
        v.reset(seed=9, options=options)
    assert v.get_state() == before and rng_state(v) == rng
    assert same(v.reset(), twin.reset())


def test_vector_env_options_take_numbers_and_per_env_values() -> None:
    v = SkimmerVectorEnv(3, "takeoff")
    v.reset(seed=1, options={"x": np.float32(1e-3), "xdot": np.array([0, 1, 2]) * 0.05, "ydot": 0})
    assert [v.state(i)["xdot"] for i in range(3)] == [0.0, 0.05, 0.1]
    assert all(v.state(i)["x"] == float(np.float32(1e-3)) and v.state(i)["ydot"] == 0.0 for i in range(3))


@pytest.mark.parametrize("options", [{"y": "0.0"}, {"y": [0.0, 0.0]}, {"y": True}, {"x": None}, ["y"]])
def test_single_env_bad_options_raise_value_error(options: Any) -> None:
    e = skimmer.SkimmerEnv("takeoff")
    with pytest.raises(ValueError):
        e.reset(seed=0, options=options)
    assert not e._seeded and e._np_random is None


# Issue 23, item 11: the smaller ones.
@pytest.mark.parametrize("backend", ["gymnasium", "sb3"])
@pytest.mark.parametrize(
    "n, threads, exc, match",
    [
        (-1, None, ValueError, "n_envs must be positive, got -1"),
        (2, -1, ValueError, "threads must be positive, got -1"),
        (2**70, None, ValueError, "n_envs is far too large"),
        (2.7, None, TypeError, "n_envs must be an integer, got float 2.7"),
        (True, None, TypeError, "n_envs must be an integer, got bool True"),
        ("3", None, TypeError, "n_envs must be an integer, got str '3'"),
        (2, 1.5, TypeError, "threads must be an integer, got float 1.5"),
        (2, False, TypeError, "threads must be an integer, got bool False"),
        (np.float64(2.0), None, TypeError, "n_envs must be an integer"),
    ],
)
def test_bad_batch_sizes_and_thread_counts_are_refused(
    backend: str, n: Any, threads: Any, exc: type, match: str
) -> None:
    """``make_vec(-1)`` and ``threads=-1`` raised ``OverflowError``; 2.7, ``True`` and ``"3"``
    were taken as 2, 1 and 3."""
    with pytest.raises(exc, match=match):
        skimmer.make_vec(TAKEOFF, n, threads=threads, backend=backend)


def test_numpy_integer_sizes_still_work() -> None:
    vec = skimmer.make_vec(TAKEOFF, np.int64(3), threads=np.uint8(1))
    assert (vec.num_envs, vec.threads) == (3, 1) and type(vec.num_envs) is int


def _masked(a: Any) -> Any:
    return np.ma.masked_array(a, mask=np.ones(np.shape(a), bool))


def test_masked_arrays_are_refused_and_change_nothing() -> None:
    """A masked array's mask was dropped (``np.asarray``), its masked-out values used as data."""
    env = gymnasium.make(TAKEOFF).unwrapped
    env.reset(seed=0)
    before = env.get_state()
    with pytest.raises(ValueError, match="action must not be a masked array"):
        env.step(_masked([0.5, 0.0]))
    with pytest.raises(ValueError, match="'y' must not be a masked array"):
        env.reset(options={"y": _masked(0.0)})
    assert env.get_state() == before
    for backend in ("gymnasium", "sb3"):
        vec = skimmer.make_vec(TAKEOFF, 2, seed=0, backend=backend)
        vec.reset()
        states = vec.get_state()
        with pytest.raises(ValueError, match="actions must not be a masked array"):
            vec.step(_masked(np.zeros((2, 2))))
        assert vec.get_state() == states
    vec = skimmer.make_vec(TAKEOFF, 2, seed=0)
    with pytest.raises(ValueError, match="'xdot' must not be a masked array"):
        vec.reset(options={"xdot": _masked([0.0, 0.1])})


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: skimmer.simulate(_masked(np.full(3, 1.5)), 1.0, 3), "q"),
        (lambda: skimmer.simulate(1.5, _masked(np.ones(3)), 3), "p"),
        (lambda: skimmer.simulate_batch(_masked(np.full(2, 1.5)), 1.0, 3), "q"),
        (lambda: skimmer.simulate_batch(np.full(2, 1.5), _masked(np.ones(2)), 3), "p"),
        (lambda: skimmer.simulate_batch(np.full(2, 1.5), 1.0, 3, y0=_masked(np.zeros(2))), "y0"),
        (lambda: skimmer.simulate_batch(np.full(2, 1.5), 1.0, 3, ydot0=_masked(np.zeros(2))), "ydot0"),
        (lambda: skimmer.simulate_batch(np.full(2, 1.5), 1.0, 3, xdot0=_masked(np.zeros(2))), "xdot0"),
        (lambda: skimmer.simulate_batch(np.full(2, 1.5), 1.0, 3, r=_masked(np.ones(2))), "r"),
        (lambda: skimmer.simulate_batch(np.full(2, 1.5), 1.0, 3, phi=_masked(np.zeros(2))), "phi"),
        (lambda: skimmer.simulate_batch(np.full(2, 1.5), 1.0, 3, f=_masked(np.full(2, 100.0))), "f"),
        (lambda: skimmer.lyapunov(_masked(np.full(2, 1.5)), transient=1, beats=1), "q"),
    ],
)
def test_masked_arrays_are_refused_by_the_science_calls(call: Callable[[], Any], name: str) -> None:
    """Issue 23.11: ``simulate``, ``simulate_batch`` and ``lyapunov`` dropped a masked array's
    mask and used the masked-out values as data."""
    with pytest.raises(ValueError, match=f"`{name}` must not be a masked array"):
        call()


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")
@pytest.mark.parametrize("path", ["/dev/zero", "/dev/urandom", "big"])
def test_config_files_are_read_to_a_bound(path: str, tmp_path: Path) -> None:
    """``config_path="/dev/zero"`` read until memory ran out."""
    if path == "big":
        big = tmp_path / "big.toml"
        big.write_text("# padding\n" * 200_000)  # 2 MB of valid TOML
        path = str(big)
    with pytest.raises(ValueError, match="larger than 1048576 bytes"):
        gymnasium.make(TAKEOFF, config_path=path)
    with pytest.raises(ValueError, match="larger than 1048576 bytes"):
        skimmer.make_vec(TAKEOFF, 2, config_path=path)


@pytest.mark.parametrize(
    "make",
    [
        lambda: gymnasium.make(TAKEOFF, task="skim"),
        lambda: gymnasium.make("skimmer/Skim-v1", task="takeoff-noisy"),
        lambda: gymnasium.make_vec("skimmer/Skim-v1", 2, vectorization_mode="vector_entry_point", task="takeoff"),
        lambda: gymnasium.make_vec(TAKEOFF, 2, vectorization_mode="sync", task="skim"),
    ],
)
def test_a_registered_id_fixes_its_task(make: Any) -> None:
    """``gymnasium.make("skimmer/Takeoff-v1", task="skim")`` built a skim env under the take-off id."""
    with pytest.raises(ValueError, match="task: task='.*' cannot change it"):
        make()


def test_a_registered_id_still_takes_its_own_task() -> None:
    env = gymnasium.make(TAKEOFF, task="takeoff")
    assert env.spec is not None and env.spec.id == TAKEOFF and env.unwrapped.task == "takeoff"
    assert skimmer.SkimmerEnv("skim").spec is None  # a direct construction has no id to check
