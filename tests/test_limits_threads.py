"""Threads and processes around a running call: a batch inherited through ``fork``, a fork
during another thread's step, concurrent use of one env (a clean ``RuntimeError``, never pyo3's
``PanicException``), and the interpreter's exit with a daemon thread inside a call or a skimmer
call in an ``atexit`` callback. The Rust side is ``tests/hardening.rs``."""

from __future__ import annotations

import copy
import multiprocessing as mp
import os
import pickle
import subprocess
import sys
import threading
import time
from typing import Any, Callable

import gymnasium as gym
import numpy as np
import pytest

import skimmer

TAKEOFF = "skimmer/Takeoff-v1"


def _forked_child_steps(conn: Any, vec: Any) -> None:
    obs, _ = vec.reset(seed=3)
    obs, *_ = vec.step(np.zeros((vec.num_envs, 2), np.float32))
    conn.send(obs.tolist())
    conn.close()


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
@pytest.mark.parametrize("threads", [1, 2])
def test_a_batch_inherited_through_fork_works_in_the_child(threads: int) -> None:
    vec = skimmer.make_vec(TAKEOFF, 4, threads=threads)
    vec.reset(seed=3)  # the parent's pool has run
    ref, *_ = vec.step(np.zeros((4, 2), np.float32))
    parent, child = mp.get_context("fork").Pipe()
    p = mp.get_context("fork").Process(target=_forked_child_steps, args=(child, vec))
    p.start()
    assert parent.poll(30), "the forked child hung"
    got = parent.recv()
    p.join(10)
    assert p.exitcode == 0
    assert np.array_equal(np.array(got, np.float32), ref)  # the same steps as in the parent


