"""Regression tests of the hardening issue's findings for the Python layer (python/skimmer/env.py,
vector.py, sb3.py), parts 2, 3 and 6: seeds and reset options of the single env, the vector env
and the SB3 VecEnv are checked when given, SB3's semantics kept, and nothing changes on error."""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np
import pytest
from gymnasium.utils import seeding

import skimmer
from hardening_helpers import actions, rng_state, same  # pytest puts tests/ on sys.path
from skimmer.sb3 import SkimmerVecEnv
from skimmer.vector import SkimmerVectorEnv

TAKEOFF = "skimmer/Takeoff-v1"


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
