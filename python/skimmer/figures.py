"""The paper's Figs 6–7 and S2 from skimmer, and the README reproduction table.

    python -m skimmer.figures <name>|all --out DIR [--quick] [--threads N]

``name`` is one of ``drag``, ``lift_thrust``, ``takeoff_maps``, ``bifurcation``, ``phase``,
``lyapunov``, ``delay`` (each writes ``DIR/<name>.png`` and ``DIR/<name>.json``, the numbers
drawn) or ``table`` (``DIR/table.md`` and ``DIR/table.json``). ``all`` does every one, computing
each shared analysis once. ``--quick`` uses coarse grids (seconds; for tests). The numbers come
from :mod:`skimmer.analysis`; a figure and the table read the same calls.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Optional

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap, LogNorm  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from . import analysis as an  # noqa: E402
from .simulate import constants  # noqa: E402

FIGURES: tuple[str, ...] = ("drag", "lift_thrust", "takeoff_maps", "bifurcation", "phase", "lyapunov", "delay")
NAMES: tuple[str, ...] = FIGURES + ("table",)
REGIME_COLOURS: tuple[str, ...] = ("tab:blue", "black", "tab:orange", "tab:red")


class Context:
    """Settings and the analyses computed so far (shared between figures and the table)."""

    def __init__(self, quick: bool, threads: Optional[int]) -> None:
        self.quick = quick
        self.threads = threads
        self.cache: dict[str, Any] = {}

    def get(self, key: str, make: Optional[Callable[[], Any]] = None) -> Any:
        """The analysis ``key``: a reproduction-table input (``analysis.TABLE_KEYS``) unless
        ``make`` builds a figure-only one."""
        if key not in self.cache:
            self.cache[key] = make() if make is not None else an.table_input(key, self.quick, self.threads)
        return self.cache[key]


# ---------------------------------------------------------------------------------------------
# JSON


def jsonable(obj: Any, digits: int = 7) -> Any:
    """Plain JSON values: arrays to lists, floats to ``digits`` significant digits, NaN to
    ``null`` and ±inf to the strings ``"inf"``/``"-inf"``."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, digits) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), digits)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if math.isnan(x):
            return None
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return float(f"{x:.{digits}g}")
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)


def _write(out: Path, name: str, fig: Figure, data: dict[str, Any], digits: int = 7) -> None:
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / f"{name}.png", dpi=110)
    plt.close(fig)
    (out / f"{name}.json").write_text(json.dumps(jsonable(data, digits), indent=None, separators=(",", ":"), ensure_ascii=False) + "\n")


def _hlines(ax: Axes, h: float = 1.0) -> None:
    for v, ls in ((h, ":"), (0.0, "--"), (-h, ":")):
        ax.axhline(v, color="0.5", lw=0.8, ls=ls)


# ---------------------------------------------------------------------------------------------
# 1. Drag (Fig 6A)


def fig_drag(ctx: Context, out: Path) -> None:
    d: an.DragCurves = ctx.get("drag")
    v = d["speed"]
    uN = 1e6
    fig, ax = plt.subplots(figsize=(7.5, 5))
    ax.plot(v, d["airborne"] * uN, color="black", lw=2, label="airborne: air drag A")
    ax.plot(v, d["interfacial"] * uN, color="tab:blue", lw=2, label="interfacial: A + W + C")
    ax.fill_between(v, (d["air"] + d["water"]) * uN, d["interfacial"] * uN, color="tab:pink", alpha=0.35,
                    label="capillary–gravity wave drag C")
    ax.plot(v, d["capillary"] * uN, color="tab:pink", lw=1.2, ls="--", label="C alone")
    ax.plot(v, d["water"] * uN, color="0.45", lw=1.0, ls="-.", label="water drag on the claws W")
    ax.axvline(d["c_min"], color="tab:green", ls=":", lw=1.2)
    ax.text(d["c_min"], 0.45 * float(np.max(d["interfacial"])) * uN, f" c_min = {d['c_min']:.2f} m/s", color="tab:green")
    vc = d["crossover_speed"]
    ac = float(an.model_md_drag(np.array([vc]), d["legs"])["air"][0]) * uN
    ax.plot([vc], [ac], "o", color="tab:red", ms=7, zorder=5)
    ax.annotate(f"A = C at {vc:.2f} m/s", (vc, ac), xytext=(vc - 0.75, ac + 55), arrowprops={"arrowstyle": "->"})
    a3 = d["at_0p3_uN"]
    ax.plot([0.3, 0.3], [a3["air"], a3["air"] + a3["capillary"]], "s", color="tab:purple", ms=5)
    ax.annotate(f"0.3 m/s: A = {a3['air']:.1f}, C = {a3['capillary']:.1f},\nA + C = {a3['air'] + a3['capillary']:.1f} µN "
                f"({d['ratio_0p3_air_plus_capillary']:.1f}× A); W = {a3['water']:.1f} µN",
                (0.3, a3["air"] + a3["capillary"]), xytext=(0.45, 150), arrowprops={"arrowstyle": "->"}, fontsize=9)
    ax.set_xlabel("speed ẋ (m/s)")
    ax.set_ylabel("drag (µN)")
    ax.set_xlim(0, v[-1])
    ax.set_ylim(0, None)
    ax.set_title(f"Fig 6A: drag vs speed ({d['legs']} legs; MODEL.md formulas, checked against the core "
                 f"to {d['core_check']['max_rel_err']:.0e})", fontsize=10)
    ax.legend(loc="upper left", fontsize=9)
    fig.tight_layout()
    _write(out, "drag", fig, dict(d))


