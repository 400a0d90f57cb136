"""Ctrl-C (SIGINT) during a long call: a ``KeyboardInterrupt`` promptly, also in a process
started with SIGINT ignored; an interrupted batch step changes no env; an interrupt as an SB3
step returns keeps the episode statistics right. The Rust side is ``tests/hardening.rs``."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Optional

import numpy as np
import pytest

import skimmer

TAKEOFF = "skimmer/Takeoff-v1"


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
