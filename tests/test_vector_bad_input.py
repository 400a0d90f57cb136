"""Bad input to the native batched envs (python/skimmer/vector.py, ``skimmer.make_vec``): bad
actions change no env, lists, ints and strided arrays are accepted, and bad constructor
arguments, config keywords and reset options are refused; reset options set start states.

The reference everywhere is the single env: env i of a native batch reset with seed s must be
``gymnasium.make(id)`` reset with seed s + i, bit for bit, under gymnasium's own auto-reset
semantics (``SyncVectorEnv`` over single envs).
"""

from __future__ import annotations

from typing import Any, Callable

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import skimmer
from vector_helpers import MODES, assert_bits, native, random_actions, states  # pytest puts tests/ on sys.path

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