# ---------------------------------------------------------------------------------------------
# 2. Lift vs thrust (Fig 6B)


def fig_lift_thrust(ctx: Context, out: Path) -> None:
    r: an.LiftThrust = ctx.get("lift_thrust")
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7.5), sharex=True)
    cmap = plt.get_cmap("viridis")
    n = r["p"].size
    ms = r["t"] * 1e3
    for i in range(n):
        col = cmap(i / max(n - 1, 1))
        fb = r["first_break"][i]
        tag = f"p = {r['p'][i]:g} (q = {r['q'][i]:.2f})" + (f", breaks {fb * 1e3:.0f} ms" if math.isfinite(fb) else ", stays")
        ax1.plot(ms, r["x"][i] * 1e3, color=col, lw=1.4, label=tag)
        ax2.plot(ms, r["y"][i] * 1e3, color=col, lw=1.2)
        if math.isfinite(fb):
            ax2.plot([fb * 1e3], [constants()["H"] * 1e3], "o", color=col, ms=5)
    h = constants()["H"] * 1e3
    ax2.axhline(h, color="0.4", ls=":", lw=1)
    ax2.axhline(0, color="0.4", ls="--", lw=1)
    ax2.axhline(-h, color="0.4", ls=":", lw=0.8)
    ax2.set_ylim(-0.5, 3.0)
    ax1.set_ylabel("x (mm)")
    ax2.set_ylabel("y at the claw (mm)")
    ax2.set_xlabel("t (ms)")
    ax1.legend(fontsize=8, ncol=2)
    ax1.set_title(f"Fig 6B: constant total wing force q√(1+p²) = {r['total']:g} m g, {r['legs']} legs, 116 Hz, from rest\n"
                  "dotted: +H (meniscus breaks), dashed: water level; dots: first break", fontsize=10)
    fig.tight_layout()
    _write(out, "lift_thrust", fig, dict(r))


# ---------------------------------------------------------------------------------------------
# 3. Take-off maps (Figs 6C–E, S2A–C)


def _map_grids(quick: bool, legs: int) -> dict[str, np.ndarray]:
    qs = constants(n_legs=legs)["q_static"]
    if quick:
        return {"q": np.linspace(0.8, qs + 1.0, 12), "f": np.array([20.0, 40.0, 60.0, 90.0, 116.0, 200.0]),
                "r": np.linspace(0.0, 1.0, 5), "phi": np.linspace(0.0, 2 * math.pi, 6, endpoint=False)}
    return {"q": np.round(np.arange(0.5, qs + 1.5 + 1e-9, 0.05), 4), "f": np.arange(10.0, 250.0 + 1e-9, 5.0),
            "r": np.round(np.arange(0.0, 1.0 + 1e-9, 0.025), 4), "phi": np.linspace(0.0, 2 * math.pi, 48, endpoint=False)}


