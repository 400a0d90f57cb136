"""The bifurcation diagram and its regimes (Fig 7A): stroboscopic samples vs the lift ``q``."""

from __future__ import annotations

import math
import time
from typing import Optional, TypedDict

import numpy as np
from numpy.typing import ArrayLike

from ..simulate import simulate_batch
from ._common import BoolArray, FloatArray, IntArray, elapsed, first, model_constants, n_legs, scales

REGIMES: tuple[str, ...] = ("periodic", "chaotic", "takeoff_delayed", "takeoff_instant")
"""Names of the regime codes of :func:`bifurcation` (index = code)."""
PERIODIC, CHAOTIC, TAKEOFF_DELAYED, TAKEOFF_INSTANT = 0, 1, 2, 3


class Bifurcation(TypedDict):
    legs: int
    q: FloatArray
    transient: int
    record: int
    y0: Optional[float]
    y: FloatArray
    ydot: FloatArray
    attached: BoolArray
    first_break_beats: FloatArray
    regime: IntArray
    regime_names: list[str]
    period: IntArray
    period_approx: IntArray
    resting: BoolArray
    period_max: int
    period_tol: float
    period_tol_approx: float
    period_window: int
    instant_beats: float
    rtol: float
    sim_elapsed_s: float
    elapsed_s: float


def detect_period(z: FloatArray, period_max: int = 12, tol: float = 1e-6) -> int:
    """Smallest ``p ≤ period_max`` with ``max |z[k+p] − z[k]| ≤ tol`` over all ``k`` of the
    strobe samples ``z`` (shape ``(K,)`` or ``(K, d)``, scaled); 0 when none."""
    for p in range(1, period_max + 1):
        if z.shape[0] <= p:
            break
        if float(np.max(np.abs(z[p:] - z[:-p]))) <= tol:
            return p
    return 0


def period_residuals(z: FloatArray, period_max: int = 12) -> FloatArray:
    """``max_k |z[k+p] − z[k]|`` for p = 1…``period_max`` (NaN where too few samples)."""
    return np.array(
        [float(np.max(np.abs(z[p:] - z[:-p]))) if z.shape[0] > p else math.nan for p in range(1, period_max + 1)]
    )


def robust_period(res: FloatArray, tol: float, factor: float = 3.0) -> int:
    """From :func:`period_residuals`: 0 unless some period repeats to ``tol``; else the smallest
    p whose residual is within ``factor`` of the best one (so an orbit still converging on
    period 2 is not called period 4 because its 4-step residual happens to be a little smaller)."""
    ok = np.isfinite(res)
    if not np.any(ok & (res <= tol)):
        return 0
    best = float(np.min(res[ok]))
    return int(np.flatnonzero(ok & (res <= max(factor * best, 0.0)))[0]) + 1


def bifurcation(
    q_values: Optional[ArrayLike] = None,
    *,
    n_q: int = 400,
    q_range: tuple[float, float] = (0.5, 7.0),
    transient: int = 200,
    record: int = 300,
    legs: Optional[int] = None,
    y0: Optional[float] = None,
    rtol: float = 1e-10,
    period_max: int = 12,
    period_tol: float = 1e-6,
    period_tol_approx: float = 1e-2,
    period_window: int = 120,
    instant_beats: float = 2.0,
    threads: Optional[int] = None,
) -> Bifurcation:
    """Stroboscopic ``(y/H, ẏ/2πfH)`` at the start of each wingbeat after ``transient``
    wingbeats, over ``record`` wingbeats, for each ``q`` (from rest, at the core's default legs,
    frequency, stroke ratio and phase, ``legs=None``), and each ``q`` classified (``regime``
    codes, names in ``REGIMES``):

    - ``takeoff_instant``: the meniscus breaks within the first ``instant_beats`` wingbeats;
    - ``takeoff_delayed``: it breaks later, within the ``transient + record`` wingbeats;
    - ``periodic`` (``period`` = 1…``period_max``): the last ``period_window`` strobes repeat
      with that period to ``period_tol`` in both scaled coordinates (``resting``: period 1 at
      rest on ``y = −H``);
    - ``chaotic``: attached throughout and no period found (aperiodic; the Lyapunov exponent
      tells chaotic from quasi-periodic, see :func:`skimmer.analysis.lyapunov_scan`).

    ``period_approx`` repeats the period test at ``period_tol_approx`` (1 % of H by default):
    weakly damped orbits that have not converged after the transient. Strobes after the first
    break are NaN."""
    t0 = time.perf_counter()
    q = np.linspace(q_range[0], q_range[1], n_q) if q_values is None else np.asarray(q_values, dtype=np.float64)
    h, ys, period = scales(legs)
    n = transient + record
    ts = time.perf_counter()
    out = simulate_batch(q, 0.0, n, y0=None if y0 is None else float(y0), rtol=rtol, threads=threads, legs=legs)
    sim_elapsed = elapsed(ts)
    y = np.asarray(out["y"])[:, transient:] / h
    yd = np.asarray(out["ydot"])[:, transient:] / ys
    att = np.asarray(out["attached"])[:, transient:]
    fb = np.array([first(tt) / period for tt in out["takeoff_times"]])
    # strobes at or after the first break are not interfacial flight
    tk = np.arange(transient, n + 1)[None, :]
    after = np.isfinite(fb)[:, None] & (tk >= np.where(np.isfinite(fb), fb, np.inf)[:, None])
    y = np.where(after, np.nan, y)
    yd = np.where(after, np.nan, yd)
    regime = np.zeros(q.size, dtype=np.int64)
    per = np.zeros(q.size, dtype=np.int64)
    per_a = np.zeros(q.size, dtype=np.int64)
    resting = np.zeros(q.size, dtype=bool)
    for i in range(q.size):
        if np.isfinite(fb[i]):
            regime[i] = TAKEOFF_INSTANT if fb[i] < instant_beats else TAKEOFF_DELAYED
            continue
        z = np.stack([y[i, -period_window:], yd[i, -period_window:]], axis=1)
        per[i] = detect_period(z, period_max, period_tol)
        per_a[i] = per[i] or detect_period(z, period_max, period_tol_approx)
        regime[i] = PERIODIC if per[i] else CHAOTIC
        resting[i] = per[i] == 1 and abs(z[-1, 0] + 1.0) < 1e-9 and z[-1, 1] == 0.0
    return Bifurcation(
        legs=n_legs(legs),
        q=q,
        transient=transient,
        record=record,
        y0=y0,
        y=y,
        ydot=yd,
        attached=att,
        first_break_beats=fb,
        regime=regime,
        regime_names=list(REGIMES),
        period=per,
        period_approx=per_a,
        resting=resting,
        period_max=period_max,
        period_tol=period_tol,
        period_tol_approx=period_tol_approx,
        period_window=period_window,
        instant_beats=instant_beats,
        rtol=rtol,
        sim_elapsed_s=sim_elapsed,
        elapsed_s=elapsed(t0),
    )


