"""skimmer's side of each row of the reproduction table: one function per entry of
``paper_values.toml`` (same key), computing the "skimmer" cell, the verdict against the entry's
value and tolerance, and the numbers its note names. :mod:`skimmer.analysis.report` renders them.

This module: the registry, the model constants, drag, take-off lift and kinematics rows; the
rows of Fig 7 and Suppl. Sec. 4 are in :mod:`skimmer.analysis.claims_fig7`."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple, Optional

import numpy as np

from ..simulate import constants
from ._common import frequency, lift_for_weight, physics

Inputs = Mapping[str, Any]
"""The analyses of :func:`skimmer.analysis.compute_table_inputs`, by ``TABLE_KEYS`` key."""
Entry = Mapping[str, Any]
"""One entry of ``paper_values.toml``."""


class Cells(NamedTuple):
    """skimmer's cells of a row: its value, the verdict (``None``: the entry's fixed
    ``agreement``) and the fields of the entry's note."""

    skimmer: str
    agreement: Optional[str] = None
    fields: Mapping[str, Any] = {}


Claim = Callable[[Inputs, Entry], Cells]
CLAIMS: dict[str, Claim] = {}
"""The row function of each ``paper_values.toml`` key."""


def claim(key: str) -> Callable[[Claim], Claim]:
    """Registers the decorated function as the row of ``paper_values.toml``'s entry ``key``."""

    def register(fn: Claim) -> Claim:
        CLAIMS[key] = fn
        return fn

    return register


def rel(x: float, ref: float) -> float:
    return (x - ref) / ref


def close(x: float, e: Entry) -> str:
    """The verdict "agrees" when ``x`` is within the entry's relative ``tolerance`` of its ``value``,
    else "differs", with the relative difference."""
    err = rel(x, e["value"])
    return ("agrees" if abs(err) <= e["tolerance"] else "differs") + f" ({100 * err:+.1f} %)"


def fmt(x: float, nd: int = 3) -> str:
    return "—" if not math.isfinite(x) else f"{x:.{nd}g}"


def qlist(xs: Sequence[float], n: int = 8) -> str:
    s = ", ".join(f"{x:.3f}" for x in xs[:n])
    return s + (f", … ({len(xs)} in all)" if len(xs) > n else "")


# --- model constants -------------------------------------------------------------------------


@claim("meniscus_height")
def _meniscus_height(r: Inputs, e: Entry) -> Cells:
    h_um = constants()["H"] * 1e6
    return Cells(f"{h_um:.1f} µm", close(h_um, e))


@claim("surface_tension_force")
def _surface_tension_force(r: Inputs, e: Entry) -> Cells:
    c4 = constants(n_legs=4)
    return Cells(f"{c4['F'] * 1e6:.1f} µN = {c4['F'] / c4['weight']:.2f} m g")


@claim("static_takeoff_lift_2legs")
def _static_takeoff_lift(r: Inputs, e: Entry) -> Cells:
    c2 = constants(n_legs=2)
    lift_uN = (c2["F"] + c2["weight"]) * 1e6
    return Cells(f"{lift_uN:.2f} µN", close(lift_uN, e), {"one_claw_formula_uN": (c2["F"] / 2 + c2["weight"]) * 1e6})


@claim("static_threshold_2legs")
def _static_threshold_2legs(r: Inputs, e: Entry) -> Cells:
    q = constants(n_legs=2)["q_static"]
    return Cells(f"{q:.3f}", close(q, e))


@claim("static_threshold_4legs")
def _static_threshold_4legs(r: Inputs, e: Entry) -> Cells:
    q = constants(n_legs=4)["q_static"]
    return Cells(f"{q:.3f}", close(q, e))


@claim("lift_coefficient")
def _lift_coefficient(r: Inputs, e: Entry) -> Cells:
    cl = r["lift_coefficient"]
    vw = physics()["wingtip_speed"]
    sk = f"{cl['C_L_vw_2p7']:.3f} (V_w = {vw:g} m/s); {cl['C_L_vw_exact']:.3f} (V_w = Cω = {cl['vw_exact']:.3f} m/s)"
    return Cells(sk, close(cl["C_L_vw_2p7"], e))


@claim("wingbeat_period")
def _wingbeat_period(r: Inputs, e: Entry) -> Cells:
    c = constants()
    ms = c["period"] * 1e3
    return Cells(f"{ms:.3f} ms (1/{c['frequency']:g} Hz)", close(ms, e), {"frequency": c["frequency"], "period_ms": ms})


