"""Analyses behind the paper's Figs 6–7 and S2, and the README's reproduction table.

Every function here computes and returns plain numbers (``TypedDict`` of numpy arrays, floats,
ints, lists); ``skimmer.figures`` draws them and writes them to JSON. By topic:
:mod:`~skimmer.analysis.drag` (Fig 6A, lift coefficient), :mod:`~skimmer.analysis.kinematics`
(Fig 6B, oscillation, horizontal motion, decoupling), :mod:`~skimmer.analysis.takeoff_maps`
(Figs 6C–E, S2, minimum lift, optimal frequency), :mod:`~skimmer.analysis.bifurcation` (Fig 7A),
:mod:`~skimmer.analysis.portraits` (Figs 7B–D), :mod:`~skimmer.analysis.lyapunov` (Suppl.
Sec. 4) and :mod:`~skimmer.analysis.report` (the reproduction table: the paper's values are data,
``paper_values.toml``; the analyses at the table's settings are
:mod:`~skimmer.analysis.table_inputs`). Every name is importable from ``skimmer.analysis``.

Conventions:

- SI units in every array unless a key says otherwise (``*_beats``: wingbeats, ``*_uN``: µN);
  strobe values are scaled, ``y/H`` and ``ẏ/(2πfH)``.
- Parameters the model has defaults for (``legs``, ``meniscus``, …) default to ``None``: the
  core's default, which is then not passed on; numbers derived from the defaults come from
  ``skimmer.constants()`` and ``envs/beetle.toml`` (:func:`physics`).
- The vertical motion does not depend on the thrust ratio ``p`` (``docs/model.md#equations-of-motion``:
  x and y couple only through the wing force, whose vertical part is ``L_y`` whatever ``p``), so
  the purely vertical analyses (bifurcation, Lyapunov, phase portraits, take-off maps) run with
  ``p = 0``: no horizontal motion, hence no ``|ẋ| = c_min`` events, ~40 % cheaper. (Chaos
  amplifies the integrator's rtol-level differences between ``p = 0`` and ``p = 1`` runs, so
  individual chaotic trajectories, take-off times included, differ between the two; their
  statistics do not.)
- Start: rest (``y = −H, ẏ = 0``: the claw sitting on the water) unless a ``y0`` is given.
- Take-off: ``first_break`` is the first meniscus break (the delay after which the beetle first
  leaves the water). The paper's ``T_to`` ("the last instant during a trajectory where the claw
  is in contact with water", Suppl. Sec. 1) is ``t_to``: the last break, counted only when the
  claw is still airborne at the end of the horizon (a beetle whose mean lift ``q(1−r)/π`` is below
  its weight, ``q < π/(1−r)``, falls back and re-attaches).

The drag curves read the core's force functions (``_core.drag_forces``), and
:func:`drag_curves` checks them against the deceleration the core integrates.
"""

from __future__ import annotations

from ._common import (
    PAPER_VALUES,
    BoolArray,
    FloatArray,
    IntArray,
    paper_value,
    paper_values,
    physics,
    stroke_defaults,
)
from .bifurcation import (
    CHAOTIC,
    PERIODIC,
    REGIMES,
    TAKEOFF_DELAYED,
    TAKEOFF_INSTANT,
    Bifurcation,
    RegimeSummary,
    bifurcation,
    detect_period,
    period_residuals,
    regime_summary,
    robust_period,
)
from .drag import DragCheck, DragCurves, DragTerms, core_drag, drag_curves, lift_coefficient, model_md_drag
from .kinematics import LiftThrust, decoupling_check, horizontal_kinematics, lift_thrust, oscillation_amplitude
from .lyapunov import LyapunovScan, bifurcation_classes, lyapunov_scan, lyapunov_summary, saddle_time_fraction
from .portraits import (
    DelayPlot,
    Portrait,
    Sensitivity,
    StartScan,
    TakeoffPair,
    attractor_height,
    delay_plot,
    orbit_start,
    portrait,
    sensitivity,
    start_scan,
    takeoff_pair,
)
from .report import TableRow, reproduction_table, table_markdown
from .table_inputs import PERIOD3_Q, TABLE_KEYS, compute_table_inputs, table_input
from .takeoff_maps import (
    MapParam,
    OptimalFrequency,
    TakeoffMap,
    map_grids,
    min_lift_by_frequency,
    min_takeoff_lift,
    optimal_takeoff_frequency,
    takeoff_map,
)

__all__ = [
    "BoolArray",
    "FloatArray",
    "IntArray",
    "PAPER_VALUES",
    "paper_value",
    "paper_values",
    "physics",
    "stroke_defaults",
    "CHAOTIC",
    "PERIODIC",
    "REGIMES",
    "TAKEOFF_DELAYED",
    "TAKEOFF_INSTANT",
    "Bifurcation",
    "RegimeSummary",
    "bifurcation",
    "detect_period",
    "period_residuals",
    "regime_summary",
    "robust_period",
    "DragCheck",
    "DragCurves",
    "DragTerms",
    "core_drag",
    "drag_curves",
    "lift_coefficient",
    "model_md_drag",
    "LiftThrust",
    "decoupling_check",
    "horizontal_kinematics",
    "lift_thrust",
    "oscillation_amplitude",
    "LyapunovScan",
    "bifurcation_classes",
    "lyapunov_scan",
    "lyapunov_summary",
    "saddle_time_fraction",
    "DelayPlot",
    "Portrait",
    "Sensitivity",
    "StartScan",
    "TakeoffPair",
    "attractor_height",
    "delay_plot",
    "orbit_start",
    "portrait",
    "sensitivity",
    "start_scan",
    "takeoff_pair",
    "TableRow",
    "reproduction_table",
    "table_markdown",
    "PERIOD3_Q",
    "TABLE_KEYS",
    "compute_table_inputs",
    "table_input",
    "MapParam",
    "OptimalFrequency",
    "TakeoffMap",
    "map_grids",
    "min_lift_by_frequency",
    "min_takeoff_lift",
    "optimal_takeoff_frequency",
    "takeoff_map",
]
