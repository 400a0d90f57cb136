"""Take-off time maps (Figs 6C–E, S2A–C), the minimum lift to take off and the frequency that
minimises it (Discussion)."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any, Literal, Optional, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..simulate import simulate_batch
from ._common import FloatArray, IntArray, elapsed, frequency, model_constants, stroke_defaults

MapParam = Literal["f", "r", "phi"]


class TakeoffMap(TypedDict):
    param: str
    legs: int
    q: FloatArray
    values: FloatArray
    horizon_s: float
    margin_beats: int
    first_break: FloatArray
    t_to: FloatArray
    n_breaks: IntArray
    q_static: float
    default: float
    rtol: float
    elapsed_s: float


def takeoff_map(
    param: MapParam,
    q_values: ArrayLike,
    values: ArrayLike,
    *,
    legs: int = 2,
    horizon_s: float = 1.0,
    margin_beats: int = 20,
    rtol: float = 1e-7,
    threads: Optional[int] = None,
) -> TakeoffMap:
    """Take-off times over (``q``, ``param``), ``param`` one of wingbeat frequency ``f`` (Hz),
    up/downstroke ratio ``r`` or initial stroke phase ``phi``; the others at the core's defaults
    (``default``: the default of ``param``).

    From rest, within a fixed time ``horizon_s`` (so that frequencies compare at equal time,
    not equal wingbeat count). Arrays ``(len(q), len(values))``: ``first_break`` (s; NaN: none
    within the horizon), ``t_to`` (the paper's T_to: the last break within the horizon, NaN
    unless the claw then stays airborne for ``margin_beats`` wingbeats past the horizon — the
    Takeoff-v1 success rule — so that a break just before the horizon followed by a fall back
    does not count), ``n_breaks`` (within the horizon)."""
    t0 = time.perf_counter()
    q = np.asarray(q_values, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    nq, nv = q.size, v.size
    first = np.full((nq, nv), math.nan)
    tto = np.full((nq, nv), math.nan)
    nbr = np.zeros((nq, nv), dtype=np.int64)

    def fill(out: dict[str, Any], rows: NDArray[np.int64], col: Optional[int]) -> None:
        for k, row in enumerate(rows):
            i, j = (int(row), col) if col is not None else divmod(int(row), nv)
            times = [s for s in out["takeoff_times"][k] if s <= horizon_s]
            nbr[i, j] = len(times)
            if times:
                first[i, j] = times[0]
                if not any(s > times[-1] for s in out["reattach_times"][k]):
                    tto[i, j] = times[-1]

    if param == "f":
        for j, f in enumerate(v):
            n = int(math.ceil(horizon_s * f)) + margin_beats
            out = simulate_batch(q, 0.0, n, legs=legs, f=float(f), rtol=rtol, threads=threads)
            fill(out, np.arange(nq), j)
    elif param in ("r", "phi"):
        qq = np.repeat(q, nv)
        vv = np.tile(v, nq)
        n = int(math.ceil(horizon_s * frequency())) + margin_beats
        kw: dict[str, Any] = {param: vv}
        out = simulate_batch(qq, 0.0, n, legs=legs, rtol=rtol, threads=threads, **kw)
        fill(out, np.arange(nq * nv), None)
    else:
        raise ValueError(f"param must be 'f', 'r' or 'phi', got {param!r}")
    return TakeoffMap(
        param=param,
        legs=legs,
        q=q,
        values=v,
        horizon_s=float(horizon_s),
        margin_beats=margin_beats,
        first_break=first,
        t_to=tto,
        n_breaks=nbr,
        q_static=float(model_constants(legs)["q_static"]),
        default=stroke_defaults()[param],
        rtol=float(rtol),
        elapsed_s=elapsed(t0),
    )


def map_grids(quick: bool, legs: int) -> dict[str, FloatArray]:
    """The (q, f, r, φ) grids of ``python -m skimmer.figures takeoff_maps`` (``quick``: coarse, with
    the default frequency)."""
    qs = model_constants(legs)["q_static"]
    if quick:
        return {
            "q": np.linspace(0.8, qs + 1.0, 12),
            "f": np.array([20.0, 40.0, 60.0, 90.0, frequency(), 200.0]),
            "r": np.linspace(0.0, 1.0, 5),
            "phi": np.linspace(0.0, 2 * math.pi, 6, endpoint=False),
        }
    return {
        "q": np.round(np.arange(0.5, qs + 1.5 + 1e-9, 0.05), 4),
        "f": np.arange(10.0, 250.0 + 1e-9, 5.0),
        "r": np.round(np.arange(0.0, 1.0 + 1e-9, 0.025), 4),
        "phi": np.linspace(0.0, 2 * math.pi, 48, endpoint=False),
    }


class OptimalFrequency(TypedDict):
    legs: int
    definition: str
    f: FloatArray
    q_min: FloatArray
    q_floor: float
    f_argmin: float
    band: FloatArray
    band_lo: float
    band_hi: float
    band_centre: float
    tol: float


def _band(f: FloatArray, qmin: FloatArray, tol: float, legs: int, definition: str) -> OptimalFrequency:
    finite = np.isfinite(qmin)
    floor = float(np.min(qmin[finite])) if finite.any() else math.nan
    inband = finite & (qmin <= floor + tol)
    band = f[inband]
    # the longest run of consecutive grid frequencies in the band
    best: tuple[int, int] = (0, -1)
    i = 0
    idx = np.flatnonzero(inband)
    while i < idx.size:
        j = i
        while j + 1 < idx.size and idx[j + 1] == idx[j] + 1:
            j += 1
        if idx[j] - idx[i] > best[1] - best[0]:
            best = (int(idx[i]), int(idx[j]))
        i = j + 1
    lo = float(f[best[0]]) if idx.size else math.nan
    hi = float(f[best[1]]) if idx.size else math.nan
    return OptimalFrequency(
        legs=legs,
        definition=definition,
        f=f,
        q_min=qmin,
        q_floor=floor,
        f_argmin=float(f[int(np.nanargmin(np.where(finite, qmin, np.inf)))]) if finite.any() else math.nan,
        band=band,
        band_lo=lo,
        band_hi=hi,
        band_centre=0.5 * (lo + hi),
        tol=float(tol),
    )


def min_lift_by_frequency(m: TakeoffMap, tol: float = 0.02) -> dict[str, OptimalFrequency]:
    """From an ``f`` map: the smallest q that takes off within the horizon at each f
    (``first_break`` and ``t_to`` definitions), its floor over f, and the band of frequencies
    whose minimum lift is within ``tol`` of the floor (``band_lo…band_hi``: its longest
    contiguous run, ``band_centre`` the run's middle; ``f_argmin`` the lowest-f grid minimum)."""
    if m["param"] != "f":
        raise ValueError("min_lift_by_frequency needs a take-off map over f")
    out: dict[str, OptimalFrequency] = {}
    for name, arr in (("first_break", m["first_break"]), ("t_to", m["t_to"])):
        took = np.isfinite(arr)
        qmin = np.array([m["q"][took[:, j]].min() if took[:, j].any() else math.nan for j in range(m["values"].size)])
        out[name] = _band(m["values"], qmin, tol, m["legs"], name)
    return out


def optimal_takeoff_frequency(
    legs: int,
    *,
    q_values: Optional[Sequence[float]] = None,
    f_values: Optional[Sequence[float]] = None,
    horizon_s: float = 1.0,
    tol: float = 0.02,
    rtol: float = 1e-7,
    threads: Optional[int] = None,
) -> dict[str, Any]:
    """The frequency that minimises the lift needed to take off (Discussion: ≈30 Hz for 2 legs,
    ≈60 Hz for 4): a (q, f) scan, ``q`` 0.95–1.5 by 0.01 (the first-break floor) and 1.5–4.5
    by 0.02 (the floor of sustained take-off, T_to), ``f`` 10–120 Hz by 2.5 Hz, 1 s horizon.
    Returns both definitions' results and the map."""
    if q_values is None:
        q = np.round(np.concatenate([np.arange(0.95, 1.5, 0.01), np.arange(1.5, 4.5 + 1e-9, 0.02)]), 4)
    else:
        q = np.asarray(q_values, dtype=np.float64)
    f = np.arange(10.0, 120.0 + 1e-9, 2.5) if f_values is None else np.asarray(f_values, dtype=np.float64)
    m = takeoff_map("f", list(q), list(f), legs=legs, horizon_s=horizon_s, rtol=rtol, threads=threads)
    res: dict[str, Any] = dict(min_lift_by_frequency(m, tol))
    res["map"] = m
    return res


def min_takeoff_lift(
    legs: int,
    q_values: Optional[ArrayLike] = None,
    *,
    horizon_s: float = 1.0,
    rtol: float = 1e-7,
    threads: Optional[int] = None,
) -> dict[str, float]:
    """At the core's default frequency and stroke ratio, from rest: the smallest q whose meniscus
    breaks within ``horizon_s`` (and the smallest airborne at the horizon, the paper's T_to),
    against the static threshold."""
    q = np.round(np.arange(0.9, 7.0, 0.02), 4) if q_values is None else np.asarray(q_values, dtype=np.float64)
    m = takeoff_map("r", q, [stroke_defaults()["r"]], legs=legs, horizon_s=horizon_s, rtol=rtol, threads=threads)
    fb = np.isfinite(m["first_break"][:, 0])
    tt = np.isfinite(m["t_to"][:, 0])
    return {
        "legs": float(legs),
        "q_min_first_break": float(q[fb].min()) if fb.any() else math.nan,
        "q_min_t_to": float(q[tt].min()) if tt.any() else math.nan,
        "q_static": m["q_static"],
        "horizon_s": horizon_s,
    }
