"""Regression tests of the hardening issue's findings for the Python layer (python/skimmer/env.py,
vector.py, sb3.py), parts 4 and 5 and issue 23.11: numpy config values, bytes-like states, the
render gauges, batch sizes and thread counts, masked arrays, config files read to a bound, and a
registered id's fixed task."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import gymnasium
import numpy as np
import pytest

import skimmer
from hardening_helpers import actions, same  # pytest puts tests/ on sys.path
from skimmer.render import render_side_view, state_of
from skimmer.vector import SkimmerVectorEnv

TAKEOFF = "skimmer/Takeoff-v1"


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
