"""Inputs that used to hang, abort or panic: each now fails fast with a clear exception (or
works), and nothing the core raises is a ``BaseException`` outside ``Exception``
(``KeyboardInterrupt`` on Ctrl-C aside). The Rust side is ``tests/hardening.rs``."""

from __future__ import annotations

import copy
import multiprocessing as mp
import os
import pickle
import struct
import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Callable, Optional

import gymnasium as gym
import numpy as np
import pytest

import skimmer

TAKEOFF = "skimmer/Takeoff-v1"


def fails_fast(call: Callable[[], Any], exc: type[BaseException], match: str, seconds: float = 2.0) -> None:
    t0 = time.perf_counter()
    with pytest.raises(exc, match=match):
        call()
    assert time.perf_counter() - t0 < seconds


@pytest.mark.parametrize(
    "call, exc, match",
    [
        (lambda: skimmer.simulate(1.0, 0.0, 1, phi=3e16), ValueError, "phi"),
        (lambda: skimmer.simulate_batch(np.array([1.0, 2.0]), 0.0, 1, phi=np.array([0.0, 3e16])), ValueError, "phi"),
        (lambda: skimmer.lyapunov([1.0], phi=3e16, transient=1, beats=1), ValueError, "phi"),
        (lambda: skimmer.lyapunov([np.nan]), ValueError, "q"),
        (lambda: skimmer.simulate(1.5, 1.0, 10**9), MemoryError, "GB"),
        (lambda: skimmer.simulate(1.0, 0.0, 10, dense=True, dense_per_beat=2**32 - 1), MemoryError, "GB"),
        (lambda: skimmer.simulate_batch(np.ones(1000), 1.0, 10**7), MemoryError, "GB"),
        (lambda: skimmer.simulate_batch(np.ones(10**7), 1.0, 10), MemoryError, "6.2 GB"),
        (lambda: skimmer.make_vec(TAKEOFF, 2**62), ValueError, "n_envs"),
        (lambda: skimmer.make_vec(TAKEOFF, 10**7), ValueError, "n_envs"),
        (lambda: skimmer.make_vec(TAKEOFF, 2, threads=10**6), ValueError, "threads"),
        (lambda: skimmer.simulate(1.0, 0.0, 1, legs=4.9), ValueError, "n_legs"),
        (lambda: skimmer.simulate(1.0, 0.0, 1, dense=True, dense_per_beat=1.5), ValueError, "dense_per_beat"),
        (lambda: gym.make(TAKEOFF, p_max=1e155), ValueError, "p_max"),
        (lambda: gym.make("skimmer/Skim-v1", c_min=5e-324), ValueError, "c_min"),
        (lambda: gym.make(TAKEOFF, start_y=[0.0, 5.0], horizon=3), ValueError, "start_y"),
        (lambda: gym.make("skimmer/Skim-v1").reset(seed=0, options={"x": 1e16}), ValueError, "x"),
        # Issue 24.4: the work bound (2 trajectories of transient + beats per q), as MemoryError.
        (lambda: skimmer.lyapunov([1.5], transient=0, beats=10**9 + 1), MemoryError, "2e9"),
    ],
)
def test_bad_sizes_and_values_fail_fast_with_a_clear_error(call: Callable[[], Any], exc: type, match: str) -> None:
    fails_fast(call, exc, match)


