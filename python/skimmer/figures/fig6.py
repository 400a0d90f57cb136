"""Figs 6A–E and S2A–C: drag, lift vs thrust, take-off time maps."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import LogNorm

from .. import analysis as an
from ..simulate import constants
from ._common import Context, phase_label, write


def fig_drag(ctx: Context, out: Path) -> None:
    """Fig 6A: drag vs speed, airborne and interfacial."""
    d: an.DragCurves = ctx.get("drag")
    v = d["speed"]
    uN = 1e6
    fig, ax = plt.subplots(figsize=(7.5, 5))
    ax.plot(v, d["airborne"] * uN, color="black", lw=2, label="airborne: air drag A")
    ax.plot(v, d["interfacial"] * uN, color="tab:blue", lw=2, label="interfacial: A + W + C")
    ax.fill_between(
        v,
        (d["air"] + d["water"]) * uN,
        d["interfacial"] * uN,
        color="tab:pink",
        alpha=0.35,
        label="capillary–gravity wave drag C",
    )
    ax.plot(v, d["capillary"] * uN, color="tab:pink", lw=1.2, ls="--", label="C alone")
    ax.plot(v, d["water"] * uN, color="0.45", lw=1.0, ls="-.", label="water drag on the claws W")
    ax.axvline(d["c_min"], color="tab:green", ls=":", lw=1.2)
    ax.text(
        d["c_min"], 0.45 * float(np.max(d["interfacial"])) * uN, f" c_min = {d['c_min']:.2f} m/s", color="tab:green"
    )
    vc = d["crossover_speed"]
    ac = float(an.model_md_drag(np.array([vc]), d["legs"])["air"][0]) * uN
    ax.plot([vc], [ac], "o", color="tab:red", ms=7, zorder=5)
    ax.annotate(f"A = C at {vc:.2f} m/s", (vc, ac), xytext=(vc - 0.75, ac + 55), arrowprops={"arrowstyle": "->"})
    a3 = d["at_0p3_uN"]
    ax.plot([0.3, 0.3], [a3["air"], a3["air"] + a3["capillary"]], "s", color="tab:purple", ms=5)
    ax.annotate(
        f"0.3 m/s: A = {a3['air']:.1f}, C = {a3['capillary']:.1f},\nA + C = {a3['air'] + a3['capillary']:.1f} µN "
        f"({d['ratio_0p3_air_plus_capillary']:.1f}× A); W = {a3['water']:.1f} µN",
        (0.3, a3["air"] + a3["capillary"]),
        xytext=(0.45, 150),
        arrowprops={"arrowstyle": "->"},
        fontsize=9,
    )
    ax.set_xlabel("speed ẋ (m/s)")
    ax.set_ylabel("drag (µN)")
    ax.set_xlim(0, v[-1])
    ax.set_ylim(0, None)
    ax.set_title(
        f"Fig 6A: drag vs speed ({d['legs']} legs; docs/model.md formulas, checked against the core "
        f"to {d['core_check']['max_rel_err']:.0e})",
        fontsize=10,
    )
    ax.legend(loc="upper left", fontsize=9)
    fig.tight_layout()
    write(out, "drag", fig, dict(d))


def fig_lift_thrust(ctx: Context, out: Path) -> None:
    """Fig 6B: constant total wing force, several thrust ratios."""
    r: an.LiftThrust = ctx.get("lift_thrust")
    c = constants(n_legs=r["legs"])
    h = c["H"] * 1e3
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7.5), sharex=True)
    cmap = plt.get_cmap("viridis")
    n = r["p"].size
    ms = r["t"] * 1e3
    for i in range(n):
        col = cmap(i / max(n - 1, 1))
        fb = r["first_break"][i]
        tag = f"p = {r['p'][i]:g} (q = {r['q'][i]:.2f})" + (
            f", breaks {fb * 1e3:.0f} ms" if math.isfinite(fb) else ", stays"
        )
        ax1.plot(ms, r["x"][i] * 1e3, color=col, lw=1.4, label=tag)
        ax2.plot(ms, r["y"][i] * 1e3, color=col, lw=1.2)
        if math.isfinite(fb):
            ax2.plot([fb * 1e3], [h], "o", color=col, ms=5)
    ax2.axhline(h, color="0.4", ls=":", lw=1)
    ax2.axhline(0, color="0.4", ls="--", lw=1)
    ax2.axhline(-h, color="0.4", ls=":", lw=0.8)
    ax2.set_ylim(-0.5, 3.0)
    ax1.set_ylabel("x (mm)")
    ax2.set_ylabel("y at the claw (mm)")
    ax2.set_xlabel("t (ms)")
    ax1.legend(fontsize=8, ncol=2)
    ax1.set_title(
        f"Fig 6B: constant total wing force q√(1+p²) = {r['total']:g} m g, {r['legs']} legs, "
        f"{c['frequency']:g} Hz, from rest\ndotted: +H (meniscus breaks), dashed: water level; dots: first break",
        fontsize=10,
    )
    fig.tight_layout()
    write(out, "lift_thrust", fig, dict(r))


_FIG_REF = {2: {"f": "6C", "r": "6D", "phi": "6E"}, 4: {"f": "S2A", "r": "S2B", "phi": "S2C"}}
_LABELS = {"f": "wingbeat frequency f (Hz)", "r": "upstroke/downstroke ratio r", "phi": "initial stroke phase φ (rad)"}


def _min_lift_band(ax: Axes, o: an.OptimalFrequency) -> None:
    """The band of frequencies at the minimum lift, on an ``f`` map."""
    if not math.isfinite(o["band_lo"]):
        return
    ax.plot([o["band_lo"], o["band_hi"]], [o["q_floor"]] * 2, color="tab:red", lw=4, solid_capstyle="butt")
    span = f"{o['band_lo']:.0f}–{o['band_hi']:.0f} Hz" if o["band_hi"] > o["band_lo"] else f"{o['band_lo']:.0f} Hz"
    ax.annotate(
        f"min-lift band {span} (q = {o['q_floor']:.2f})",
        (o["band_hi"], o["q_floor"]),
        xytext=(o["band_hi"] + 20, o["q_floor"] - 0.3 if o["q_floor"] > 0.9 else 0.6),
        color="tab:red",
        fontsize=9,
    )


def fig_takeoff_maps(ctx: Context, out: Path) -> None:
    """Figs 6C–E (2 legs) and S2A–C (4 legs): take-off time over (q, f), (q, r), (q, φ)."""
    maps: dict[str, an.TakeoffMap] = {}
    for legs in (2, 4):
        g = an.map_grids(ctx.quick, legs)
        for param in ("f", "r", "phi"):
            maps[f"map_{param}_{legs}"] = ctx.get(
                f"map_{param}_{legs}",
                lambda p=param, g=g, legs=legs: an.takeoff_map(p, g["q"], g[p], legs=legs, threads=ctx.threads),  # type: ignore[misc]
            )
    opt = {2: ctx.get("optimal_frequency_2legs"), 4: ctx.get("optimal_frequency_4legs")}
    m0 = maps["map_f_2"]
    horizon, margin = m0["horizon_s"], m0["margin_beats"]
    fig, axes = plt.subplots(4, 3, figsize=(15, 17))
    norm = LogNorm(vmin=5.0, vmax=1000.0)
    cmap = plt.get_cmap("viridis_r").with_extremes(bad="0.85")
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
                _min_lift_band(ax, opt[legs][kind])
            ax.set_xlabel(_LABELS[param])
            ax.set_ylabel("q = L / m g")
            which = (
                "first meniscus break"
                if kind == "first_break"
                else f"T_to (last break ≤ {horizon:g} s,\nthen airborne ≥ {margin} wingbeats)"
            )
            ax.set_title(f"Fig {_FIG_REF[legs][param]}: {legs} legs, {which}", fontsize=10)
    assert mesh is not None
    fig.subplots_adjust(left=0.05, right=0.88, top=0.95, bottom=0.04, hspace=0.38, wspace=0.22)
    cb = fig.colorbar(mesh, cax=fig.add_axes((0.905, 0.3, 0.015, 0.4)))
    cb.set_label(
        f"take-off time (ms); grey: none within {horizon:g} s (T_to: or not airborne {margin} wingbeats later)"
    )
    d = {p: maps[f"map_{p}_2"]["default"] for p in ("f", "r", "phi")}
    fig.suptitle(
        f"Take-off time from rest within a {horizon:g} s horizon (white dotted: static threshold q_static and the "
        f"default f = {d['f']:g} Hz, r = {d['r']:g}, φ = {phase_label(d['phi'])})",
        fontsize=11,
    )
    data: dict[str, Any] = {
        "maps": maps,
        "horizon_s": horizon,
        "takeoff_definition": "first_break = first meniscus break within the horizon; t_to = the paper's T_to "
        f"(last break within the horizon, counted when the claw stays airborne for {margin} more wingbeats)",
    }
    for legs in (2, 4):
        o = dict(opt[legs])
        data[f"optimal_{legs}legs"] = {k: v for k, v in o.items() if k != "map"}
        data[f"optimal_{legs}legs_map"] = o["map"]
    write(out, "takeoff_maps", fig, data)