class RegimeSummary(TypedDict):
    q_periodic_max: float
    q_first_chaotic: float
    q_first_takeoff: float
    q_instant_min: float
    counts: dict[str, int]
    periods: dict[str, int]
    period3_q: list[float]
    periodic_q_above_first_chaotic: list[float]
    confined_q_above_first_takeoff: list[float]
    confined_periodic_q_above_first_takeoff: list[float]
    confined_approx_periodic_above_first_takeoff: dict[str, list[float]]
    chaotic_fraction_1p1_2p8: float
    takeoff_fraction_2p8_qstatic: float


def regime_summary(b: Bifurcation) -> RegimeSummary:
    """The regime boundaries of a bifurcation scan (q sorted ascending)."""
    q, reg, per = b["q"], b["regime"], b["period"]
    nonper = np.flatnonzero(reg != PERIODIC)
    if nonper.size:
        q_per_max = float(q[nonper[0] - 1]) if nonper[0] > 0 else math.nan
    else:
        q_per_max = float(q[-1])
    cha = np.flatnonzero(reg == CHAOTIC)
    tak = np.flatnonzero(reg >= TAKEOFF_DELAYED)
    notinst = np.flatnonzero(reg != TAKEOFF_INSTANT)
    if notinst.size:
        q_inst = float(q[notinst[-1] + 1]) if notinst[-1] + 1 < q.size else math.nan
    else:
        q_inst = float(q[0])
    q_fc = float(q[cha[0]]) if cha.size else math.nan
    q_ft = float(q[tak[0]]) if tak.size else math.nan
    above_t = q >= q_ft if tak.size else np.zeros(q.size, dtype=bool)
    confined = above_t & (reg <= CHAOTIC)
    belt = (q >= 1.1) & (q <= 2.8) & (reg <= CHAOTIC)
    band = (q >= 2.8) & (q <= model_constants(b["legs"])["q_static"])
    periodic = reg == PERIODIC
    return RegimeSummary(
        q_periodic_max=q_per_max,
        q_first_chaotic=q_fc,
        q_first_takeoff=q_ft,
        q_instant_min=q_inst,
        counts={name: int(np.sum(reg == k)) for k, name in enumerate(REGIMES)},
        periods={
            str(p): int(np.sum(periodic & (per == p)))
            for p in range(1, b["period_max"] + 1)
            if np.any(periodic & (per == p))
        },
        period3_q=[float(x) for x in q[periodic & (per == 3)]],
        periodic_q_above_first_chaotic=[float(x) for x in q[periodic & (q > q_fc)]] if cha.size else [],
        confined_q_above_first_takeoff=[float(x) for x in q[confined]],
        confined_periodic_q_above_first_takeoff=[float(x) for x in q[above_t & periodic]],
        confined_approx_periodic_above_first_takeoff={
            str(p): [float(x) for x in q[confined & (b["period_approx"] == p)]]
            for p in range(1, b["period_max"] + 1)
            if np.any(confined & (b["period_approx"] == p))
        },
        chaotic_fraction_1p1_2p8=float(np.mean(reg[belt] == CHAOTIC)) if belt.any() else math.nan,
        takeoff_fraction_2p8_qstatic=float(np.mean(reg[band] >= TAKEOFF_DELAYED)) if band.any() else math.nan,
    )