# --- drag ------------------------------------------------------------------------------------


@claim("air_drag_at_0p3")
def _air_drag(r: Inputs, e: Entry) -> Cells:
    d = r["drag"]
    a = d["at_0p3_uN"]
    return Cells(f"{a['air']:.2f} µN", close(a["air"], e), {"max_rel_err": d["core_check"]["max_rel_err"]})


@claim("capillary_drag_at_0p3")
def _capillary_drag(r: Inputs, e: Entry) -> Cells:
    a = r["drag"]["at_0p3_uN"]
    return Cells(f"{a['capillary']:.2f} µN", close(a["capillary"], e))


@claim("interfacial_drag_at_0p3")
def _interfacial_drag(r: Inputs, e: Entry) -> Cells:
    d = r["drag"]
    a = d["at_0p3_uN"]
    sk = (
        f"A + C = {a['air'] + a['capillary']:.1f} µN = {d['ratio_0p3_air_plus_capillary']:.2f}×; "
        f"with the claws' water drag W = {a['water']:.2f} µN: {a['interfacial']:.1f} µN = {d['ratio_0p3_interfacial']:.2f}×"
    )
    return Cells(sk, close(a["air"] + a["capillary"], e) + " for A + C")


@claim("drag_crossover_speed")
def _drag_crossover(r: Inputs, e: Entry) -> Cells:
    v = r["drag"]["crossover_speed"]
    return Cells(f"{v:.3f} m/s", close(v, e))


@claim("capillary_drag_onset")
def _capillary_onset(r: Inputs, e: Entry) -> Cells:
    return Cells(f"{r['drag']['c_min']:.2f} m/s (input; C > 0 only above it)")


# --- take-off lift and frequency (Figs 6C–E, S2, Discussion) ---------------------------------


def _optimal_frequency(r: Inputs, e: Entry) -> Cells:
    res = r[f"optimal_frequency_{int(e['legs'])}legs"]
    o, o2 = res["first_break"], res["t_to"]
    target = e["value"]
    sk = (
        f"first break: minimum lift q = {o['q_floor']:.2f} over f ∈ [{o['band_lo']:.1f}, {o['band_hi']:.1f}] Hz "
        f"(centre {o['band_centre']:.1f} Hz; all f within {o['tol']:g} of the floor: {qlist(list(o['band']), 16)}). "
        f"Sustained take-off (T_to): q = {o2['q_floor']:.2f} over [{o2['band_lo']:.1f}, {o2['band_hi']:.1f}] Hz "
        f"(all: {qlist(list(o2['band']), 8)})"
    )
    inside = o["band_lo"] <= target <= o["band_hi"]
    agree = (
        "agrees" if inside else "differs"
    ) + f" for the first break (band centre {100 * rel(o['band_centre'], target):+.0f} %)"
    return Cells(sk, agree, {"lift_for_weight": lift_for_weight(), "margin_beats": res["map"]["margin_beats"]})


claim("optimal_frequency_2legs")(_optimal_frequency)
claim("optimal_frequency_4legs")(_optimal_frequency)


@claim("takeoff_below_static_lift")
def _below_static_lift(r: Inputs, e: Entry) -> Cells:
    rows = [r["min_takeoff_lift_2legs"], r["min_takeoff_lift_4legs"]]
    f = frequency()
    sk = "; ".join(
        f"{int(x['legs'])} legs at {f:g} Hz: first break within {x['horizon_s']:g} s from q = {x['q_min_first_break']:.2f}, "
        f"airborne at {x['horizon_s']:g} s from q = {x['q_min_t_to']:.2f} (static {x['q_static']:.2f})"
        for x in rows
    )
    agree = ("agrees" if all(x["q_min_first_break"] < x["q_static"] for x in rows) else "differs") + " (meniscus break)"
    return Cells(sk, agree, {"lift_for_weight": lift_for_weight(), "r": physics()["r"]})


# --- kinematics (Fig 6B, Suppl. Sec. 1, Fig 7D) ----------------------------------------------


@claim("oscillation_amplitude")
def _oscillation_amplitude(r: Inputs, e: Entry) -> Cells:
    osc = r["oscillation"]
    sk = "per-wingbeat peak-to-peak at q = " + ", ".join(
        f"{q:g}: median {m:.0f}, max {x:.0f} µm" for q, m, x in zip(osc["q"], osc["median_um"], osc["max_um"])
    )
    sk += f" (2H = {osc['two_H_um']:.0f} µm)"
    ok = e["range"][0] <= max(osc["max_um"]) <= e["max_over_2H"] * osc["two_H_um"]
    return Cells(sk, "agrees" if ok else "differs")


