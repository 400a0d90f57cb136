"""The reproduction table's rows on Fig 7 (regimes, orbits, sensitivity) and Suppl. Sec. 4
(Lyapunov exponents); see :mod:`skimmer.analysis.claims`."""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..simulate import constants
from ._common import first, lift_for_weight, model_constants, physics
from .bifurcation import CHAOTIC, PERIODIC, REGIMES, regime_summary
from .claims import Cells, Entry, Inputs, claim, qlist, rel
from .lyapunov import lyapunov_summary
from .table_inputs import PERIOD3_Q


def _none_to_nan(x: Optional[float]) -> float:
    return math.nan if x is None else x


# --- regimes (Fig 7A) ------------------------------------------------------------------------


@claim("periodic_regime")
def _periodic_regime(r: Inputs, e: Entry) -> Cells:
    sz = regime_summary(r["bifurcation_zoom"])
    lo, hi = e["range"]
    ok = lo <= sz["q_periodic_max"] <= hi
    sk = f"from rest: rests on y = −H (period 1, ẏ = 0) up to q = {sz['q_periodic_max']:.4f}"
    return Cells(sk, "agrees (the periodic orbit is the rest)" if ok else "differs")


@claim("period3_windows")
def _period3_windows(r: Inputs, e: Entry) -> Cells:
    bz = r["bifurcation_zoom"]
    sz = regime_summary(bz)
    lo, hi = e["range"]
    p3 = [x for x in sz["period3_q"] if lo <= x <= hi]
    win = [
        f"P{int(bz['period'][i])} at {bz['q'][i]:.4f}"
        for i in range(bz["q"].size)
        if bz["regime"][i] == PERIODIC and bz["q"][i] > sz["q_first_chaotic"]
    ]
    amp = {round(x["q"], 4): x["amplitude_H"] for x in r["saddle_time"]}
    a = amp.get(round(PERIOD3_Q, 4))
    orbit = (
        f"The period-3 orbit hops {a:.1e} H ({a * constants()['H'] * 1e9:.0f} nm) on y = −H and coexists with the "
        "chaotic attractor (at rtol 1e-8 the transient lands on the latter)"
        if a is not None
        else ""
    )
    sk = (
        f"period 3 at q = {qlist(p3) if p3 else 'none found'} (grid {bz['q'][1] - bz['q'][0]:.1e}, rtol {bz['rtol']:g})"
    )
    fields = {
        "q_first_chaotic": sz["q_first_chaotic"],
        "windows": ", ".join(win) or "none",
        "q_max": bz["q"][-1],
        "period3_orbit": orbit,
    }
    return Cells(sk, "agrees" if p3 else "differs", fields)


@claim("chaotic_belt")
def _chaotic_belt(r: Inputs, e: Entry) -> Cells:
    b = r["bifurcation"]
    s, sz = regime_summary(b), regime_summary(r["bifurcation_zoom"])
    lo, hi = e["range"]
    edge = rel(s["q_first_takeoff"], hi)
    sk = (
        f"aperiodic and attached from q = {s['q_first_chaotic']:.3f} to the first take-off at "
        f"q = {s['q_first_takeoff']:.3f}; {100 * s['chaotic_fraction_1p1_2p8']:.0f} % of attached q in "
        f"[{lo:g}, {hi:g}] aperiodic"
    )
    agree = ("agrees" if abs(edge) < e["tolerance"] else "differs") + f" (upper edge {100 * edge:+.0f} %)"
    return Cells(sk, agree, {"horizon": b["transient"] + b["record"], "q_onset": sz["q_first_chaotic"]})


@claim("delayed_takeoff")
def _delayed_takeoff(r: Inputs, e: Entry) -> Cells:
    b = r["bifurcation"]
    s = regime_summary(b)
    frac = s["takeoff_fraction_2p8_qstatic"]
    sk = (
        f"{100 * frac:.0f} % of q in [2.8, {model_constants(b['legs'])['q_static']:.2f}] break within "
        f"{b['transient'] + b['record']} wingbeats; still attached: q = {qlist(s['confined_q_above_first_takeoff'], 6)}"
    )
    return Cells(sk, "agrees" if frac > e["min_fraction"] else "partly", {"lift_for_weight": lift_for_weight()})


@claim("periodic_confined_regime")
def _periodic_confined(r: Inputs, e: Entry) -> Cells:
    b = r["bifurcation"]
    s, s0 = regime_summary(b), regime_summary(r["bifurcation_from_water_level"])
    ap0 = s0["confined_approx_periodic_above_first_takeoff"].get("1", [])
    apr = s["confined_approx_periodic_above_first_takeoff"].get("1", [])
    sk = (
        f"from rest: periodic (to {b['period_tol']:g}) above the first take-off: "
        f"{qlist(s['confined_periodic_q_above_first_takeoff']) or 'none'}; "
        f"period 1 to {b['period_tol_approx']:g}: {qlist(apr, 5) or 'none'}. "
        f"From y0 = 0 (water level): {len(ap0)} q values in [{min(ap0) if ap0 else math.nan:.2f}, "
        f"{max(ap0) if ap0 else math.nan:.2f}] stay on a weakly damped near-period-1 orbit just below y = 0"
    )
    return Cells(sk, "partly" if ap0 or apr else "differs")