def fig_takeoff_maps(ctx: Context, out: Path) -> None:
    maps: dict[str, an.TakeoffMap] = {}
    for legs in (2, 4):
        g = _map_grids(ctx.quick, legs)
        for param in ("f", "r", "phi"):
            key = f"map_{param}_{legs}"
            maps[key] = ctx.get(key, lambda p=param, g=g, legs=legs: an.takeoff_map(p, g["q"], g[p], legs=legs, threads=ctx.threads))  # type: ignore[misc]
    opt = {2: ctx.get("opt2"), 4: ctx.get("opt4")}
    fig, axes = plt.subplots(4, 3, figsize=(15, 17))
    norm = LogNorm(vmin=5.0, vmax=1000.0)
    cmap = plt.get_cmap("viridis_r").with_extremes(bad="0.85")
    labels = {"f": "wingbeat frequency f (Hz)", "r": "upstroke/downstroke ratio r", "phi": "initial stroke phase φ (rad)"}
    mesh = None
    for row, (legs, kind) in enumerate(((2, "first_break"), (2, "t_to"), (4, "first_break"), (4, "t_to"))):
        for col, param in enumerate(("f", "r", "phi")):
            m = maps[f"map_{param}_{legs}"]
            ax = axes[row, col]
            z = (m["first_break"] if kind == "first_break" else m["t_to"]) * 1e3
            mesh = ax.pcolormesh(m["values"], m["q"], np.ma.masked_invalid(z), norm=norm, cmap=cmap, shading="nearest")
            ax.axhline(m["q_static"], color="white", ls=":", lw=1.5)
            ax.axvline(m["default"], color="white", ls=":", lw=1.5)
            if param == "f":
                o = opt[legs][kind]
                if math.isfinite(o["band_lo"]):
                    ax.plot([o["band_lo"], o["band_hi"]], [o["q_floor"]] * 2, color="tab:red", lw=4, solid_capstyle="butt")
                    span = f"{o['band_lo']:.0f}–{o['band_hi']:.0f} Hz" if o["band_hi"] > o["band_lo"] else f"{o['band_lo']:.0f} Hz"
                    ax.annotate(f"min-lift band {span} (q = {o['q_floor']:.2f})", (o["band_hi"], o["q_floor"]),
                                xytext=(o["band_hi"] + 20, o["q_floor"] - 0.3 if o["q_floor"] > 0.9 else 0.6), color="tab:red", fontsize=9)
            ax.set_xlabel(labels[param])
            ax.set_ylabel("q = L / m g")
            which = "first meniscus break" if kind == "first_break" else "T_to (last break ≤ 1 s, then airborne ≥ 20 wingbeats)"
            fig_ref = {2: {"f": "6C", "r": "6D", "phi": "6E"}, 4: {"f": "S2A", "r": "S2B", "phi": "S2C"}}[legs][param]
            ax.set_title(f"Fig {fig_ref}: {legs} legs, {which}", fontsize=10)
    assert mesh is not None
    fig.subplots_adjust(left=0.05, right=0.88, top=0.95, bottom=0.04, hspace=0.3, wspace=0.22)
    cb = fig.colorbar(mesh, cax=fig.add_axes((0.905, 0.3, 0.015, 0.4)))
    cb.set_label("take-off time (ms); grey: none within 1 s (T_to: or not airborne 20 wingbeats later)")
    fig.suptitle("Take-off time from rest within a 1 s horizon (white dotted: static threshold q_static and the default f = 116 Hz, r = 0.15, φ = π/2)",
                 fontsize=11)
    data: dict[str, Any] = {"maps": maps, "horizon_s": 1.0,
                            "takeoff_definition": "first_break = first meniscus break within the horizon; t_to = the paper's T_to "
                                                          "(last break within the horizon, counted when the claw stays airborne for 20 more wingbeats)"}
    for legs in (2, 4):
        o = dict(opt[legs])
        data[f"optimal_{legs}legs"] = {k: v for k, v in o.items() if k != "map"}
        data[f"optimal_{legs}legs_map"] = o["map"]
    _write(out, "takeoff_maps", fig, data)


# ---------------------------------------------------------------------------------------------
# 4. Bifurcation (Fig 7A)


def _strobe_scatter(ax: Axes, b: an.Bifurcation, s: float = 0.6) -> None:
    for k, col in enumerate(REGIME_COLOURS):
        rows = np.flatnonzero(b["regime"] == k)
        if rows.size == 0:
            continue
        qq = np.repeat(b["q"][rows], b["y"].shape[1])
        yy = b["y"][rows].ravel()
        ok = np.isfinite(yy)
        ax.scatter(qq[ok], yy[ok], s=s, color=col, marker=".", linewidths=0, rasterized=True,
                   label=f"{an.REGIMES[k]} ({rows.size})")