@claim("oscillation_frequency")
def _oscillation_frequency(r: Inputs, e: Entry) -> Cells:
    osc, sym = r["oscillation"], r["oscillation_symmetric"]
    ratio = np.asarray(osc["dominant_hz"]) / frequency()
    sk = (
        "dominant frequency of y at q = "
        + ", ".join(f"{q:g}: {f:.0f} Hz" for q, f in zip(osc["q"], osc["dominant_hz"]))
        + "; oscillations per wingbeat "
        + ", ".join(f"{x:.2f}" for x in osc["oscillations_per_beat"])
    )
    ok = bool(np.all(np.abs(ratio - 1) < e["tolerance"]))
    agree = "agrees" if ok else f"differs (≈ f/{1 / float(np.median(ratio)):.1f})"
    fields = {
        "symmetric_hz": ", ".join(f"{f:.0f}" for f in sym["dominant_hz"]),
        "symmetric_um": ", ".join(f"{m:.0f}" for m in sym["median_um"]),
    }
    return Cells(sk, agree, fields)


def _grid(values: Any) -> str:
    return "{" + ", ".join(f"{v:g}" for v in sorted(set(np.asarray(values, dtype=float).tolist()))) + "}"


@claim("horizontal_displacement")
def _horizontal_displacement(r: Inputs, e: Entry) -> Cells:
    hz = r["horizontal_kinematics"]
    x = hz["x_mm"][~hz["broke"]]
    sk = f"{x.min():.1f}–{x.max():.1f} mm for q ∈ {_grid(hz['q'])}, p ∈ {_grid(hz['p'])} (from rest)"
    lo, hi = e["range"]
    return Cells(sk, "agrees" if x.min() <= hi and x.max() >= lo else "differs")


@claim("mean_horizontal_speed")
def _mean_horizontal_speed(r: Inputs, e: Entry) -> Cells:
    hz = r["horizontal_kinematics"]
    ok = ~hz["broke"]
    v, vt = hz["speed_last_beat"][ok], hz["speed_terminal"][ok]
    sk = (
        f"{v.min():.2f}–{v.max():.2f} m/s at {hz['duration'] * 1e3:.0f} ms, terminal {vt.min():.2f}–{vt.max():.2f} m/s "
        "(same grid)"
    )
    top = vt.max()
    agree = "agrees" if top >= e["agrees_from"] else ("partly (lower end)" if top >= e["range"][0] else "differs")
    return Cells(sk, agree)


@claim("fig6b_lift_vs_thrust")
def _fig6b(r: Inputs, e: Entry) -> Cells:
    lt = r["lift_thrust"]
    took = [f"{p:g}" for p, fb in zip(lt["p"], lt["first_break"]) if math.isfinite(fb)]
    stay = [f"{p:g}" for p, fb in zip(lt["p"], lt["first_break"]) if not math.isfinite(fb)]
    sk = (
        f"q√(1+p²) = {lt['total']:g}: breaks within {lt['duration'] * 1e3:.0f} ms for p = {', '.join(took)}; "
        f"stays for p = {', '.join(stay)}"
    )
    ok = took and stay and max(abs(float(x)) for x in took) < min(abs(float(x)) for x in stay)
    return Cells(sk, "agrees" if ok else "differs")


@claim("decoupling_validation")
def _decoupling(r: Inputs, e: Entry) -> Cells:
    dc = r["decoupling"]
    sk = (
        f"first break (wingbeats) at q = {dc['q']:g}, p = "
        + ", ".join(f"{p:g}" for p in dc["p"])
        + ": "
        + "; ".join(
            f"rtol {rt:g}: " + ", ".join(fmt(x, 4) for x in row) for rt, row in zip(dc["rtol"], dc["first_break_beats"])
        )
    )
    distinct = {fmt(x, 4) for row in dc["first_break_beats"] for x in row}
    return Cells(sk, "differs in the chaotic regime" if len(distinct) > 1 else "agrees")


@claim("fig7d_delay_plot")
def _fig7d(r: Inputs, e: Entry) -> Cells:
    dl = r["delay"]
    sk = (
        f"simulated q = {dl['q']:g}: corr(y(t), y(t+τ)) = {dl['corr_dense']:.2f}, strobe return map corr "
        f"{dl['corr_strobe']:.2f}, peak heights lag-1 corr {dl['corr_peaks']:.2f}"
    )
    return Cells(sk)
