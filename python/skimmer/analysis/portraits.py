"""Phase portraits, the orbits of q = 0.99, sensitivity to the start (Figs 7B, 7C) and the delay
plot (Fig 7D)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Optional, TypedDict

import numpy as np

from ..simulate import simulate, simulate_batch
from ._common import BoolArray, FloatArray, IntArray, first, frequency, n_legs, scales
from .bifurcation import detect_period, period_residuals, robust_period


class Portrait(TypedDict):
    q: float
    y0: Optional[float]
    t: FloatArray
    y: FloatArray
    ydot: FloatArray
    strobe_y: FloatArray
    strobe_ydot: FloatArray
    period: int
    broke: bool


def portrait(
    q: float,
    *,
    legs: Optional[int] = None,
    y0: Optional[float] = None,
    ydot0: float = 0.0,
    transient: int = 200,
    beats: int = 40,
    dense_per_beat: int = 128,
    rtol: float = 1e-9,
    period_tol: float = 1e-4,
) -> Portrait:
    """Dense ``(y/H, ẏ/2πfH)`` over ``beats`` wingbeats after ``transient`` (Fig 7B), with its
    strobe period (``period_tol`` looser than the bifurcation's: a weakly damped orbit
    converges slowly)."""
    h, ys, period = scales(legs)
    r = simulate(
        q,
        0.0,
        transient + beats,
        y0=y0,
        ydot0=ydot0,
        dense=True,
        dense_per_beat=dense_per_beat,
        rtol=rtol,
        legs=legs,
    )
    d = r["dense"]
    sel = d["t"] >= transient * period - 1e-12
    sy = np.asarray(r["y"])[transient:] / h
    syd = np.asarray(r["ydot"])[transient:] / ys
    broke = len(r["takeoff_times"]) > 0
    return Portrait(
        q=float(q),
        y0=y0,
        t=d["t"][sel],
        y=d["y"][sel] / h,
        ydot=d["ydot"][sel] / ys,
        strobe_y=sy,
        strobe_ydot=syd,
        period=0 if broke else detect_period(np.stack([sy, syd], axis=1), 12, period_tol),
        broke=broke,
    )


class StartScan(TypedDict):
    q: float
    y0: FloatArray
    period: IntArray
    period_robust: IntArray
    residuals: FloatArray
    broke: BoolArray
    beats: int
    window: int
    tol: float
    histogram: dict[str, int]
    histogram_robust: dict[str, int]


def start_scan(
    q: float = 0.99,
    *,
    legs: Optional[int] = None,
    y0: Optional[Sequence[float]] = None,
    beats: int = 1500,
    window: int = 200,
    tol: float = 1e-3,
    rtol: float = 1e-9,
    threads: Optional[int] = None,
) -> StartScan:
    """Which orbit each start ``y0`` (at ẏ = 0) settles on at ``q``: the strobe period of the
    last ``window`` of ``beats`` wingbeats (0: none ≤ 12 to ``tol``), raw (smallest p within
    ``tol``) and robust (:func:`robust_period`). Rest (y0 = −H) is one attractor; this finds
    the others (Fig 7B's period-4 cycle at q = 0.99)."""
    h, ys, _ = scales(legs)
    y0a = np.linspace(-1.2, 0.95, 44) * h if y0 is None else np.asarray(y0, dtype=np.float64)
    out = simulate_batch(np.full(y0a.size, q), 0.0, beats, y0=y0a, rtol=rtol, threads=threads, legs=legs)
    per = np.zeros(y0a.size, dtype=np.int64)
    rob = np.zeros(y0a.size, dtype=np.int64)
    res = np.full((y0a.size, 12), math.nan)
    broke = np.array([len(tt) > 0 for tt in out["takeoff_times"]])
    for i in range(y0a.size):
        if not broke[i]:
            z = np.stack([out["y"][i, -window:] / h, out["ydot"][i, -window:] / ys], axis=1)
            res[i] = period_residuals(z, 12)
            per[i] = detect_period(z, 12, tol)
            rob[i] = robust_period(res[i], tol)

    def hist(a: IntArray) -> dict[str, int]:
        d: dict[str, int] = {}
        for p in a[~broke]:
            d[str(int(p))] = d.get(str(int(p)), 0) + 1
        return dict(sorted(d.items(), key=lambda kv: int(kv[0])))

    return StartScan(
        q=float(q),
        y0=y0a / h,
        period=per,
        period_robust=rob,
        residuals=res,
        broke=broke,
        beats=beats,
        window=window,
        tol=tol,
        histogram=hist(per),
        histogram_robust=hist(rob),
    )


def orbit_start(ss: StartScan, period: int = 4) -> Optional[float]:
    """The first start ``y0/H`` of a scan whose robust strobe period is ``period``, else the first
    with any period; ``None`` when none settled on an orbit."""
    rob = ss["period_robust"]
    pick = [i for i in range(rob.size) if rob[i] == period] or [i for i in range(rob.size) if rob[i] > 0]
    return float(ss["y0"][pick[0]]) if pick else None


class _Pair(TypedDict):
    """Two runs at ``q`` from starts ``start_a``, ``start_b`` (``delta``·H apart in y)."""

    q: float
    legs: int
    delta: float
    t: FloatArray
    y_a: FloatArray
    y_b: FloatArray
    first_break_a: float
    first_break_b: float
    start_a: tuple[float, float]
    start_b: tuple[float, float]


class Sensitivity(_Pair):
    separation: FloatArray
    growth_rate: float


def _pair(
    q: float,
    legs: Optional[int],
    start_a: tuple[float, float],
    start_b: tuple[float, float],
    beats: int,
    dense_per_beat: int,
    rtol: float,
) -> tuple[dict[str, Any], dict[str, Any]]:
    kw: dict[str, Any] = dict(dense=True, dense_per_beat=dense_per_beat, rtol=rtol, legs=legs)
    ra = simulate(q, 0.0, beats, y0=start_a[0], ydot0=start_a[1], **kw)
    rb = simulate(q, 0.0, beats, y0=start_b[0], ydot0=start_b[1], **kw)
    return ra, rb


def _pair_record(
    q: float,
    legs: Optional[int],
    delta: float,
    starts: tuple[tuple[float, float], tuple[float, float]],
    runs: tuple[dict[str, Any], dict[str, Any]],
) -> _Pair:
    """The :class:`_Pair` of the dense runs ``runs`` (of :func:`_pair`) from ``starts``: their
    common times, ``y/H`` and first breaks."""
    (a, b), (ra, rb) = starts, runs
    h = scales(legs)[0]
    return _Pair(
        q=float(q),
        legs=n_legs(legs),
        delta=float(delta),
        t=ra["dense"]["t"],
        y_a=ra["dense"]["y"] / h,
        y_b=rb["dense"]["y"] / h,
        first_break_a=first(ra["takeoff_times"]),
        first_break_b=first(rb["takeoff_times"]),
        start_a=a,
        start_b=b,
    )


def sensitivity(
    q: float = 1.48,
    *,
    legs: Optional[int] = None,
    delta: float = 1e-6,
    transient: int = 200,
    beats: int = 60,
    dense_per_beat: int = 64,
    rtol: float = 1e-10,
) -> Sensitivity:
    """Two trajectories at ``q`` from a point on the attractor (after ``transient`` wingbeats
    from rest) and that point shifted by ``delta·H`` in y (Fig 7C): their scaled separation
    ``|Δ(y/H, ẏ/2πfH)|`` over time and its exponential growth rate (1/s, a least-squares fit
    of ``ln`` separation while it is below 0.1)."""
    h, ys, _ = scales(legs)
    pre = simulate(q, 0.0, transient, rtol=rtol, legs=legs)
    if pre["takeoff_times"]:
        raise ValueError(f"q = {q} takes off during the transient")
    a = (float(pre["y"][-1]), float(pre["ydot"][-1]))
    b = (a[0] + delta * h, a[1])
    ra, rb = _pair(q, legs, a, b, beats, dense_per_beat, rtol)
    da, db = ra["dense"], rb["dense"]
    sep = np.hypot((da["y"] - db["y"]) / h, (da["ydot"] - db["ydot"]) / ys)
    both = da["attached"] & db["attached"]
    ok = both & (sep > 0) & (sep < 0.1)
    k = np.flatnonzero(~ok)
    stop = int(k[k > 0][0]) if np.any(k > 0) else sep.size
    tt, ss = da["t"][:stop], sep[:stop]
    m = ss > 0
    rate = float(np.polyfit(tt[m], np.log(ss[m]), 1)[0]) if np.sum(m) > 2 else math.nan
    return Sensitivity(**_pair_record(q, legs, delta, (a, b), (ra, rb)), separation=sep, growth_rate=rate)


class TakeoffPair(_Pair):
    found: bool
    relanded_a: bool
    beats: int


def takeoff_pair(
    q: float = 3.8,
    *,
    legs: Optional[int] = None,
    delta: float = 1e-6,
    candidates: int = 24,
    show_beats: int = 60,
    beats: int = 150,
    dense_per_beat: int = 64,
    rtol: float = 1e-10,
) -> TakeoffPair:
    """Fig 7C's other half: two starts ``delta·H`` apart in y, one of which takes off within
    ``show_beats`` wingbeats while the other stays on the water for all ``beats`` (default
    q = 3.8: mean lift q(1−r)/π just above the weight, so a take-off is for good). Searched
    deterministically over starts ``y0 = −H + (k + 1)·H/100`` (k < ``candidates``), ẏ = 0."""
    h, _, period = scales(legs)
    found = False
    for k in range(candidates):
        a = (-h + (k + 1) * h / 100.0, 0.0)
        b = (a[0] + delta * h, 0.0)
        out = simulate_batch(np.array([q, q]), 0.0, beats, y0=np.array([a[0], b[0]]), rtol=rtol, legs=legs)
        fa, fb = (first(tt) / period for tt in out["takeoff_times"])
        early_a = math.isfinite(fa) and fa <= show_beats and not math.isfinite(fb)
        early_b = math.isfinite(fb) and fb <= show_beats and not math.isfinite(fa)
        if early_a or early_b:
            if early_b:
                a, b = b, a
            ra, rb = _pair(q, legs, a, b, show_beats, dense_per_beat, rtol)
            found = True
            break
    if not found:  # NaN starts and empty runs (no break, no landing)
        a = b = (math.nan, math.nan)
        ra = rb = {"dense": {"t": np.zeros(0), "y": np.zeros(0)}, "takeoff_times": [], "reattach_times": []}
    return TakeoffPair(
        **_pair_record(q, legs, delta, (a, b), (ra, rb)),
        found=found,
        relanded_a=len(ra["reattach_times"]) > 0,
        beats=beats,
    )


def attractor_height(
    q: float,
    *,
    legs: Optional[int] = None,
    transient: int = 200,
    beats: int = 300,
    dense_per_beat: int = 64,
    rtol: float = 1e-9,
) -> dict[str, float]:
    """Range of ``y/H`` visited on the attractor at ``q`` from rest (can it reach +H?)."""
    h, _, _ = scales(legs)
    r = simulate(q, 0.0, transient + beats, dense=True, dense_per_beat=dense_per_beat, rtol=rtol, legs=legs)
    d = r["dense"]
    sel = d["t"] >= transient / frequency()
    return {
        "q": float(q),
        "legs": float(n_legs(legs)),
        "y_min": float(np.min(d["y"][sel]) / h),
        "y_max": float(np.max(d["y"][sel]) / h),
        "broke": float(len(r["takeoff_times"]) > 0),
    }


class DelayPlot(TypedDict):
    q: float
    legs: int
    t: FloatArray
    y: FloatArray
    y_delayed: FloatArray
    strobe: FloatArray
    peaks: FloatArray
    corr_dense: float
    corr_strobe: float
    corr_peaks: float
    samples_per_beat: int


def delay_plot(
    q: float = 1.48,
    *,
    legs: Optional[int] = None,
    transient: int = 200,
    beats: int = 120,
    samples_per_beat: int = 26,
    rtol: float = 1e-9,
) -> DelayPlot:
    """``y(t)`` against ``y(t + τ)``, τ = one wingbeat, for a simulated trajectory (Fig 7D
    plots the experiment's; 26 samples per wingbeat ≈ the 3000 fps film). Also the stroboscopic
    return map and the per-wingbeat peak heights, with their lag-one correlation coefficients."""
    h, _, _ = scales(legs)
    r = simulate(q, 0.0, transient + beats, dense=True, dense_per_beat=samples_per_beat, rtol=rtol, legs=legs)
    d = r["dense"]
    start = transient * samples_per_beat
    y = d["y"][start:] / h
    t = d["t"][start:]
    k = samples_per_beat
    beats_y = y[: (y.size - 1) // k * k].reshape(-1, k)
    peaks = beats_y.max(axis=1)
    strobe = np.asarray(r["y"])[transient:] / h

    def corr(a: FloatArray, b: FloatArray) -> float:
        return float(np.corrcoef(a, b)[0, 1]) if a.size > 2 and np.std(a) > 0 and np.std(b) > 0 else math.nan

    return DelayPlot(
        q=float(q),
        legs=n_legs(legs),
        t=t[:-k],
        y=y[:-k],
        y_delayed=y[k:],
        strobe=strobe,
        peaks=peaks,
        corr_dense=corr(y[:-k], y[k:]),
        corr_strobe=corr(strobe[:-1], strobe[1:]),
        corr_peaks=corr(peaks[:-1], peaks[1:]),
        samples_per_beat=samples_per_beat,
    )
