"""``skimmer.simulate_batch``: each row equals ``skimmer.simulate`` of that row, bit for bit,
whatever the thread count; bad input raises ``ValueError``."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import skimmer
from vector_helpers import assert_bits  # pytest puts tests/ on sys.path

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
# regressions of gaps found while writing the batched-env tests (fixed in the source)


@pytest.mark.parametrize("n", [-1, 2.5])
def test_simulate_batch_validates_n_wingbeats_like_simulate(n: Any) -> None:
    with pytest.raises(ValueError):
        skimmer.simulate(1.0, 0.5, n)
    with pytest.raises(ValueError):
        skimmer.simulate_batch(np.ones(2), np.zeros(2), n)
