"""Largest Lyapunov exponents vs lift and the time spent in Suppl. Sec. 4's saddle region."""

from __future__ import annotations

import time
from typing import Any, Optional, TypedDict

import numpy as np
from numpy.typing import ArrayLike

from ..simulate import lyapunov, simulate
from ._common import BoolArray, FloatArray, IntArray, elapsed, n_legs, scales
from .bifurcation import CHAOTIC, PERIODIC, Bifurcation


class LyapunovScan(TypedDict):
    legs: int
    q: FloatArray
    exponent: FloatArray
    beats: IntArray
    broke: BoolArray
    transient: int
    n_beats: int
    d0: float
    rtol: float
    elapsed_s: float


def lyapunov_scan(
    q_values: ArrayLike,
    *,
    legs: Optional[int] = None,
    transient: int = 200,
    beats: int = 300,
    d0: float = 1e-7,
    rtol: float = 1e-10,
    y0: Optional[float] = None,
    threads: Optional[int] = None,
) -> LyapunovScan:
    """Largest Lyapunov exponent (1/s) vs ``q`` (``skimmer.lyapunov``: −inf superstable rest,
    NaN took off in the transient, ``broke``: took off while averaging)."""
    t0 = time.perf_counter()
    r = lyapunov(
        np.asarray(q_values, dtype=np.float64),
        0.0,
        transient=transient,
        beats=beats,
        d0=d0,
        threads=threads,
        rtol=rtol,
        y0=y0,
        legs=legs,
    )
    return LyapunovScan(
        legs=n_legs(legs),
        q=np.asarray(r["q"], dtype=np.float64),
        exponent=np.asarray(r["exponent"], dtype=np.float64),
        beats=np.asarray(r["beats"], dtype=np.int64),
        broke=np.asarray(r["broke"], dtype=bool),
        transient=transient,
        n_beats=beats,
        d0=d0,
        rtol=rtol,
        elapsed_s=elapsed(t0),
    )


def saddle_time_fraction(
    q: float,
    *,
    legs: Optional[int] = None,
    y0: Optional[float] = None,
    transient: int = 300,
    beats: int = 100,
    rtol: float = 1e-10,
) -> dict[str, float]:
    """Fraction of time the claw spends where Suppl. Sec. 4's local Jacobian is a saddle
    (``−H ≤ y < 0``, the region it calls chaotic), on the rest boundary ``y = −H`` itself,
    below ``−H`` and above 0, on the attractor at ``q``."""
    h, _, period = scales(legs)
    r = simulate(q, 0.0, transient + beats, y0=y0, dense=True, dense_per_beat=256, rtol=rtol, legs=legs)
    d = r["dense"]
    sel = (d["t"] >= transient * period) & d["attached"]
    y = d["y"][sel] / h
    on = np.abs(y + 1.0) < 1e-9
    ly = lyapunov(np.array([q]), 0.0, transient=transient, beats=beats, rtol=rtol, y0=y0, legs=legs)
    return {
        "q": float(q),
        "exponent": float(ly["exponent"][0]),
        "saddle_region": float(np.mean((y >= -1.0) & (y < 0.0))),
        "saddle_region_excl_boundary": float(np.mean((y > -1.0 + 1e-9) & (y < 0.0))),
        "on_minus_H": float(np.mean(on)),
        "below_minus_H": float(np.mean(y < -1.0 - 1e-9)),
        "above_0": float(np.mean(y >= 0.0)),
        "amplitude_H": float(np.max(y) - np.min(y)),
    }


def bifurcation_classes(ly: LyapunovScan, b: Bifurcation) -> IntArray:
    """The regime code (:data:`skimmer.analysis.REGIMES`) of each ``q`` of a Lyapunov scan, from
    the bifurcation scan ``b`` at the first of its ``q`` not below it (clipped to the last)."""
    idx = np.clip(np.searchsorted(b["q"], ly["q"]), 0, b["q"].size - 1)
    return b["regime"][idx]


def lyapunov_summary(ly: LyapunovScan, b: Bifurcation) -> dict[str, Any]:
    """The signs of the exponents against the bifurcation classes (``None`` where undefined)."""
    q, ex = ly["q"], ly["exponent"]
    cls = bifurcation_classes(ly, b)
    fin = np.isfinite(ex)
    ninf = ex == -np.inf
    chaotic = fin & (cls == CHAOTIC)
    periodic = cls == PERIODIC
    belt = fin & (q >= 1.1) & (q <= 2.5)
    return {
        "chaotic_with_positive_exponent": float(np.mean(ex[chaotic] > 0)) if chaotic.any() else None,
        "periodic_with_nonpositive_exponent": float(np.mean(~(ex[periodic] > 0))) if periodic.any() else None,
        "q_max_minus_inf": float(q[ninf].max()) if ninf.any() else None,
        "median_exponent_1p1_2p5": float(np.median(ex[belt])) if np.any(belt) else None,
        "paper_claim": "Suppl. Sec. 4: Lyapunov exponents {0, +, −} equal the local Jacobian eigenvalues; "
        "real and of opposite signs for −H ≤ y < 0, hence every trajectory partly in that region is "
        "chaotic; sum −2A < 0 (dissipative)",
    }
