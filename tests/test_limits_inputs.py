"""Inputs that used to hang, abort or panic: bad sizes and values, allocations past the memory
there is, impossible states, start ranges at the edge of what is accepted, and action arrays or
states the SB3 VecEnv must refuse. Each now fails fast with a clear exception (or works). The
other limits: tests/test_limits_threads.py, tests/test_limits_ctrl_c.py, tests/test_limits_ffi.py;
the Rust side is ``tests/hardening.rs``."""

from __future__ import annotations

import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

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