# simulate_batch under an address-space limit: room for the call's numpy arrays (about 0.8 GB
# for 2e7 rows), not for a row table of 2e7 rows (about 2.5 GB) or the output.
_UNDER_AS_LIMIT = """
import resource, sys
import numpy as np
import skimmer
vm = int(open("/proc/self/status").read().split("VmSize:")[1].split()[0]) * 1024
resource.setrlimit(resource.RLIMIT_AS, (vm + 1_200_000_000, resource.RLIM_INFINITY))
try:
    skimmer.simulate_batch(np.ones(2 * 10**7), 1.0, int(sys.argv[1]), threads=1)
except MemoryError as e:
    print(e)
"""


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc")
@pytest.mark.parametrize("n, match", [(10, "GB"), (1, "rows")])
def test_simulate_batch_checks_its_size_before_building_rows(n: int, match: str) -> None:
    """Issue 23.4: the size check ran after the rows were built, so 1e7 rows took seconds and
    gigabytes before the ``MemoryError``, and 2e7 rows under an address-space limit aborted the
    process. Now the estimate is checked first (n = 10: 12 GB of output, refused at once), and the
    row table is allocated fallibly (n = 1: the output would fit, the rows do not)."""
    r = subprocess.run([sys.executable, "-c", _UNDER_AS_LIMIT, str(n)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert match in r.stdout


# Under an address-space limit of 300 MB above what the interpreter holds: calls whose size
# estimate passes (simulate: 1.1 GB of output for 2e7 wingbeats, under the 4 GB bound; 2**20 envs:
# 3 GB, under the n_envs bound) but whose memory is not there.
_ALLOCATION_UNDER_AS_LIMIT = """
import resource, sys
import skimmer
vm = int(open("/proc/self/status").read().split("VmSize:")[1].split()[0]) * 1024
resource.setrlimit(resource.RLIMIT_AS, (vm + 300_000_000, resource.RLIM_INFINITY))
try:
    if sys.argv[1] == "simulate":
        skimmer.simulate(1.5, 1.0, 2 * 10**7)
    else:
        skimmer.make_vec("skimmer/Takeoff-v1", 2**20, threads=1)
except (MemoryError, ValueError) as e:
    print(type(e).__name__, e)
"""


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc")
@pytest.mark.parametrize(
    "call, match",
    [("simulate", "MemoryError too large: cannot allocate"), ("make_vec", "cannot allocate the envs for 1048576 envs")],
)
def test_allocation_is_fallible_within_the_size_bounds(call: str, match: str) -> None:
    """Issue 24.4: "allocation is fallible" had a test for simulate_batch's row table only. A call
    within the size bounds whose memory is not there (an address-space limit) raises, naming the
    allocation, instead of aborting the process."""
    r = subprocess.run(
        [sys.executable, "-c", _ALLOCATION_UNDER_AS_LIMIT, call], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert match in r.stdout, r.stdout


def test_empty_batches_and_schedules_are_fine() -> None:
    r = skimmer.simulate_batch(np.zeros(0), 1.0, 3)
    assert r["y"].shape == (0, 4) and r["takeoff_times"] == []
    assert skimmer.simulate(1.0, 0.0, 0)["t"].tolist() == [0.0]


def _state_with(env: Any, offset: int, fmt: str, value: Any) -> bytes:
    b = bytearray(env.unwrapped.get_state())
    struct.pack_into(fmt, b, offset, value)
    return bytes(b)


# Byte offsets of the state layout (src/env/snapshot.rs): magic 4, fingerprint 8, t 8, u 5x8, h 8,
# the half-strokes' steps 2x8, mode 1, fast 1, beat 8, phase 1, last break 8, last re-attachment 8, ...
X_AT = 12 + 8
T_AT, Y_AT, H_STRETCH_AT, MODE_AT, BEAT_AT, LAST_BREAK_AT = (
    12,
    12 + 8 + 16,
    12 + 8 + 40 + 8,
    12 + 8 + 40 + 8 + 16,
    12 + 8 + 40 + 8 + 16 + 2,
    12 + 8 + 40 + 8 + 16 + 2 + 8 + 1,
)


@pytest.mark.parametrize(
    "offset, fmt, value, match",
    [
        (T_AT, "<d", 1e17, "t = "),
        (Y_AT, "<d", 50 * 259.6e-6, "branch"),
        (H_STRETCH_AT + 8, "<d", -1e-4, "half-stroke step"),
        (H_STRETCH_AT, "<d", float("nan"), "non-finite"),
        (MODE_AT, "<B", 5, "sliding"),  # Sliding(Zero) away from y = 0
        (BEAT_AT, "<Q", 2**64 - 1, "beat"),
        (LAST_BREAK_AT, "<d", float("inf"), "last break"),
        (X_AT, "<d", 1.7e308, "x = .*can reach"),
        (X_AT + 8 * 3, "<d", 1e300, "ydot = .*can reach"),
        (X_AT + 8 * 3, "<d", -1e300, "ydot = .*can reach"),
        (X_AT + 8 * 4, "<d", 1e308, "work = .*can reach"),
    ],
)
def test_impossible_states_are_refused_and_change_nothing(offset: int, fmt: str, value: Any, match: str) -> None:
    env = gym.make(TAKEOFF)
    env.reset(seed=4)
    for _ in range(3):
        env.step(np.array([0.3, 0.0], np.float32))
    before = env.unwrapped.get_state()
    bad = _state_with(env, offset, fmt, value)
    with pytest.raises(ValueError, match=match):
        env.unwrapped.set_state(bad)
    assert env.unwrapped.get_state() == before
    env.step(np.array([0.3, 0.0], np.float32))  # still usable


def test_a_delayed_level_refuses_a_last_observation_that_is_no_measurement() -> None:
    """Issue 23.8: the last observation (the state's last 16 bytes) is what a delayed level hands
    out next; [99, -99, 55, 0.5] used to be accepted and handed out."""
    env = gym.make("skimmer/Takeoff-Delayed-v1")
    env.reset(seed=4)
    env.step(np.array([0.3, 0.0], np.float32))
    before = env.unwrapped.get_state()
    for obs, match in [([99, -99, 55, 0.5], "contact flag"), ([99, -99, 55, 1.0], "not a measurement")]:
        bad = bytearray(before)
        struct.pack_into("<4f", bad, len(bad) - 16, *obs)
        with pytest.raises(ValueError, match=match):
            env.unwrapped.set_state(bytes(bad))
        assert env.unwrapped.get_state() == before
    env.unwrapped.set_state(before)
    env.step(np.array([0.3, 0.0], np.float32))


def test_a_state_restores_only_into_an_env_of_the_same_config() -> None:
    slow = gym.make(TAKEOFF, frequency=50.0)
    slow.reset(seed=1)
    slow.step(np.zeros(2, np.float32))
    env = gym.make(TAKEOFF)
    env.reset(seed=1)
    with pytest.raises(ValueError, match="config"):
        env.unwrapped.set_state(slow.unwrapped.get_state())
    vec = skimmer.make_vec(TAKEOFF, 2, seed=0)
    vec.reset()
    other = skimmer.make_vec(TAKEOFF, 2, seed=0, horizon=10)
    other.reset()
    before = vec.get_state()
    with pytest.raises(ValueError, match="state 0"):
        vec.set_state(other.get_state())
    assert vec.get_state() == before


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


# Each long call runs in a fresh process that sends itself Ctrl-C (SIGINT) a moment after the call
# starts. A process started with SIGINT ignored (a shell's background job, many CI runners) passes
# that on to its children, and Python then installs no KeyboardInterrupt handler: the child puts
# Python's own back first. Should the interrupt still not come through, the child is cut off by
# faulthandler's watchdog (a C thread: it needs no GIL and no check_signals) instead of running a
# call meant to outlast the test by far to its end.
_CTRL_C_CHILD = """
import faulthandler, os, signal, sys, threading, time
signal.signal(signal.SIGINT, signal.default_int_handler)
import numpy as np
import skimmer
# compiled, not eval(str): an eval'd string's KeyboardInterrupt, caught or not, makes Python end
# the process by SIGINT
call = compile(sys.argv[1], "<call>", "eval")
faulthandler.dump_traceback_later({limit}, exit=True)
ctrl_c = threading.Timer({after}, os.kill, (os.getpid(), signal.SIGINT))
ctrl_c.daemon = True
ctrl_c.start()
t0 = time.perf_counter()
try:
    eval(call)
except KeyboardInterrupt:
    took = time.perf_counter() - t0
else:
    sys.exit("the call ended before Ctrl-C came")
faulthandler.cancel_dump_traceback_later()
assert skimmer.simulate(1.0, 0.0, 2)["t"].size == 3  # the core is still usable
print(took)
"""
CTRL_C_CALLS = {
    "simulate": "skimmer.simulate(1.5, 1.0, 10**6)",
    "simulate_batch": "skimmer.simulate_batch(np.full(64, 1.5), 1.0, 10**5, threads=2)",
    "lyapunov": "skimmer.lyapunov(np.full(16, 1.5), transient=10**5, beats=10**5)",
}
PROMPT = 2.0  # seconds from the start of the call to its KeyboardInterrupt


@pytest.mark.parametrize("call", CTRL_C_CALLS.values(), ids=CTRL_C_CALLS.keys())
def test_ctrl_c_interrupts_a_long_call_promptly(call: str) -> None:
    code = _CTRL_C_CHILD.format(after=0.3, limit=2 * PROMPT)
    # the timeout only backs up the child's watchdog (a child stuck before it is set, say)
    r = subprocess.run([sys.executable, "-c", code, call], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, f"{call}: {r.stderr}"
    assert float(r.stdout) < PROMPT


def _started_with_sigint_ignored(*args: str) -> list[str]:
    """``python *args`` started as a shell starts a background job: SIGINT ignored (kept across exec)."""
    code = (
        "import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_IGN); "
        "os.execv(sys.executable, [sys.executable, *sys.argv[1:]])"
    )
    return [sys.executable, "-c", code, *args]


def test_the_ctrl_c_tests_pass_in_a_process_started_with_sigint_ignored(tmp_path: Path) -> None:
    """Issue 20: started from a background job, the Ctrl-C tests failed and then ran their long
    calls to the end; they set up the handler they need themselves."""
    probe = "import signal; print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN)"
    assert subprocess.run(
        _started_with_sigint_ignored("-c", probe), capture_output=True, text=True, check=True
    ).stdout.split() == ["True"]  # the set-up is what it says
    test = f"{__file__}::{test_ctrl_c_interrupts_a_long_call_promptly.__name__}"
    report = tmp_path / "report.xml"
    r = subprocess.run(
        _started_with_sigint_ignored("-m", "pytest", test, "-p", "no:cacheprovider", f"--junit-xml={report}"),
        cwd=Path(__file__).resolve().parents[1],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    suite = ET.parse(report).getroot().find("testsuite")
    assert suite is not None and (suite.get("tests"), suite.get("skipped")) == (str(len(CTRL_C_CALLS)), "0")


def _top_of_start_y(env_id: str, **kwargs: Any) -> float:
    """The largest `b` with `start_y=[0.999 b, b]` accepted, by bisection on what `gym.make` accepts."""

    def accepted(top: float) -> bool:
        try:
            gym.make(env_id, start_y=[0.999 * top, top], **kwargs).close()
        except ValueError as e:
            assert "start_y" in str(e), e
            return False
        return True

    lo, hi = 0.0, 4.0
    assert accepted(1e-9) and not accepted(hi)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if accepted(mid) else (lo, mid)
    return lo


@pytest.mark.parametrize("meniscus", ["literal", "symmetric"])
@pytest.mark.parametrize("env_id", sorted(i for i in gym.registry if i.startswith("skimmer/")))
def test_every_accepted_start_range_starts_every_episode(env_id: str, meniscus: str) -> None:
    """Issue 23.1: a start range at the edge of what the check allows starts every seeded episode,
    domain-randomized levels included (their σ and mass move the rest height), and a batch of them
    steps through its autoresets."""
    top = _top_of_start_y(env_id, meniscus=meniscus)
    kwargs = {"meniscus": meniscus, "start_y": [0.999 * top, top]}
    env = gym.make(env_id, **kwargs)
    for seed in range(300):
        env.reset(seed=seed)
    vec = skimmer.make_vec(env_id, 8, **kwargs)
    vec.reset(seed=0)
    for _ in range(30):
        vec.step(np.ones((8, 2), np.float32))
    vec.close()


def test_a_start_range_the_domain_pushes_above_h_is_refused_at_make() -> None:
    """The reproducer of issue 23.1: the nominal physics' top of start_y on a level whose σ and
    mass vary used to fail half the resets, and jam a batch for good."""
    top = _top_of_start_y(TAKEOFF, meniscus="symmetric")
    with pytest.raises(ValueError, match=r"start_y.*\[domain\].*sigma x 1\.2.*mass x 0\.8"):
        gym.make("skimmer/Takeoff-Random-v1", meniscus="symmetric", start_y=[0.999 * top, top])


_CTRL_C_BATCH_CHILD = """
import faulthandler, os, signal, threading
signal.signal(signal.SIGINT, signal.default_int_handler)
import numpy as np
import skimmer
# 1 Hz wingbeats at rtol 1e-14: each env's step takes tens of thousands of integrator steps, the
# batch's step seconds on two threads
vec = skimmer.make_vec("skimmer/Takeoff-Noisy-v1", 512, frequency=1.0, rtol=1e-14, threads=2)
vec.reset(seed=0)
before = vec.get_state()
faulthandler.dump_traceback_later(120, exit=True)
threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT)).start()
try:
    vec.step(np.ones((512, 2), np.float32))
except KeyboardInterrupt:
    pass
else:
    raise SystemExit("the step ended before Ctrl-C came")
faulthandler.cancel_dump_traceback_later()
# All or nothing: had the step run to its end before the interrupt was raised, every env would
# have moved.
print(vec.get_state() == before)
"""


def test_ctrl_c_stops_a_long_batch_step_and_changes_no_env() -> None:
    """Issue 23.5: a batch step ran to its end whatever Ctrl-C said (a slow config's step takes
    seconds); it now runs Python's signal handlers between envs and inside long wingbeats, and
    an interrupted step changes no env."""
    r = subprocess.run([sys.executable, "-c", _CTRL_C_BATCH_CHILD], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True"], r.stdout + r.stderr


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


def test_the_sb3_vecenv_refuses_a_transposed_action_array() -> None:
    """Issue 23.9: ``step_async`` reshaped any array of 2N values, so a ``(2, N)`` array paired
    env i with the wrong values; one row per env is required, as in the gymnasium vector env."""
    vec = skimmer.make_vec(TAKEOFF, 3, seed=0, backend="sb3")
    vec.reset()
    rows = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.5]], np.float32)
    for bad in (rows.T, rows.ravel(), rows.reshape(2, 3), rows[None]):
        with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
            vec.step_async(bad)
    vec.step_async(rows[:, None, :])  # (3, 1, 2): still one row per env
    vec.step_wait()
    vec.step_async(rows)
    vec.step_wait()


def test_the_sb3_vecenv_refuses_states_whose_episodes_have_ended() -> None:
    """Issue 23.9: a gymnasium vector env's state between an episode's end and its autoreset was
    accepted, after which every ``step_wait`` raised until a full reset. It is refused naming the
    env, and the VecEnv is as it was."""
    vec = skimmer.make_vec(TAKEOFF, 2, seed=0, horizon=3)
    vec.reset(seed=0)
    for _ in range(3):
        vec.step(np.zeros((2, 2), np.float32))
    ended = vec.get_state()  # both episodes truncated, autoreset pending
    sb3 = skimmer.make_vec(TAKEOFF, 2, seed=0, horizon=3, backend="sb3")
    sb3.reset()
    before = sb3.get_state()
    with pytest.raises(ValueError, match="state 0: its episode has ended"):
        sb3.set_state(ended)
    assert sb3.get_state() == before
    sb3.step_async(np.zeros((2, 2), np.float32))
    sb3.step_wait()


class _InterruptedAsItReturns:
    """A batch whose ``step`` at call ``k`` steps, then raises KeyboardInterrupt, as Ctrl-C does
    when it arrives as the step returns (the core has stepped; the return value is lost)."""

    def __init__(self, batch: Any, k: int) -> None:
        self._batch, self._k, self._calls = batch, k, 0

    def step(self, actions: Any) -> Any:
        self._calls += 1
        out = self._batch.step(actions)
        if self._calls == self._k:
            raise KeyboardInterrupt
        return out

    def __getattr__(self, name: str) -> Any:
        return getattr(self._batch, name)


def test_a_ctrl_c_as_an_sb3_step_returns_keeps_the_episode_statistics_right() -> None:
    """Issue 23.9: after Ctrl-C during a step, the episode's length and return skipped that step.
    The step is counted when the core took it: the episodes' statistics are those of a VecEnv
    that was never interrupted."""

    def episodes(interrupt_at: Optional[int]) -> list[tuple[int, float, int]]:
        vec = skimmer.make_vec(TAKEOFF, 2, seed=7, horizon=6, backend="sb3")
        if interrupt_at is not None:
            vec._batch = _InterruptedAsItReturns(vec._batch, interrupt_at)
        vec.reset()
        out = []
        for t in range(20):
            vec.step_async(np.full((2, 2), 0.3, np.float32))
            try:
                _, _, done, infos = vec.step_wait()
            except KeyboardInterrupt:
                assert t + 1 == interrupt_at
                continue
            out += [(i, infos[i]["episode"]["r"], infos[i]["episode"]["l"]) for i in range(2) if done[i]]
        return out

    plain = episodes(None)
    assert len(plain) >= 4
    for k in (1, 4, 6):
        got = episodes(k)
        # the episode that ended at the interrupted step was not reported; the others are exact
        lost = {(i, r, n) for (i, r, n) in plain} - set(got)
        assert set(got) <= set(plain) and len(lost) <= 2, (k, got, plain)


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