def fig_bifurcation(ctx: Context, out: Path) -> None:
    b: an.Bifurcation = ctx.get("bif")
    bz: an.Bifurcation = ctx.get("bif_zoom")
    b0: an.Bifurcation = ctx.get("bif_y0")
    s, sz, s0 = an.regime_summary(b), an.regime_summary(bz), an.regime_summary(b0)
    fig, axes = plt.subplots(4, 1, figsize=(10, 14), gridspec_kw={"height_ratios": [3, 1.3, 2.2, 2.2]})
    ax = axes[0]
    _strobe_scatter(ax, b)
    _hlines(ax)
    ax.axvline(constants()["q_static"], color="tab:red", ls=":", lw=1)
    ax.set_ylim(-1.6, 1.1)
    ax.set_xlim(b["q"][0], b["q"][-1])
    ax.set_ylabel("strobe y / H")
    ax.legend(loc="upper right", markerscale=25, fontsize=8)
    ax.set_title(f"Fig 7A: y at the start of each wingbeat, wingbeats {b['transient']}–{b['transient'] + b['record']} from rest "
                 f"(4 legs, 116 Hz, rtol {b['rtol']:g}); strobes before the first break", fontsize=10)
    ax = axes[1]
    for k in (an.TAKEOFF_DELAYED, an.TAKEOFF_INSTANT):
        sel = b["regime"] == k
        ax.semilogy(b["q"][sel], b["first_break_beats"][sel], ".", color=REGIME_COLOURS[k], ms=3)
    ax.axvline(constants()["q_static"], color="tab:red", ls=":", lw=1)
    ax.axhline(b["instant_beats"], color="0.5", ls="--", lw=0.8)
    ax.set_xlim(b["q"][0], b["q"][-1])
    ax.set_ylabel("first break\n(wingbeats)")
    ax.set_xlabel("q = L / m g")
    ax = axes[2]
    _strobe_scatter(ax, bz, s=2.0)
    _hlines(ax)
    wins = [(float(qv), int(pv)) for qv, pv in zip(bz["q"], bz["period"]) if pv > 1]
    if wins:
        ax.annotate(", ".join(f"P{pv} at {qv:.4f}" for qv, pv in wins), (wins[0][0], -1.0), xytext=(wins[0][0] + 0.004, -1.45), fontsize=8,
                    arrowprops={"arrowstyle": "->", "lw": 0.6})
    ax.set_xlim(bz["q"][0], bz["q"][-1])
    ax.set_ylim(-1.6, 1.0)
    ax.set_ylabel("strobe y / H")
    ax.set_title(f"close-up near q = 1 (rtol {bz['rtol']:g}): rest up to q = {sz['q_periodic_max']:.4f}, "
                 f"periodic windows at q = {', '.join(f'{x:.4f}' for x in sz['periodic_q_above_first_chaotic'][:6])}", fontsize=10)
    ax.legend(loc="upper left", markerscale=8, fontsize=8)
    ax = axes[3]
    _strobe_scatter(ax, b0)
    _hlines(ax)
    ax.set_xlim(b0["q"][0], b0["q"][-1])
    ax.set_ylim(-1.6, 1.1)
    ax.set_ylabel("strobe y / H")
    ax.set_xlabel("q = L / m g")
    ax.legend(loc="upper right", markerscale=25, fontsize=8)
    ap = s0["confined_approx_periodic_above_first_takeoff"].get("1", [])
    ax.set_title("from y0 = 0 (water level): oscillations below q = 1; "
                 f"near-period-1 orbit (to 1 %) just below y = 0 for {len(ap)} q in [{min(ap) if ap else math.nan:.2f}, {max(ap) if ap else math.nan:.2f}]", fontsize=10)
    fig.tight_layout()
    data = {"summary": s, "zoom_summary": sz, "y0_0_summary": s0, "benchmark": {
        "n_q": int(b["q"].size), "wingbeats_per_q": b["transient"] + b["record"], "rtol": b["rtol"],
        "simulate_batch_s": b["sim_elapsed_s"], "total_s": b["elapsed_s"], "threads": ctx.threads},
        "from_rest": _slim(b), "zoom": _slim(bz), "from_y0_0": _slim(b0)}
    _write(out, "bifurcation", fig, data, digits=5)