# A thread steps `env` over and over; the main thread forks while that thread is inside a step
# (get_state() answers "busy" just before), and the child reports how the env answers there: a
# clean error naming the fork, until a reset, after which it steps as a fresh env does. Should a
# step end between the check and the fork, the child finds an ordinary env, and the parent tries
# again: each try either meets a step or says so.
_FORK_CHILD = """
import os, sys, threading
import numpy as np
import gymnasium as gym
import skimmer

kind = sys.argv[1]
def make():
    if kind == "env":
        return gym.make("skimmer/Takeoff-v1", frequency=2.0, rtol=1e-12).unwrapped  # a long step
    return skimmer.make_vec("skimmer/Takeoff-v1", 4096, threads=int(kind[-1]))
def step(env):
    n = getattr(env, "num_envs", None)
    return env.step(np.full((n, 2) if n else 2, 0.5, np.float32))[0]
def first_steps(env):
    env.reset(seed=3)
    return [step(env) for _ in range(2)]

ref = first_steps(make())
env = make()
env.reset(seed=0)
stop = threading.Event()
def loop():
    while not stop.is_set():
        step(env)
        if kind == "env" and env._core.state()["t"] > 0.5:
            env.reset()
t = threading.Thread(target=loop)
t.start()
for attempt in range(100):
    while True:
        try:
            env.get_state()
        except RuntimeError:
            break  # the other thread is inside a step
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            env.get_state()
            code = 3  # the step ended before the fork: an ordinary env
        except RuntimeError as e:
            calls = [lambda: step(env), env.get_state]
            if kind == "env":
                calls += [env._core.state, lambda: env._core.constants]
            refused = []
            for call in calls:
                try:
                    call()
                except RuntimeError as e:
                    refused.append("forked" in str(e) and "reset()" in str(e))
            got = first_steps(env)
            if refused == [True] * len(calls) and all(np.array_equal(a, b) for a, b in zip(got, ref)):
                code = 0
        finally:
            os._exit(code)  # never run the rest of the script, or the interpreter's exit, here
    _, status = os.waitpid(pid, 0)
    if os.waitstatus_to_exitcode(status) != 3:
        break
stop.set()
t.join()
print(os.waitstatus_to_exitcode(status), attempt)
"""


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
@pytest.mark.parametrize("kind", ["env", "batch-1", "batch-2"])
def test_a_fork_during_another_threads_step_leaves_a_usable_env(kind: str) -> None:
    """Issue 23.11: a fork while another thread was inside ``step`` left the child's env or batch
    "Already borrowed" for good (pyo3's borrow flag, set by a thread the child does not have).
    The child now gets a clean ``RuntimeError`` naming the fork until it resets, and the reset
    env steps exactly as a fresh one."""
    r = subprocess.run([sys.executable, "-c", _FORK_CHILD, kind], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    code, attempt = r.stdout.split()
    assert code == "0", f"the child's env misbehaved (exit {code}): {r.stderr}"


BUSY = "stepped from another thread"


def _step(env: Any) -> None:
    n = getattr(env, "num_envs", None)
    if n is not None:
        env.step(np.zeros((n, 2), np.float32))
    elif any(env.step(np.zeros(2, np.float32))[2:4]):
        env.reset()


CONCURRENT_CALLS: dict[str, Callable[[Any], Any]] = {
    "pickle": pickle.dumps,
    "deepcopy": copy.deepcopy,
    "get_state": lambda env: env.get_state(),
    "step": _step,
}


def _envs() -> dict[str, Callable[[], Any]]:
    # big batches on one thread, so that a step is long and spends it with the GIL released
    return {
        "env": lambda: gym.make(TAKEOFF).unwrapped,
        "vector": lambda: skimmer.make_vec(TAKEOFF, 2048, seed=0, threads=1),
        "sb3": lambda: skimmer.make_vec(TAKEOFF, 2048, seed=0, threads=1, backend="sb3"),
    }


def _meets_the_stepping_thread(env: Any, call: Callable[[Any], Any]) -> RuntimeError:
    """Calls ``call(env)`` while another thread steps ``env`` over and over, until the call meets
    that thread inside a step: what it raised then. Not a race with a margin: the other thread
    steps until this one has met it (each try either runs, between two steps, or meets it)."""
    stop, stepping, other = threading.Event(), threading.Event(), []

    def steps() -> None:
        try:
            while not stop.is_set():
                stepping.set()
                try:
                    _step(env)
                except RuntimeError as e:  # met this thread's call (call = step): the same answer
                    if BUSY not in str(e):
                        raise
        except BaseException as e:  # noqa: BLE001 - reported below
            other.append(e)

    t = threading.Thread(target=steps)
    t.start()
    try:
        assert stepping.wait(30)
        deadline = time.monotonic() + 120  # only ever reached if the guard never answers
        while time.monotonic() < deadline:
            try:
                call(env)
            except RuntimeError as e:
                return e
        raise AssertionError("never met the other thread inside a step")
    finally:
        stop.set()
        t.join()
        assert other == []


@pytest.mark.parametrize("call", CONCURRENT_CALLS, ids=CONCURRENT_CALLS.keys())
@pytest.mark.parametrize("kind", ["env", "vector", "sb3"])
def test_concurrent_use_is_a_clean_runtime_error(kind: str, call: str) -> None:
    """Issue 23.3: pickling or deep-copying an env (or batch) while another thread steps it raised
    pyo3's ``PanicException`` (a ``BaseException``: "Already mutably borrowed"), other calls a
    bare "Already borrowed". Now every call meets one ``RuntimeError`` naming the problem, and the
    env stays usable."""
    env = _envs()[kind]()
    env.reset(seed=1) if kind != "sb3" else env.reset()
    e = _meets_the_stepping_thread(env, CONCURRENT_CALLS[call])
    assert type(e) is RuntimeError and BUSY in str(e), repr(e)
    _step(env)  # still usable, and still pickles
    pickle.loads(pickle.dumps(env))


def test_sb3_set_options_while_another_thread_steps_is_a_clean_runtime_error() -> None:
    """Issue 23.3: ``set_options`` deep-copies its batch for a dry run, and met the same panic."""
    vec = skimmer.make_vec(TAKEOFF, 2048, seed=0, threads=1, backend="sb3")
    vec.reset()
    e = _meets_the_stepping_thread(vec, lambda v: v.set_options({"xdot": 0.01}))
    assert type(e) is RuntimeError and BUSY in str(e), repr(e)
    vec.set_options({"xdot": 0.01})  # works once the other thread is done


_EXIT_CHILD = """
import sys, threading, time
import numpy as np
import gymnasium as gym
import skimmer

def loop(kind):
    if kind == "simulate":
        while True:
            skimmer.simulate(1.5, 1.0, 10**6)
    if kind == "simulate_batch":
        while True:
            skimmer.simulate_batch(np.full(64, 1.5), 1.0, 10**4, threads=2)
    if kind == "lyapunov":
        while True:
            skimmer.lyapunov(np.full(16, 1.5), transient=10**4, beats=10**4)
    if kind == "env":
        env = gym.make("skimmer/Skim-v1")
        env.reset(seed=0)
        while True:
            _, _, term, trunc, _ = env.step(np.ones(2, np.float32))
            if term or trunc:
                env.reset()
    if kind == "batch":
        vec = skimmer.make_vec("skimmer/Skim-v1", 64, threads=2)
        vec.reset(seed=0)
        while True:
            vec.step(np.ones((64, 2), np.float32))

threading.Thread(target=loop, args=(sys.argv[1],), daemon=True).start()
time.sleep(0.3)
print("exiting")
"""


@pytest.mark.parametrize("kind", ["simulate", "simulate_batch", "lyapunov", "env", "batch"])
def test_exit_with_a_daemon_thread_inside_a_call_is_clean(kind: str) -> None:
    """Issue 23.2: the interpreter ends a daemon thread that re-takes the GIL during finalization
    with a forced unwind, which aborted the process (SIGABRT, "FATAL: exception not rethrown")
    when it ran through a skimmer call's frames. An atexit hook now makes such threads park."""
    r = subprocess.run([sys.executable, "-c", _EXIT_CHILD, kind], capture_output=True, text=True, timeout=120)
    assert (r.returncode, r.stdout.split()) == (0, ["exiting"]), r.stderr
    assert "FATAL" not in r.stderr, r.stderr


_LATE_ATEXIT_CHILD = """
import atexit
import numpy as np

def final_eval():
    import gymnasium as gym
    import skimmer
    env = gym.make("skimmer/Takeoff-v1")
    env.reset(seed=0)
    env.step(np.ones(2, np.float32))
    print("after", skimmer.simulate(1.0, 0.0, 2)["t"].size)

atexit.register(final_eval)  # before skimmer's own hook: atexit runs it after that one
import skimmer  # noqa: E402
print("exiting")
"""


def test_skimmer_calls_from_atexit_callbacks_run_after_the_exit_hook() -> None:
    """The exit hook parks threads that would re-take the GIL at exit, but not the thread that
    finalizes: an atexit callback registered before skimmer's (so run after it) still steps and
    simulates, and the process exits."""
    r = subprocess.run([sys.executable, "-c", _LATE_ATEXIT_CHILD], capture_output=True, text=True, timeout=120)
    assert (r.returncode, r.stdout.split()) == (0, ["exiting", "after", "3"]), r.stdout + r.stderr
