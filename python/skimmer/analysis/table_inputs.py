"""The analyses behind the reproduction table, each at the table's settings. ``skimmer.figures``
draws from the same calls, so a figure and the table always show the same numbers."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Optional

import numpy as np

from ..simulate import constants, simulate
from ._common import model_constants, paper_value
from .bifurcation import bifurcation
from .drag import drag_curves, lift_coefficient
from .kinematics import decoupling_check, horizontal_kinematics, lift_thrust, oscillation_amplitude
from .lyapunov import lyapunov_scan, saddle_time_fraction
from .portraits import attractor_height, delay_plot, sensitivity, start_scan, takeoff_pair
from .takeoff_maps import min_takeoff_lift, optimal_takeoff_frequency

PERIOD3_Q = 1.013
"""The period-3 window of the close-up near q = 1 (the table follows its orbit)."""


def _horizon(quick: bool) -> tuple[int, int]:
    """Transient and recorded wingbeats of the bifurcation scans."""
    return (100, 150) if quick else (200, 300)


def _bifurcation(quick: bool, threads: Optional[int], **kw: Any) -> Any:
    tr, rec = _horizon(quick)
    return bifurcation(transient=tr, record=rec, threads=threads, **kw)


def _optimal(legs: int, quick: bool, threads: Optional[int]) -> Any:
    ff = list(np.arange(10.0, 120.0 + 1e-9, 10.0 if quick else 2.5))
    if quick:
        fq = np.round(np.concatenate([np.arange(0.95, 1.5, 0.05), np.arange(1.5, 4.5 + 1e-9, 0.25)]), 4)
        return optimal_takeoff_frequency(legs, q_values=list(fq), f_values=ff, threads=threads)
    return optimal_takeoff_frequency(legs, f_values=ff, threads=threads)


def _below_static(legs: int, quick: bool, threads: Optional[int]) -> Any:
    q = np.round(np.arange(0.9, model_constants(legs)["q_static"] + 0.5, 0.1 if quick else 0.02), 4)
    return min_takeoff_lift(legs, q, threads=threads)


def _fig7c_lift(legs: int) -> Any:
    """The run at Fig 7C's stated lift, L = 137 µN, as a multiple of the weight."""
    q = paper_value("fig7c_lift_137uN")["lift_uN"] / 1e6 / constants()["weight"]
    return simulate(q, 0.0, 4, legs=legs)


def _q(key: str) -> float:
    """The lift ``q`` of a paper claim."""
    return float(paper_value(key)["q"])


Maker = Callable[[bool, Optional[int]], Any]

_MAKERS: dict[str, Maker] = {
    "drag": lambda quick, _: drag_curves(check_speeds=(0.3,) if quick else (0.1, 0.3, 0.6, 1.0, 1.5)),
    "lift_coefficient": lambda quick, _: lift_coefficient(),
    "bifurcation": lambda quick, th: _bifurcation(quick, th, n_q=80 if quick else 400),
    "bifurcation_zoom": lambda quick, th: _bifurcation(
        quick, th, q_values=np.linspace(0.98, 1.12, 57 if quick else 281)
    ),
    "bifurcation_from_water_level": lambda quick, th: _bifurcation(quick, th, n_q=80 if quick else 400, y0=0.0),
    "lyapunov": lambda quick, th: lyapunov_scan(
        list(np.linspace(0.5, 4.0, 36 if quick else 176)),
        transient=100 if quick else 200,
        beats=100 if quick else 300,
        threads=th,
    ),
    "optimal_frequency_2legs": lambda quick, th: _optimal(2, quick, th),
    "optimal_frequency_4legs": lambda quick, th: _optimal(4, quick, th),
    "start_scan": lambda quick, th: start_scan(
        _q("fig7b_orbit_q0p99"),
        beats=400 if quick else 1500,
        window=100 if quick else 200,
        threads=th,
        y0=list(np.linspace(-1.2, 0.95, 12 if quick else 44) * constants()["H"]),
    ),
    "attractor_height_4legs": lambda quick, _: attractor_height(
        _q("fig7c_nearby_starts"), legs=4, beats=100 if quick else 300
    ),
    "attractor_height_2legs": lambda quick, _: attractor_height(
        _q("fig7c_nearby_starts"), legs=2, beats=100 if quick else 300
    ),
    "sensitivity": lambda quick, _: sensitivity(
        _q("fig7c_nearby_starts"), transient=_horizon(quick)[0], beats=30 if quick else 60
    ),
    "takeoff_pair": lambda quick, _: takeoff_pair(
        3.8, candidates=4 if quick else 24, beats=80 if quick else 150, show_beats=40 if quick else 60
    ),
    "oscillation": lambda quick, _: oscillation_amplitude(beats=50 if quick else 200),
    "oscillation_symmetric": lambda quick, _: oscillation_amplitude(beats=50 if quick else 200, meniscus="symmetric"),
    "horizontal_kinematics": lambda quick, _: horizontal_kinematics(),
    "decoupling": lambda quick, _: decoupling_check(beats=150 if quick else 400),
    "saddle_time": lambda quick, _: [
        saddle_time_fraction(q) for q in ((PERIOD3_Q,) if quick else (0.8, 1.01, PERIOD3_Q, _q("fig7b_chaotic_q1p48")))
    ],
    "delay": lambda quick, _: delay_plot(_q("fig7b_chaotic_q1p48"), beats=40 if quick else 120),
    "lift_thrust": lambda quick, _: lift_thrust(duration=0.1 if quick else 0.3, dense_per_beat=16 if quick else 64),
    "fig7c_lift_4legs": lambda quick, _: _fig7c_lift(4),
    "fig7c_lift_2legs": lambda quick, _: _fig7c_lift(2),
    "min_takeoff_lift_2legs": lambda quick, th: _below_static(2, quick, th),
    "min_takeoff_lift_4legs": lambda quick, th: _below_static(4, quick, th),
}

TABLE_KEYS: tuple[str, ...] = tuple(_MAKERS)
"""The inputs of the reproduction table (:func:`table_input`)."""


def table_input(key: str, quick: bool = False, threads: Optional[int] = None) -> Any:
    """One input of the reproduction table (``TABLE_KEYS``) at the table's settings (``quick``:
    coarse grids, for tests)."""
    if key not in _MAKERS:
        raise KeyError(f"unknown table input {key!r}; known: {', '.join(TABLE_KEYS)}")
    return _MAKERS[key](quick, threads)


def compute_table_inputs(
    quick: bool = False, threads: Optional[int] = None, have: Optional[Mapping[str, Any]] = None
) -> dict[str, Any]:
    """All of ``TABLE_KEYS`` (taking those already in ``have``)."""
    return {k: have[k] if have is not None and k in have else table_input(k, quick, threads) for k in TABLE_KEYS}
