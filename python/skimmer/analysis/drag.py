"""Horizontal drag (Fig 6A, Suppl. Sec. 2) and the lift coefficient of Suppl. Sec. 3.

The drag terms are the Rust core's force functions (``_core.drag_forces``, specified in
``docs/model.md#forces``); :func:`drag_curves` checks them against the deceleration the core
integrates."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Optional, TypedDict

import numpy as np

from .. import _core
from ..simulate import constants, simulate
from ._common import FloatArray, given, model_constants, n_legs, physics


class DragTerms(TypedDict):
    air: float
    water: float
    capillary: float
    airborne: float
    interfacial: float


class DragCheck(TypedDict):
    speed: FloatArray
    model_md: FloatArray
    core: FloatArray
    max_rel_err: float


class DragCurves(TypedDict):
    source: str
    legs: int
    speed: FloatArray
    air: FloatArray
    water: FloatArray
    capillary: FloatArray
    airborne: FloatArray
    interfacial: FloatArray
    c_min: float
    crossover_speed: float
    at_0p3_uN: DragTerms
    ratio_0p3_air_plus_capillary: float
    ratio_0p3_interfacial: float
    core_check: DragCheck


def model_md_drag(
    speed: FloatArray, legs: Optional[int] = None, params: Optional[Mapping[str, Any]] = None
) -> dict[str, FloatArray]:
    """Horizontal drag terms (N) at speeds ``speed`` (m/s), from the Rust core's force functions
    (``skimmer._core.drag_forces``, ``docs/model.md#forces``): air drag on the body, water drag on
    the claws and capillary–gravity wave drag. Airborne flight feels the air drag only;
    interfacial flight all three. ``legs=None``: the core's default (or ``params``' ``n_legs``)."""
    keys = physics()
    over = {k: v for k, v in (params or {}).items() if k in keys}
    over.update(given(n_legs=legs))
    v = np.ascontiguousarray(np.abs(np.asarray(speed, dtype=np.float64)))
    d = _core.drag_forces(v, over or None)
    air, water, cap = d["air"], d["water"], d["capillary"]
    return {"air": air, "water": water, "capillary": cap, "airborne": air, "interfacial": air + water + cap}


def core_drag(speeds: Sequence[float], legs: Optional[int] = None, per_beat: int = 8192) -> FloatArray:
    """Total horizontal drag (N) the Rust core applies to an attached beetle at each speed,
    read off the integrated deceleration: no wing force (``q = 0``), at rest on ``y = −H``,
    ``m·|ẍ(0)|`` by a second-order one-sided difference on the dense output."""
    c = model_constants(legs)
    mass = c["weight"] / physics()["gravity"]
    out = np.empty(len(speeds))
    for i, v in enumerate(speeds):
        r = simulate(0.0, 0.0, 1, xdot0=float(v), dense=True, dense_per_beat=per_beat, rtol=1e-12, legs=legs)
        t = r["dense"]["t"]
        xd = r["dense"]["xdot"]
        dt = float(t[1] - t[0])
        out[i] = -mass * (-3.0 * xd[0] + 4.0 * xd[1] - xd[2]) / (2.0 * dt)
    return out


def drag_curves(
    v_max: float = 2.0,
    n: int = 401,
    legs: Optional[int] = None,
    check_speeds: Sequence[float] = (0.1, 0.3, 0.6, 1.0, 1.5),
) -> DragCurves:
    """Drag vs speed, airborne (air drag) vs interfacial (air + water + capillary wave drag),
    the A = C crossover speed, the values at 0.3 m/s (Suppl. Sec. 2) and a check of the
    formulas against the core's integrated deceleration."""
    from scipy.optimize import brentq  # type: ignore[import-untyped]

    p = physics()
    v = np.linspace(0.0, v_max, n)
    d = model_md_drag(v, legs, p)

    def gap(x: float) -> float:
        t = model_md_drag(np.array([x]), legs, p)
        return float(t["air"][0] - t["capillary"][0])

    # C rises from 0 at c_min, overtakes A and falls behind it again at high speed: the crossover is
    # the root of A − C between the speed where C leads A most and 10 m/s (where A ≫ C)
    grid = np.linspace(p["c_min"], 10.0, 2001)
    g = model_md_drag(grid, legs, p)
    ahead = g["air"] - g["capillary"]
    lead = float(grid[int(np.argmin(ahead))])
    crossover = math.nan
    if ahead.min() < 0.0 < gap(10.0):
        crossover = float(brentq(gap, lead, 10.0, xtol=1e-15, rtol=4.0 * np.finfo(float).eps))
    at = model_md_drag(np.array([0.3]), legs, p)
    terms = DragTerms(
        air=float(at["air"][0]) * 1e6,
        water=float(at["water"][0]) * 1e6,
        capillary=float(at["capillary"][0]) * 1e6,
        airborne=float(at["airborne"][0]) * 1e6,
        interfacial=float(at["interfacial"][0]) * 1e6,
    )
    cs = np.asarray(check_speeds, dtype=np.float64)
    md = model_md_drag(cs, legs, p)["interfacial"]
    core = core_drag(list(cs), legs)
    return DragCurves(
        source="the Rust core's force functions (_core.drag_forces via analysis.model_md_drag); "
        "core_check compares with the core's integrated deceleration",
        legs=n_legs(legs),
        speed=v,
        air=d["air"],
        water=d["water"],
        capillary=d["capillary"],
        airborne=d["airborne"],
        interfacial=d["interfacial"],
        c_min=float(p["c_min"]),
        crossover_speed=crossover,
        at_0p3_uN=terms,
        ratio_0p3_air_plus_capillary=(terms["air"] + terms["capillary"]) / terms["air"],
        ratio_0p3_interfacial=terms["interfacial"] / terms["air"],
        core_check=DragCheck(speed=cs, model_md=md, core=core, max_rel_err=float(np.max(np.abs(core / md - 1.0)))),
    )


def lift_coefficient() -> dict[str, float]:
    """Suppl. Sec. 3's lift coefficient from its own numbers (no simulation):
    ``C_L = L_max / (½ ρ_air S V_w²)``, S = 11 mm², V_w = 2.7 m/s (the core's ``wingtip_speed``;
    and V_w = C·2φν exactly), ``L_max`` the 2-leg static take-off lift."""
    p = physics()
    l_max = constants(n_legs=2)["F"] + constants()["weight"]
    s = 11e-6
    omega = 2.0 * (120.0 * math.pi / 180.0) * (3000.0 / 26.0)
    vw_exact = 5.6e-3 * omega
    return {
        "L_max": l_max,
        "C_L_vw_2p7": l_max / (0.5 * p["rho_air"] * s * p["wingtip_speed"] ** 2),
        "C_L_vw_exact": l_max / (0.5 * p["rho_air"] * s * vw_exact**2),
        "omega": omega,
        "vw_exact": vw_exact,
    }
