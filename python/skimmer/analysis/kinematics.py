"""Kinematics: lift vs thrust at constant total force (Fig 6B), the vertical oscillation, the
horizontal motion and the decoupling check of Suppl. Sec. 1 (Validation)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Optional, TypedDict

import numpy as np

from ..simulate import simulate, simulate_batch
from ._common import BoolArray, FloatArray, IntArray, first, n_legs, physics, scales


class LiftThrust(TypedDict):
    legs: int
    total: float
    p: FloatArray
    q: FloatArray
    t: FloatArray
    x: FloatArray
    y: FloatArray
    attached: BoolArray
    first_break: FloatArray
    airborne_at_end: BoolArray
    n_breaks: IntArray
    mean_speed: FloatArray
    duration: float


def lift_thrust(
    total: float = 7.0,
    ps: Sequence[float] = (-1.0, 0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0),
    *,
    legs: Optional[int] = None,
    duration: float = 0.3,
    dense_per_beat: int = 64,
    rtol: float = 1e-8,
) -> LiftThrust:
    """Trajectories at a constant total wing-force amplitude ``q·√(1+p²) = total`` (in m g)
    for several thrust-to-lift ratios ``p`` (negative: backward), from rest at the core's default
    frequency. ``x``, ``y`` are dense ``(len(ps), samples)``; ``mean_speed`` is
    ``x(duration)/duration``."""
    _, _, period = scales(legs)
    n = int(math.ceil(duration / period))
    pa = np.asarray(ps, dtype=np.float64)
    qa = total / np.sqrt(1.0 + pa * pa)
    xs, ys, att = [], [], []
    fb = np.full(pa.size, math.nan)
    end = np.zeros(pa.size, dtype=bool)
    nb = np.zeros(pa.size, dtype=np.int64)
    t = np.zeros(0)
    for i, (q, p) in enumerate(zip(qa, pa)):
        r = simulate(float(q), float(p), n, dense=True, dense_per_beat=dense_per_beat, rtol=rtol, legs=legs)
        d = r["dense"]
        t = d["t"]
        xs.append(d["x"])
        ys.append(d["y"])
        att.append(d["attached"])
        fb[i] = first(r["takeoff_times"], duration)
        nb[i] = sum(1 for s in r["takeoff_times"] if s <= duration)
        end[i] = not bool(np.interp(duration, t, d["attached"].astype(float)) > 0.5)
    x = np.array(xs)
    return LiftThrust(
        legs=n_legs(legs),
        total=float(total),
        p=pa,
        q=qa,
        t=t,
        x=x,
        y=np.array(ys),
        attached=np.array(att, dtype=bool),
        first_break=fb,
        airborne_at_end=end,
        n_breaks=nb,
        mean_speed=np.array([np.interp(duration, t, xi) / duration for xi in x]),
        duration=float(duration),
    )


def oscillation_amplitude(
    q_values: Sequence[float] = (1.2, 1.5, 2.0, 2.5),
    *,
    legs: Optional[int] = None,
    transient: int = 100,
    beats: int = 200,
    rtol: float = 1e-9,
    meniscus: Optional[str] = None,
) -> dict[str, Any]:
    """Per-wingbeat peak-to-peak of ``y`` (µm) on the attractor at each ``q`` (attached only),
    the dominant frequency of ``y`` (Hz) and the oscillations of ``y`` per wingbeat (upward
    crossings of its mean, hysteresis 0.05 H). ``meniscus``: ``"literal"`` or ``"symmetric"``
    (``docs/model.md#meniscus-readings``; ``None``: the core's default)."""
    h, _, period = scales(legs)
    k = 128
    res: dict[str, Any] = {
        "q": list(map(float, q_values)),
        "meniscus": physics()["meniscus"] if meniscus is None else meniscus,
        "median_um": [],
        "p90_um": [],
        "max_um": [],
        "dominant_hz": [],
        "oscillations_per_beat": [],
    }
    for q in q_values:
        r = simulate(
            float(q), 0.0, transient + beats, dense=True, dense_per_beat=k, rtol=rtol, legs=legs, meniscus=meniscus
        )
        d = r["dense"]
        y = d["y"][transient * k : (transient + beats) * k].reshape(beats, k)
        att = d["attached"][transient * k : (transient + beats) * k].reshape(beats, k).all(axis=1)
        pp = (y.max(axis=1) - y.min(axis=1))[att] * 1e6
        res["median_um"].append(float(np.median(pp)) if pp.size else math.nan)
        res["p90_um"].append(float(np.percentile(pp, 90)) if pp.size else math.nan)
        res["max_um"].append(float(pp.max()) if pp.size else math.nan)
        yy = y[att].ravel() if att.all() else d["y"][transient * k : (transient + beats) * k]
        spec = np.abs(np.fft.rfft(yy - yy.mean()))
        freqs = np.fft.rfftfreq(yy.size, d=period / k)
        res["dominant_hz"].append(float(freqs[int(np.argmax(spec[1:])) + 1]))
        res["oscillations_per_beat"].append(_count_crossings(yy / h, 0.05) / (yy.size / k))
    res["two_H_um"] = 2e6 * h
    return res


def _count_crossings(y: FloatArray, band: float) -> int:
    """Upward crossings of the mean of ``y`` with hysteresis ``band`` (count a crossing when
    ``y`` rises from below ``mean − band`` to above ``mean + band``): one per oscillation."""
    m = float(np.mean(y))
    n, low = 0, bool(y[0] < m - band)
    for v in y:
        if low and v > m + band:
            n, low = n + 1, False
        elif not low and v < m - band:
            low = True
    return n


def horizontal_kinematics(
    q_values: Sequence[float] = (1.5, 2.0, 2.5),
    p_values: Sequence[float] = (1.0, 2.0, 3.0),
    *,
    legs: Optional[int] = None,
    duration: float = 0.1,
    rtol: float = 1e-8,
) -> dict[str, Any]:
    """From rest, ``x(duration)`` (mm) and the mean speed over the last wingbeat before it
    (m/s) for constant ``(q, p)`` in the chaotic belt (Suppl. Sec. 1 validation (1)–(2)), and
    the terminal mean speed after 100 wingbeats."""
    _, _, period = scales(legs)
    qq, pp = np.meshgrid(np.asarray(q_values, float), np.asarray(p_values, float), indexing="ij")
    out = simulate_batch(qq.ravel(), pp.ravel(), 100, rtol=rtol, legs=legs)
    t = np.asarray(out["t"][0])
    x = np.asarray(out["x"])
    x_d = np.array([np.interp(duration, t, xi) for xi in x]) * 1e3
    j = int(math.floor(duration / period))
    v_last = (x[:, j] - x[:, j - 1]) / period
    v_term = (x[:, -1] - x[:, -11]) / (10 * period)
    broke = np.array([len(tt) > 0 and tt[0] <= duration for tt in out["takeoff_times"]])
    return {
        "q": qq.ravel(),
        "p": pp.ravel(),
        "x_mm": x_d,
        "speed_last_beat": v_last,
        "speed_terminal": v_term,
        "broke": broke,
        "duration": duration,
    }


def decoupling_check(
    q: float = 3.0,
    ps: Sequence[float] = (0.0, 0.5, 1.0, 2.0),
    *,
    legs: Optional[int] = None,
    rtols: Sequence[float] = (1e-8, 1e-10),
    beats: int = 400,
) -> dict[str, Any]:
    """First-break time (wingbeats) at one chaotic ``q`` for several ``p`` and tolerances: the
    paper's check that take-off time is the same for every ``p`` (Suppl. Sec. 1, Validation)."""
    _, _, period = scales(legs)
    res: dict[str, Any] = {"q": q, "p": list(map(float, ps)), "rtol": list(map(float, rtols)), "first_break_beats": []}
    for rt in rtols:
        out = simulate_batch(np.full(len(ps), q), np.asarray(ps, float), beats, rtol=rt, legs=legs)
        res["first_break_beats"].append([first(tt) / period for tt in out["takeoff_times"]])
    return res
