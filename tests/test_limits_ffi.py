"""Issue 24.4: no panic crosses the FFI. Every public entry point of ``skimmer._core``, given
hostile values for each argument, works or raises an ``Exception``: nothing the core raises is a
``BaseException`` outside ``Exception`` (``KeyboardInterrupt`` on Ctrl-C aside). The Rust side is
``tests/hardening.rs``."""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np
import pytest

# --- Issue 24.4: no panic crosses the FFI, whatever an entry point is given -----------------------
_HOSTILE: list[Any] = [
    None,
    True,
    -1,
    2**64,
    2**200,
    float("nan"),
    float("inf"),
    -1e308,
    "x",
    b"\xff" * 7,
    b"SKS3" + b"\x00" * 200,
    [],
    [[1.0]],
    {"horizon": 2**70},
    {"mass": [[]], 1: 2},
    {"a.b.c": object()},
    object(),
    np.array([np.nan, np.inf]),
    np.zeros((2, 2, 2)),
    np.array(["a", "b"]),
    np.ma.masked_array([0.1, 0.2], [True, False]),
    np.float32(np.nan),
]


def _entry_points() -> dict[str, tuple[Callable[..., Any], dict[str, Any]]]:
    """Every public entry point of ``skimmer._core`` with a call that works: a factory of the
    object it is called on (a fresh one for each call) and valid arguments by name."""
    from skimmer import _core

    def env() -> Any:
        e = _core.Env("takeoff")
        e.reset(1)
        return e

    def batch() -> Any:
        b = _core.BatchEnv("takeoff", 2, None, None, 1)
        b.reset(1)
        return b

    state, states = env().get_state(), batch().get_state()
    a2 = np.array([0.2, -0.1], np.float32)
    q = np.array([1.0, 2.0])

    def on(make: Callable[[], Any], name: str) -> Callable[..., Any]:
        return lambda *a, **k: getattr(make(), name)(*a, **k)

    def getter(make: Callable[[], Any], name: str) -> Callable[..., Any]:
        return lambda: getattr(make(), name)

    toml_text = _core.builtin_config("takeoff")
    return {
        "Env": (_core.Env, {"task": "takeoff", "overrides": {"horizon": 5}, "config_path": None}),
        "Env.reset": (on(env, "reset"), {"seed": 2, "y": None, "ydot": 0.0, "xdot": 0.0, "x": 0.0}),
        "Env.step": (on(env, "step"), {"action": a2}),
        "Env.action_to_qp": (on(env, "action_to_qp"), {"action": a2}),
        "Env.state": (on(env, "state"), {}),
        "Env.get_state": (on(env, "get_state"), {}),
        "Env.set_state": (on(env, "set_state"), {"state": state}),
        "Env.__reduce__": (on(env, "__reduce__"), {}),
        "Env._restore": (_core.Env._restore, {"config": toml_text, "state": state}),
        "Env.action_map": (getter(env, "action_map"), {}),
        "Env.config": (getter(env, "config"), {}),
        "Env.constants": (getter(env, "constants"), {}),
        "BatchEnv": (
            _core.BatchEnv,
            {
                "task": "skim",
                "n_envs": 2,
                "overrides": None,
                "config_path": None,
                "threads": 1,
                "autoreset": "same_step",
            },
        ),
        "BatchEnv.reset": (
            on(batch, "reset"),
            {"seed": 2, "y": None, "ydot": np.zeros(2), "xdot": np.zeros(2), "x": None},
        ),
        "BatchEnv.step": (on(batch, "step"), {"actions": np.zeros((2, 2))}),
        "BatchEnv.state": (on(batch, "state"), {"i": 1}),
        "BatchEnv.get_state": (on(batch, "get_state"), {}),
        "BatchEnv.set_state": (on(batch, "set_state"), {"states": states}),
        "BatchEnv.last_step": (on(batch, "last_step"), {}),
        "BatchEnv.__reduce__": (on(batch, "__reduce__"), {}),
        "BatchEnv._restore": (
            _core.BatchEnv._restore,
            {"config": toml_text, "n_envs": 2, "threads": 1, "autoreset": "next_step", "states": states},
        ),
        **{
            f"BatchEnv.{g}": (getter(batch, g), {})
            for g in ("action_map", "config", "constants", "num_envs", "steps", "threads")
        },
        "ActionMap": (_core.ActionMap, {"task": "skim", "overrides": {"q_max": 3.0}, "config_path": None}),
        "ActionMap.to_qp": (on(lambda: _core.ActionMap("takeoff"), "to_qp"), {"actions": np.zeros((3, 2))}),
        "ActionMap.to_action": (on(lambda: _core.ActionMap("takeoff"), "to_action"), {"q": q, "p": q / 4}),
        "ActionMap.limits": (getter(lambda: _core.ActionMap("takeoff"), "limits"), {}),
        "simulate": (
            _core.simulate,
            {
                "q": np.array([1.5]),
                "p": np.array([0.5]),
                "n_wingbeats": 2,
                "args": {"rtol": 1e-6},
                "params": {"mass": 2e-6},
                "y0": None,
                "ydot0": 0.0,
                "xdot0": 0.0,
                "x0": 0.0,
                "dense": True,
                "dense_per_beat": 4,
            },
        ),
        "simulate_batch": (
            _core.simulate_batch,
            {
                "q": q[:, None],
                "p": q[:, None] / 4,
                "n_wingbeats": 2,
                "y0": np.full(2, np.nan),
                "ydot0": np.zeros(2),
                "xdot0": np.zeros(2),
                "threads": 1,
                "args": None,
                "params": None,
                "row_f": np.array([116.0, 100.0]),
                "row_r": None,
                "row_phi": None,
            },
        ),
        "lyapunov": (
            _core.lyapunov,
            {
                "q": q,
                "p": 0.5,
                "transient": 2,
                "beats": 2,
                "d0": 1e-6,
                "threads": 1,
                "args": None,
                "params": None,
                "y0": None,
            },
        ),
        "constants": (_core.constants, {"params": {"sigma": 0.05}}),
        "defaults": (_core.defaults, {}),
        "tasks": (_core.tasks, {}),
        "builtin_config": (_core.builtin_config, {"task": "skim"}),
        "drag_forces": (_core.drag_forces, {"xdot": np.array([0.1, -0.3]), "params": None}),
        "state_with_stream": (_core.state_with_stream, {"state": state, "stream": 7}),
    }


