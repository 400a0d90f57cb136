"""Figs 7A–D and Suppl. Sec. 4: bifurcation diagram, phase portraits and sensitivity, Lyapunov
exponents, delay plot."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from .. import analysis as an
from ..simulate import constants
from ._common import REGIME_COLOURS, Context, hlines, write


def _strobe_scatter(ax: Axes, b: an.Bifurcation, s: float = 0.6) -> None:
    for k, col in enumerate(REGIME_COLOURS):
        rows = np.flatnonzero(b["regime"] == k)
        if rows.size == 0:
            continue
        qq = np.repeat(b["q"][rows], b["y"].shape[1])
        yy = b["y"][rows].ravel()
        ok = np.isfinite(yy)
        ax.scatter(
            qq[ok],
            yy[ok],
            s=s,
            color=col,
            marker=".",
            linewidths=0,
            rasterized=True,
            label=f"{an.REGIMES[k]} ({rows.size})",
        )


def _slim(b: an.Bifurcation) -> dict[str, Any]:
    """A bifurcation scan for JSON: the strobe y/H (not ẏ or the contact flags)."""
    return {k: v for k, v in b.items() if k not in ("ydot", "attached")}


def fig_bifurcation(ctx: Context, out: Path) -> None:
    """Fig 7A: strobes vs q from rest, a close-up near q = 1, and from the water level."""
    b: an.Bifurcation = ctx.get("bifurcation")
    bz: an.Bifurcation = ctx.get("bifurcation_zoom")
    b0: an.Bifurcation = ctx.get("bifurcation_from_water_level")
    s, sz, s0 = an.regime_summary(b), an.regime_summary(bz), an.regime_summary(b0)
    c = constants(n_legs=b["legs"])
    fig, axes = plt.subplots(4, 1, figsize=(10, 14), gridspec_kw={"height_ratios": [3, 1.3, 2.2, 2.2]})
    ax = axes[0]
    _strobe_scatter(ax, b)
    hlines(ax)
    ax.axvline(c["q_static"], color="tab:red", ls=":", lw=1)
    ax.set_ylim(-1.6, 1.1)
    ax.set_xlim(b["q"][0], b["q"][-1])
    ax.set_ylabel("strobe y / H")
    ax.legend(loc="upper right", markerscale=25, fontsize=8)
    ax.set_title(
        f"Fig 7A: y at the start of each wingbeat, wingbeats {b['transient']}–{b['transient'] + b['record']} from rest "
        f"({b['legs']} legs, {c['frequency']:g} Hz, rtol {b['rtol']:g}); strobes before the first break",
        fontsize=10,
    )
    ax = axes[1]
    for k in (an.TAKEOFF_DELAYED, an.TAKEOFF_INSTANT):
        sel = b["regime"] == k
        ax.semilogy(b["q"][sel], b["first_break_beats"][sel], ".", color=REGIME_COLOURS[k], ms=3)
    ax.axvline(c["q_static"], color="tab:red", ls=":", lw=1)
    ax.axhline(b["instant_beats"], color="0.5", ls="--", lw=0.8)
    ax.set_xlim(b["q"][0], b["q"][-1])
    ax.set_ylabel("first break\n(wingbeats)")
    ax.set_xlabel("q = L / m g")
    ax = axes[2]
    _strobe_scatter(ax, bz, s=2.0)
    hlines(ax)
    wins = [(float(qv), int(pv)) for qv, pv in zip(bz["q"], bz["period"]) if pv > 1]
    if wins:
        ax.annotate(
            ", ".join(f"P{pv} at {qv:.4f}" for qv, pv in wins),
            (wins[0][0], -1.0),
            xytext=(wins[0][0] + 0.004, -1.45),
            fontsize=8,
            arrowprops={"arrowstyle": "->", "lw": 0.6},
        )
    ax.set_xlim(bz["q"][0], bz["q"][-1])
    ax.set_ylim(-1.6, 1.0)
    ax.set_ylabel("strobe y / H")
    ax.set_title(
        f"close-up near q = 1 (rtol {bz['rtol']:g}): rest up to q = {sz['q_periodic_max']:.4f}, "
        f"periodic windows at q = {', '.join(f'{x:.4f}' for x in sz['periodic_q_above_first_chaotic'][:6])}",
        fontsize=10,
    )
    ax.legend(loc="upper left", markerscale=8, fontsize=8)
    ax = axes[3]
    _strobe_scatter(ax, b0)
    hlines(ax)
    ax.set_xlim(b0["q"][0], b0["q"][-1])
    ax.set_ylim(-1.6, 1.1)
    ax.set_ylabel("strobe y / H")
    ax.set_xlabel("q = L / m g")
    ax.legend(loc="upper right", markerscale=25, fontsize=8)
    ap = s0["confined_approx_periodic_above_first_takeoff"].get("1", [])
    ax.set_title(
        "from y0 = 0 (water level): oscillations below q = 1; near-period-1 orbit (to 1 %) just below y = 0 for "
        f"{len(ap)} q in [{min(ap) if ap else math.nan:.2f}, {max(ap) if ap else math.nan:.2f}]",
        fontsize=10,
    )
    fig.tight_layout()
    bench = {
        "n_q": int(b["q"].size),
        "wingbeats_per_q": b["transient"] + b["record"],
        "rtol": b["rtol"],
        "simulate_batch_s": b["sim_elapsed_s"],
        "total_s": b["elapsed_s"],
        "threads": ctx.threads,
    }
    data = {"summary": s, "zoom_summary": sz, "y0_0_summary": s0, "benchmark": bench}
    data.update({"from_rest": _slim(b), "zoom": _slim(bz), "from_y0_0": _slim(b0)})
    write(out, "bifurcation", fig, data, digits=5)


def _phase_axes(ax: Axes, title: str) -> None:
    ax.axvline(-1, color="0.5", ls=":", lw=0.8)
    ax.axvline(0, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("y / H")
    ax.set_ylabel("ẏ / (2πfH)")
    ax.set_title(title, fontsize=9)


def fig_phase(ctx: Context, out: Path) -> None:
    """Figs 7B (phase portraits at q = 0.99 and 1.48) and 7C (sensitivity to the start)."""
    c = constants()
    h, period = c["H"], c["period"]
    ss: an.StartScan = ctx.get("start_scan")
    q99, q148 = ss["q"], an.paper_value("fig7b_chaotic_q1p48")["q"]
    start = an.orbit_start(ss, an.paper_value("fig7b_orbit_q0p99")["period"])
    y0_alt = 0.0 if start is None else start * h
    long = ss["beats"] - 16
    p99 = ctx.get("portrait_099", lambda: an.portrait(q99, y0=y0_alt, transient=long, beats=16, period_tol=ss["tol"]))
    p99r = ctx.get("portrait_099_rest", lambda: an.portrait(q99, transient=20, beats=4))
    tr, beats = (100, 30) if ctx.quick else (200, 80)
    p148 = ctx.get("portrait_148", lambda: an.portrait(q148, transient=tr, beats=beats))
    sens: an.Sensitivity = ctx.get("sensitivity")
    pair: an.TakeoffPair = ctx.get("takeoff_pair")
    fig, axes = plt.subplots(2, 2, figsize=(13, 10))
    ax = axes[0, 0]
    per = p99["period"] or "none ≤ 12"
    ax.plot(p99["y"], p99["ydot"], color="tab:blue", lw=0.9, label=f"from y0 = {y0_alt / h:.2f} H: strobe period {per}")
    ax.plot(p99["strobe_y"], p99["strobe_ydot"], "o", color="tab:blue", ms=4)
    ax.plot(p99r["y"], p99r["ydot"], "*", color="tab:red", ms=14, label="from rest: stays at rest (y = −H, ẏ = 0)")
    _phase_axes(
        ax,
        f"Fig 7B top: q = {q99:g}, wingbeats {long}–{ss['beats']}\nstrobe periods over "
        f"{ss['period_robust'].size} starts: {ss['histogram_robust']}",
    )
    ax.legend(fontsize=8, loc="lower left")
    ax = axes[0, 1]
    ax.plot(p148["y"], p148["ydot"], color="black", lw=0.4)
    ax.plot(p148["strobe_y"], p148["strobe_ydot"], ".", color="tab:orange", ms=4, label="wingbeat starts")
    _phase_axes(ax, f"Fig 7B bottom: q = {q148:g} from rest, {p148['strobe_y'].size - 1} wingbeats on the attractor")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    tb = (sens["t"] - sens["t"][0]) / period
    ax.plot(tb, sens["y_a"], color="tab:blue", lw=0.9, label="start A (on the attractor)")
    ax.plot(tb, sens["y_b"], color="tab:red", lw=0.9, ls="--", label=f"start B = A + {sens['delta']:g} H")
    hlines(ax)
    ax.set_xlabel("wingbeats")
    ax.set_ylabel("y / H")
    ax2 = ax.twinx()
    ax2.semilogy(tb, np.where(sens["separation"] > 0, sens["separation"], np.nan), color="0.4", lw=0.8)
    ax2.set_ylabel("scaled separation", color="0.4")
    ax.set_title(
        f"Fig 7C (i): q = {sens['q']:g}, separation grows at {sens['growth_rate']:.0f} /s; neither takes off",
        fontsize=9,
    )
    ax.legend(fontsize=8, loc="upper left")
    ax = axes[1, 1]
    if pair["found"]:
        tp = pair["t"] / period
        ya = np.where(pair["y_a"] < 6, pair["y_a"], np.nan)
        fate = "re-lands" if pair["relanded_a"] else "flies off"
        brk = pair["first_break_b"]
        fate_b = f"breaks at {brk / period:.1f}" if math.isfinite(brk) else f"no break in {pair['beats']} wingbeats"
        label_a = (
            f"y0 = {pair['start_a'][0] / h:.6f} H: breaks at {pair['first_break_a'] / period:.1f} wingbeats, {fate}"
        )
        ax.plot(tp, ya, color="tab:blue", lw=0.9, label=label_a)
        ax.plot(tp, pair["y_b"], color="tab:red", lw=0.9, ls="--", label=f"y0 + {pair['delta']:g} H: " + fate_b)
        hlines(ax)
        ax.set_ylim(-1.6, 6)
        ax.legend(fontsize=8, loc="upper left")
    ax.set_xlabel("wingbeats")
    ax.set_ylabel("y / H")
    ax.set_title(
        f"Fig 7C (ii): q = {pair['q']:g} (delayed take-off band), two starts {pair['delta']:g} H apart", fontsize=9
    )
    fig.tight_layout()
    lift_uN = an.paper_value("fig7c_lift_137uN")["lift_uN"]
    data = {
        "start_scan": ss,
        "portrait_q0.99": p99,
        "portrait_q0.99_rest": p99r,
        "portrait_q1.48": p148,
        "sensitivity_q1.48": sens,
        "takeoff_pair": pair,
        "attractor_q1.48_4legs": ctx.get("attractor_height_4legs"),
        "attractor_q1.48_2legs": ctx.get("attractor_height_2legs"),
        "fig7c_L_137uN_q": lift_uN / 1e6 / c["weight"],
    }
    write(out, "phase", fig, data)


def fig_lyapunov(ctx: Context, out: Path) -> None:
    """Suppl. Sec. 4: the largest Lyapunov exponent vs q, coloured by the bifurcation class."""
    ly: an.LyapunovScan = ctx.get("lyapunov")
    b: an.Bifurcation = ctx.get("bifurcation")
    sad = ctx.get("saddle_time")
    q, ex = ly["q"], ly["exponent"]
    cls = an.bifurcation_classes(ly, b)
    fig, ax = plt.subplots(figsize=(10, 5.5))
    fin = np.isfinite(ex)
    ax.axhline(0, color="0.4", lw=0.8)
    for k, col in enumerate(REGIME_COLOURS):
        sel = fin & (cls == k)
        label = f"bifurcation class: {an.REGIMES[k]}"
        ax.plot(q[sel & ~ly["broke"]], ex[sel & ~ly["broke"]], "o", color=col, ms=4, label=label)
        ax.plot(q[sel & ly["broke"]], ex[sel & ly["broke"]], "o", mfc="none", color=col, ms=5)
    lo = min(-50.0, float(np.nanmin(ex[fin])) - 20 if fin.any() else -50.0)
    hi = float(np.nanmax(ex[fin])) + 30 if fin.any() else 100.0
    ninf = ex == -np.inf
    ax.plot(
        q[ninf], np.full(int(ninf.sum()), lo + 8), "v", color="tab:blue", ms=5, label="−∞: superstable (rest on y = −H)"
    )
    nan = np.isnan(ex)
    ax.plot(q[nan], np.full(int(nan.sum()), hi - 8), "x", color="tab:red", ms=5, label="took off in the transient")
    ax.set_ylim(lo, hi)
    ax.set_xlabel("q = L / m g")
    ax.set_ylabel("largest Lyapunov exponent (1/s)")
    txt = "Suppl. Sec. 4 claims chaos wherever −H ≤ y < 0 is visited.\nTime spent in −H ≤ y < 0 (on y = −H) and exponent:\n"
    txt += "\n".join(
        f"  q = {x['q']:g}: {100 * x['saddle_region']:.0f} % ({100 * x['on_minus_H']:.0f} %), λ = "
        + ("−∞" if x["exponent"] == -np.inf else f"{x['exponent']:.0f} /s")
        for x in sad
    )
    ax.text(
        0.99, 0.03, txt, transform=ax.transAxes, fontsize=8, ha="right", va="bottom", bbox={"fc": "white", "ec": "0.7"}
    )
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(
        f"Largest Lyapunov exponent (two trajectories, d0 = {ly['d0']:g}, {ly['n_beats']} wingbeats after "
        f"{ly['transient']}, rtol {ly['rtol']:g}); hollow: took off while averaging",
        fontsize=9,
    )
    fig.tight_layout()
    summary = an.lyapunov_summary(ly, b)
    write(out, "lyapunov", fig, {"summary": summary, "lyapunov": ly, "class_from_bifurcation": cls, "saddle_time": sad})


def fig_delay(ctx: Context, out: Path) -> None:
    """Fig 7D analogue: the simulated delay plot and the stroboscopic return map."""
    d1: an.DelayPlot = ctx.get("delay")
    d2: an.DelayPlot = ctx.get("delay_2p5", lambda: an.delay_plot(2.5, beats=40 if ctx.quick else 120))
    b: an.Bifurcation = ctx.get("bifurcation")
    fig, axes = plt.subplots(1, 2, figsize=(13, 6))
    ax = axes[0]
    for d, col in ((d1, "black"), (d2, "tab:orange")):
        label = f"q = {d['q']:g}: corr {d['corr_dense']:.2f} ({d['samples_per_beat']} samples / wingbeat)"
        ax.plot(d["y"], d["y_delayed"], ".", color=col, ms=1.5, alpha=0.6, label=label)
    ax.plot([-1.6, 1.0], [-1.6, 1.0], color="0.6", lw=0.6)
    ax.set_xlabel("y(t) / H")
    ax.set_ylabel("y(t + τ) / H,  τ = 1 wingbeat")
    ax.set_title("Fig 7D analogue: simulated y against itself one wingbeat later", fontsize=10)
    ax.legend(fontsize=8, markerscale=6)
    ax = axes[1]
    for qv, col in ((d1["q"], "black"), (d2["q"], "tab:orange")):
        i = int(np.argmin(np.abs(b["q"] - qv)))
        y = b["y"][i]
        ok = np.isfinite(y[:-1]) & np.isfinite(y[1:])
        ax.plot(
            y[:-1][ok], y[1:][ok], ".", color=col, ms=3, label=f"q = {b['q'][i]:.3f}: strobes, {int(ok.sum())} pairs"
        )
    ax.set_xlabel("y_k / H (start of wingbeat k)")
    ax.set_ylabel("y_(k+1) / H")
    ax.set_title("stroboscopic return map", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    write(out, "delay", fig, {"q1.48": d1, "q2.5": d2})