@claim("instant_takeoff")
def _instant_takeoff(r: Inputs, e: Entry) -> Cells:
    b = r["bifurcation"]
    s = regime_summary(b)
    err = rel(s["q_instant_min"], model_constants(b["legs"])["q_static"])
    agree = f"agrees (at the static threshold, {100 * err:+.1f} %)" if abs(err) < e["tolerance"] else "differs"
    return Cells(f"break within {b['instant_beats']:g} wingbeats for q ≥ {s['q_instant_min']:.3f}", agree)


# --- orbits and sensitivity (Figs 7B, 7C) ----------------------------------------------------


@claim("fig7b_orbit_q0p99")
def _fig7b_orbit(r: Inputs, e: Entry) -> Cells:
    ss = r["start_scan"]
    hr = ss["histogram_robust"]
    period = int(e["period"])
    n_paper = hr.get(str(period), 0)
    top = max(((k, v) for k, v in hr.items() if k != "0"), key=lambda kv: kv[1], default=("0", 0))
    sk = (
        f"from rest: the rest point (period 1); from {len(ss['y0'])} starts y0 ∈ [−1.2H, 0.95H], ẏ0 = 0: "
        f"strobe periods {hr} (0 = none ≤ 12 to {ss['tol']:g} over wingbeats {ss['beats'] - ss['window']}–"
        f"{ss['beats']}); most common: period {top[0]} ({top[1]} starts)"
    )
    agree = "agrees" if n_paper and n_paper >= top[1] else ("partly" if n_paper else "differs")
    return Cells(sk, agree, {"tol": ss["tol"], "period": period, "raw_count": ss["histogram"].get(str(period), 0)})


@claim("fig7b_chaotic_q1p48")
def _fig7b_chaotic(r: Inputs, e: Entry) -> Cells:
    ly, b = r["lyapunov"], r["bifurcation"]
    exponent = float(np.interp(e["q"], ly["q"], ly["exponent"]))
    i = int(np.argmin(np.abs(b["q"] - e["q"])))
    sk = (
        f"{REGIMES[int(b['regime'][i])]} at q = {b['q'][i]:.3f}; largest Lyapunov exponent ≈ {exponent:.0f} /s "
        "(interpolated)"
    )
    return Cells(sk, "agrees" if b["regime"][i] == CHAOTIC and exponent > 0 else "differs")


@claim("fig7c_lift_137uN")
def _fig7c_lift(r: Inputs, e: Entry) -> Cells:
    c, p = constants(), physics()
    w, period = c["weight"], c["period"]
    lift, q = e["lift_uN"] / 1e6, e["q"]
    sk = (
        f"{e['lift_uN']:g} µN / m g = {lift / w:.2f} (m = {p['mass'] * 1e6:g} mg); q = {q:g} is L = {q * w * 1e6:.1f} µN; "
        f"q = {lift / w:.2f} breaks at t = {first(r['fig7c_lift_4legs']['takeoff_times']) / period:.2f} wingbeats "
        f"(4 legs), {first(r['fig7c_lift_2legs']['takeoff_times']) / period:.2f} (2 legs)"
    )
    return Cells(sk, None, {"lift_uN": e["lift_uN"], "q": q, "mass_mg": lift / q / p["gravity"] * 1e6})


@claim("fig7c_nearby_starts")
def _fig7c_nearby_starts(r: Inputs, e: Entry) -> Cells:
    sens, pair = r["sensitivity"], r["takeoff_pair"]
    a4, a2 = r["attractor_height_4legs"], r["attractor_height_2legs"]
    period = constants()["period"]
    if pair["found"]:
        fate = " and re-lands" if pair["relanded_a"] else " and flies off"
        found = (
            f"at q = {pair['q']:.1f} two starts {pair['delta']:g} H apart: one breaks at "
            f"{pair['first_break_a'] / period:.1f} wingbeats{fate}, the other stays on the water for all {pair['beats']}"
        )
    else:
        found = "no take-off pair found"
    sk = (
        f"q = {sens['q']:g}: separation grows at {sens['growth_rate']:.0f} /s but neither can take off (attractor "
        f"y/H ∈ [{a4['y_min']:.2f}, {a4['y_max']:.2f}], 2 legs [{a2['y_min']:.2f}, {a2['y_max']:.2f}]); " + found
    )
    return Cells(sk, "partly" if pair["found"] else "differs")


# --- Lyapunov exponents (Suppl. Sec. 4) ------------------------------------------------------


@claim("lyapunov_signs")
def _lyapunov_signs(r: Inputs, e: Entry) -> Cells:
    ly = r["lyapunov"]
    q, ex = ly["q"], ly["exponent"]
    summary = lyapunov_summary(ly, r["bifurcation"])
    finite = ex != -np.inf
    q_rest = q[np.flatnonzero(finite)[0] - 1] if np.any(finite) else math.nan
    saddle = {round(x["q"], 4): x for x in r["saddle_time"]}.get(round(PERIOD3_Q, 4))
    sk = (
        f"largest exponent −∞ (superstable rest) for q ≤ {q_rest:.3f}; "
        f"> 0 for {100 * _none_to_nan(summary['chaotic_with_positive_exponent']):.0f} % of aperiodic q "
        f"(median {_none_to_nan(summary['median_exponent_1p1_2p5']):.0f} /s over q ∈ [1.1, 2.5]); "
        f"≤ 0 or −∞ for {100 * _none_to_nan(summary['periodic_with_nonpositive_exponent']):.0f} % of periodic q"
    )
    if saddle:
        sk += (
            f"; q = {saddle['q']:g} (period 3) spends {100 * saddle['saddle_region']:.0f} % of its time in "
            f"−H ≤ y < 0 with exponent {saddle['exponent']:.0f} /s"
        )
    return Cells(sk)