def _slim(b: an.Bifurcation) -> dict[str, Any]:
    """A bifurcation scan for JSON: the strobe y/H (not ẏ or the contact flags)."""
    return {k: v for k, v in b.items() if k not in ("ydot", "attached")}


# ---------------------------------------------------------------------------------------------
# 5. Phase portraits and sensitivity (Figs 7B, 7C)


def fig_phase(ctx: Context, out: Path) -> None:
    h = constants()["H"]
    ss: an.StartScan = ctx.get("start_scan")
    rob = ss["period_robust"]
    pick = [i for i in range(rob.size) if rob[i] == 4] or [i for i in range(rob.size) if rob[i] > 0]
    y0_alt = float(ss["y0"][pick[0]]) * h if pick else 0.0
    long = ss["beats"] - 16
    p99 = ctx.get("portrait_099", lambda: an.portrait(0.99, y0=y0_alt, transient=long, beats=16, period_tol=ss["tol"]))
    p99r = ctx.get("portrait_099_rest", lambda: an.portrait(0.99, transient=20, beats=4))
    p148 = ctx.get("portrait_148", lambda: an.portrait(1.48, transient=100 if ctx.quick else 200, beats=30 if ctx.quick else 80))
    sens: an.Sensitivity = ctx.get("sens")
    pair: an.TakeoffPair = ctx.get("pair")
    period = constants()["period"]
    fig, axes = plt.subplots(2, 2, figsize=(13, 10))
    ax = axes[0, 0]
    ax.plot(p99["y"], p99["ydot"], color="tab:blue", lw=0.9, label=f"from y0 = {y0_alt / h:.2f} H: strobe period {p99['period'] or 'none ≤ 12'}")
    ax.plot(p99["strobe_y"], p99["strobe_ydot"], "o", color="tab:blue", ms=4)
    ax.plot(p99r["y"], p99r["ydot"], "*", color="tab:red", ms=14, label="from rest: stays at rest (y = −H, ẏ = 0)")
    ax.axvline(-1, color="0.5", ls=":", lw=0.8)
    ax.axvline(0, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("y / H")
    ax.set_ylabel("ẏ / (2πfH)")
    ax.set_title(f"Fig 7B top: q = 0.99, wingbeats {long}–{ss['beats']}\nstrobe periods over {rob.size} starts: {ss['histogram_robust']}", fontsize=9)
    ax.legend(fontsize=8, loc="lower left")
    ax = axes[0, 1]
    ax.plot(p148["y"], p148["ydot"], color="black", lw=0.4)
    ax.plot(p148["strobe_y"], p148["strobe_ydot"], ".", color="tab:orange", ms=4, label="wingbeat starts")
    ax.axvline(-1, color="0.5", ls=":", lw=0.8)
    ax.axvline(0, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("y / H")
    ax.set_ylabel("ẏ / (2πfH)")
    ax.set_title(f"Fig 7B bottom: q = 1.48 from rest, {p148['strobe_y'].size - 1} wingbeats on the attractor", fontsize=9)
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    tb = (sens["t"] - sens["t"][0]) / period
    ax.plot(tb, sens["y_a"], color="tab:blue", lw=0.9, label="start A (on the attractor)")
    ax.plot(tb, sens["y_b"], color="tab:red", lw=0.9, ls="--", label=f"start B = A + {sens['delta']:g} H")
    _hlines(ax)
    ax.set_xlabel("wingbeats")
    ax.set_ylabel("y / H")
    ax2 = ax.twinx()
    ax2.semilogy(tb, np.where(sens["separation"] > 0, sens["separation"], np.nan), color="0.4", lw=0.8)
    ax2.set_ylabel("scaled separation", color="0.4")
    ax.set_title(f"Fig 7C (i): q = 1.48, separation grows at {sens['growth_rate']:.0f} /s; neither takes off", fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    ax = axes[1, 1]
    if pair["found"]:
        tp = pair["t"] / period
        ya = np.where(pair["y_a"] < 6, pair["y_a"], np.nan)
        fate = "re-lands" if pair["relanded_a"] else "flies off"
        ax.plot(tp, ya, color="tab:blue", lw=0.9, label=f"y0 = {pair['start_a'][0] / h:.6f} H: breaks at {pair['first_break_a'] / period:.1f} wingbeats, {fate}")
        ax.plot(tp, pair["y_b"], color="tab:red", lw=0.9, ls="--",
                label=f"y0 + {pair['delta']:g} H: " + (f"breaks at {pair['first_break_b'] / period:.1f}" if math.isfinite(pair["first_break_b"]) else f"no break in {pair['beats']} wingbeats"))
        _hlines(ax)
        ax.set_ylim(-1.6, 6)
        ax.legend(fontsize=8, loc="upper left")
    ax.set_xlabel("wingbeats")
    ax.set_ylabel("y / H")
    ax.set_title(f"Fig 7C (ii): q = {pair['q']:g} (delayed take-off band), two starts {pair['delta']:g} H apart", fontsize=9)
    fig.tight_layout()
    data = {"start_scan": ss, "portrait_q0.99": p99, "portrait_q0.99_rest": p99r, "portrait_q1.48": p148,
            "sensitivity_q1.48": sens, "takeoff_pair": pair,
            "attractor_q1.48_4legs": ctx.get("sat148"), "attractor_q1.48_2legs": ctx.get("sat148_2"),
            "fig7c_L_137uN_q": 137e-6 / constants()["weight"]}
    _write(out, "phase", fig, data)


# ---------------------------------------------------------------------------------------------
# 6. Lyapunov exponent


def fig_lyapunov(ctx: Context, out: Path) -> None:
    ly: an.LyapunovScan = ctx.get("lyap")
    b: an.Bifurcation = ctx.get("bif")
    sad = ctx.get("saddle")
    q, ex = ly["q"], ly["exponent"]
    idx = np.clip(np.searchsorted(b["q"], q), 0, b["q"].size - 1)
    cls = b["regime"][idx]
    fig, ax = plt.subplots(figsize=(10, 5.5))
    fin = np.isfinite(ex)
    ax.axhline(0, color="0.4", lw=0.8)
    for k, col in enumerate(REGIME_COLOURS):
        sel = fin & (cls == k)
        ax.plot(q[sel & ~ly["broke"]], ex[sel & ~ly["broke"]], "o", color=col, ms=4, label=f"bifurcation class: {an.REGIMES[k]}")
        ax.plot(q[sel & ly["broke"]], ex[sel & ly["broke"]], "o", mfc="none", color=col, ms=5)
    lo = min(-50.0, float(np.nanmin(ex[fin])) - 20 if fin.any() else -50.0)
    hi = float(np.nanmax(ex[fin])) + 30 if fin.any() else 100.0
    ninf = ex == -np.inf
    ax.plot(q[ninf], np.full(int(ninf.sum()), lo + 8), "v", color="tab:blue", ms=5, label="−∞: superstable (rest on y = −H)")
    nan = np.isnan(ex)
    ax.plot(q[nan], np.full(int(nan.sum()), hi - 8), "x", color="tab:red", ms=5, label="took off in the transient")
    ax.set_ylim(lo, hi)
    ax.set_xlabel("q = L / m g")
    ax.set_ylabel("largest Lyapunov exponent (1/s)")
    txt = "Suppl. Sec. 4 claims chaos wherever −H ≤ y < 0 is visited.\nTime spent in −H ≤ y < 0 (on y = −H) and exponent:\n" + "\n".join(
        f"  q = {x['q']:g}: {100 * x['saddle_region']:.0f} % ({100 * x['on_minus_H']:.0f} %), λ = "
        + ("−∞" if x["exponent"] == -np.inf else f"{x['exponent']:.0f} /s") for x in sad)
    ax.text(0.99, 0.03, txt, transform=ax.transAxes, fontsize=8, ha="right", va="bottom", bbox={"fc": "white", "ec": "0.7"})
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"Largest Lyapunov exponent (two trajectories, d0 = {ly['d0']:g}, {ly['n_beats']} wingbeats after {ly['transient']}, "
                 f"rtol {ly['rtol']:g}); hollow: took off while averaging", fontsize=9)
    fig.tight_layout()
    chaotic = fin & (cls == an.CHAOTIC)
    periodic = cls == an.PERIODIC
    summary = {
        "chaotic_with_positive_exponent": float(np.mean(ex[chaotic] > 0)) if chaotic.any() else None,
        "periodic_with_nonpositive_exponent": float(np.mean(~(ex[periodic] > 0))) if periodic.any() else None,
        "q_max_minus_inf": float(q[ninf].max()) if ninf.any() else None,
        "median_exponent_1p1_2p5": float(np.median(ex[fin & (q >= 1.1) & (q <= 2.5)])) if np.any(fin & (q >= 1.1) & (q <= 2.5)) else None,
        "paper_claim": "Suppl. Sec. 4: Lyapunov exponents {0, +, −} equal the local Jacobian eigenvalues; real and of opposite signs "
                       "for −H ≤ y < 0, hence every trajectory partly in that region is chaotic; sum −2A < 0 (dissipative)",
    }
    _write(out, "lyapunov", fig, {"summary": summary, "lyapunov": ly, "class_from_bifurcation": cls, "saddle_time": sad})


# ---------------------------------------------------------------------------------------------
# 7. Delay plot (Fig 7D)


def fig_delay(ctx: Context, out: Path) -> None:
    d1: an.DelayPlot = ctx.get("delay")
    d2: an.DelayPlot = ctx.get("delay_2p5", lambda: an.delay_plot(2.5, beats=40 if ctx.quick else 120))
    b: an.Bifurcation = ctx.get("bif")
    fig, axes = plt.subplots(1, 2, figsize=(13, 6))
    ax = axes[0]
    for d, col in ((d1, "black"), (d2, "tab:orange")):
        ax.plot(d["y"], d["y_delayed"], ".", color=col, ms=1.5, alpha=0.6,
                label=f"q = {d['q']:g}: corr {d['corr_dense']:.2f} ({d['samples_per_beat']} samples / wingbeat)")
    ax.plot([-1.6, 1.0], [-1.6, 1.0], color="0.6", lw=0.6)
    ax.set_xlabel("y(t) / H")
    ax.set_ylabel("y(t + τ) / H,  τ = 1 wingbeat")
    ax.set_title("Fig 7D analogue: simulated y against itself one wingbeat later", fontsize=10)
    ax.legend(fontsize=8, markerscale=6)
    ax = axes[1]
    for qv, col in ((1.48, "black"), (2.5, "tab:orange")):
        i = int(np.argmin(np.abs(b["q"] - qv)))
        y = b["y"][i]
        ok = np.isfinite(y[:-1]) & np.isfinite(y[1:])
        ax.plot(y[:-1][ok], y[1:][ok], ".", color=col, ms=3, label=f"q = {b['q'][i]:.3f}: strobes, {int(ok.sum())} pairs")
    ax.set_xlabel("y_k / H (start of wingbeat k)")
    ax.set_ylabel("y_(k+1) / H")
    ax.set_title("stroboscopic return map", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _write(out, "delay", fig, {"q1.48": d1, "q2.5": d2})


# ---------------------------------------------------------------------------------------------
# table


def write_table(ctx: Context, out: Path) -> None:
    inputs = an.compute_table_inputs(ctx.quick, ctx.threads, have=ctx.cache)
    ctx.cache.update(inputs)
    rows = an.reproduction_table(results=inputs)
    out.mkdir(parents=True, exist_ok=True)
    head = ("<!-- python -m skimmer.figures table" + (" --quick" if ctx.quick else "") + " -->\n")
    (out / "table.md").write_text(head + an.table_markdown(rows))
    (out / "table.json").write_text(json.dumps(jsonable({"quick": ctx.quick, "rows": rows}), indent=1, ensure_ascii=False) + "\n")


RUNNERS: dict[str, Callable[[Context, Path], None]] = {
    "drag": fig_drag,
    "lift_thrust": fig_lift_thrust,
    "takeoff_maps": fig_takeoff_maps,
    "bifurcation": fig_bifurcation,
    "phase": fig_phase,
    "lyapunov": fig_lyapunov,
    "delay": fig_delay,
    "table": write_table,
}


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m skimmer.figures", description=__doc__.split("\n\n")[0] if __doc__ else None)
    ap.add_argument("name", choices=NAMES + ("all",))
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--quick", action="store_true", help="coarse grids (for tests)")
    ap.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")
    a = ap.parse_args(argv)
    ctx = Context(a.quick, a.threads)
    for name in NAMES if a.name == "all" else (a.name,):
        t0 = time.perf_counter()
        RUNNERS[name](ctx, a.out)
        print(f"{name}: {time.perf_counter() - t0:.1f} s -> {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