def _public_entry_points() -> set[str]:
    """The callables and properties of ``skimmer._core`` (but ``_debug_panic``, which panics on
    purpose, and ``_at_exit``, which marks the interpreter's exit)."""
    from skimmer import _core

    names = set()
    for n in dir(_core):
        o = getattr(_core, n)
        if n.startswith("__") or n in ("_debug_panic", "_at_exit") or not callable(o):
            continue
        names.add(n)
        if isinstance(o, type):
            names |= {f"{n}.{m}" for m in vars(o) if not m.startswith("__") or m == "__reduce__"}
    return names


def test_no_entry_point_lets_a_panic_cross_the_ffi() -> None:
    """Issue 24.4: "no panic crosses the FFI" was tested with one call (``_debug_panic``). Every
    public entry point of ``skimmer._core``, each argument in turn replaced by each of a list of
    hostile values (None, bools, huge and negative integers, NaN and inf, strings, bad bytes,
    nested and empty lists, bad dicts, odd arrays, masked arrays), either works or raises an
    ``Exception``: never pyo3's ``PanicException``, a ``BaseException`` that ``except Exception``
    lets through."""
    calls = _entry_points()
    assert set(calls) == _public_entry_points(), "an entry point has no hostile-input check"
    tried = 0
    t0 = time.perf_counter()
    for name, (fn, args) in calls.items():
        fn(**args)  # the valid call works
        for key in args:
            for bad in _HOSTILE:
                tried += 1
                try:
                    fn(**{**args, key: bad})
                except Exception:
                    pass
                except BaseException as e:  # a panic (PanicException), or anything else
                    pytest.fail(f"{name}({key}={bad!r}) raised {type(e).__module__}.{type(e).__name__}: {e}")
    assert tried > 1000 and time.perf_counter() - t0 < 120
