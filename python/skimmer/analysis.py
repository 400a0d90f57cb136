"""Analyses behind the paper's Figs 6–7 and S2, and the README's reproduction table.

Every function here computes and returns plain numbers (``TypedDict`` of numpy arrays, floats,
ints, lists); ``skimmer.figures`` draws them and writes them to JSON. Conventions:

- SI units in every array unless a key says otherwise (``*_beats``: wingbeats, ``*_uN``: µN);
  strobe values are scaled, ``y/H`` and ``ẏ/(2πfH)``.
- The vertical motion does not depend on the thrust ratio ``p`` (MODEL.md: x and y couple only
  through the wing force, whose vertical part is ``L_y`` whatever ``p``), so the purely vertical
  analyses (bifurcation, Lyapunov, phase portraits, take-off maps) run with ``p = 0``: no
  horizontal motion, hence no ``|ẋ| = c_min`` events, ~40 % cheaper. (Chaos amplifies the
  integrator's rtol-level differences between ``p = 0`` and ``p = 1`` runs, so individual chaotic
  trajectories, take-off times included, differ between the two; their statistics do not.)
- Start: rest (``y = −H, ẏ = 0``: the claw sitting on the water) unless a ``y0`` is given.
- Take-off: ``first_break`` is the first meniscus break (the delay after which the beetle first
  leaves the water). The paper's ``T_to`` ("the last instant during a trajectory where the claw
  is in contact with water", Suppl. Sec. 1) is ``t_to``: the last break, counted only when the
  claw is still airborne at the end of the horizon (a beetle whose mean lift ``q(1−r)/π`` is below
  its weight, ``q < 3.7``, falls back and re-attaches).

The drag curves read the core's force functions (``_core.drag_forces``), and
:func:`drag_curves` checks them against the deceleration the core integrates.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any, Literal, Optional, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .simulate import constants, lyapunov, simulate, simulate_batch

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

REGIMES: tuple[str, ...] = ("periodic", "chaotic", "takeoff_delayed", "takeoff_instant")
"""Names of the regime codes of :func:`bifurcation` (index = code)."""
PERIODIC, CHAOTIC, TAKEOFF_DELAYED, TAKEOFF_INSTANT = 0, 1, 2, 3

F_DEFAULT = 116.0
R_DEFAULT = 0.15
PHI_DEFAULT = math.pi / 2


def physics() -> dict[str, Any]:
    """The physical defaults (``envs/beetle.toml``, the core's one source of parameters)."""
    return dict(_core.Env("takeoff").config["physics"])


def _scales(legs: int = 4) -> tuple[float, float, float]:
    c = constants(n_legs=legs)
    return c["H"], c["ydot_scale"], c["period"]


def _first(times: Sequence[float], limit: float = math.inf) -> float:
    return float(times[0]) if len(times) and times[0] <= limit else math.nan


def _elapsed(t0: float) -> float:
    return float(time.perf_counter() - t0)


# ---------------------------------------------------------------------------------------------
# 1. Drag (Fig 6A)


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


def model_md_drag(speed: FloatArray, legs: int = 4, params: Optional[Mapping[str, Any]] = None) -> dict[str, FloatArray]:
    """Horizontal drag terms (N) at speeds ``speed`` (m/s), from the Rust core's force functions
    (``skimmer._core.drag_forces``): air drag on the body, water drag on the claws and
    capillary–gravity wave drag. Airborne flight feels the air drag only; interfacial flight
    all three."""
    over = {k: v for k, v in (params or {}).items() if k in physics()}
    over["n_legs"] = legs
    v = np.ascontiguousarray(np.abs(np.asarray(speed, dtype=np.float64)))
    d = _core.drag_forces(v, over)
    air, water, cap = d["air"], d["water"], d["capillary"]
    return {"air": air, "water": water, "capillary": cap, "airborne": air, "interfacial": air + water + cap}


def core_drag(speeds: Sequence[float], legs: int = 4, per_beat: int = 8192) -> FloatArray:
    """Total horizontal drag (N) the Rust core applies to an attached beetle at each speed,
    read off the integrated deceleration: no wing force (``q = 0``), at rest on ``y = −H``,
    ``m·|ẍ(0)|`` by a second-order one-sided difference on the dense output."""
    c = constants(n_legs=legs)
    mass = c["weight"] / physics()["gravity"]
    out = np.empty(len(speeds))
    for i, v in enumerate(speeds):
        r = simulate(0.0, 0.0, 1, legs=legs, xdot0=float(v), dense=True, dense_per_beat=per_beat, rtol=1e-12)
        t = r["dense"]["t"]
        xd = r["dense"]["xdot"]
        dt = float(t[1] - t[0])
        out[i] = -mass * (-3.0 * xd[0] + 4.0 * xd[1] - xd[2]) / (2.0 * dt)
    return out


def drag_curves(v_max: float = 2.0, n: int = 401, legs: int = 4, check_speeds: Sequence[float] = (0.1, 0.3, 0.6, 1.0, 1.5)) -> DragCurves:
    """Drag vs speed, airborne (air drag) vs interfacial (air + water + capillary wave drag),
    the A = C crossover speed, the values at 0.3 m/s (Suppl. Sec. 2) and a check of the
    formulas against the core's integrated deceleration."""
    p = physics()
    v = np.linspace(0.0, v_max, n)
    d = model_md_drag(v, legs, p)
    # A(v) = C(v) above c_min: bisection on g(v) = A − C (g < 0 just above c_min, > 0 at 10 m/s).
    def gap(x: float) -> float:
        t = model_md_drag(np.array([x]), legs, p)
        return float(t["air"][0] - t["capillary"][0])

    lo, hi = p["c_min"] * (1.0 + 1e-9), 10.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if gap(mid) < 0.0:
            lo = mid
        else:
            hi = mid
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
        source="the Rust core's force functions (_core.drag_forces via analysis.model_md_drag); core_check compares with the core's integrated deceleration",
        legs=legs,
        speed=v,
        air=d["air"],
        water=d["water"],
        capillary=d["capillary"],
        airborne=d["airborne"],
        interfacial=d["interfacial"],
        c_min=float(p["c_min"]),
        crossover_speed=0.5 * (lo + hi),
        at_0p3_uN=terms,
        ratio_0p3_air_plus_capillary=(terms["air"] + terms["capillary"]) / terms["air"],
        ratio_0p3_interfacial=terms["interfacial"] / terms["air"],
        core_check=DragCheck(speed=cs, model_md=md, core=core, max_rel_err=float(np.max(np.abs(core / md - 1.0)))),
    )


def lift_coefficient() -> dict[str, float]:
    """Suppl. Sec. 3's lift coefficient from its own numbers (no simulation):
    ``C_L = L_max / (½ ρ_air S V_w²)``, S = 11 mm², V_w = 2.7 m/s (and V_w = C·2φν exactly)."""
    p = physics()
    l_max = constants(n_legs=2)["F"] + constants()["weight"]
    s = 11e-6
    omega = 2.0 * (120.0 * math.pi / 180.0) * (3000.0 / 26.0)
    vw_exact = 5.6e-3 * omega
    return {
        "L_max": l_max,
        "C_L_vw_2p7": l_max / (0.5 * p["rho_air"] * s * 2.7**2),
        "C_L_vw_exact": l_max / (0.5 * p["rho_air"] * s * vw_exact**2),
        "omega": omega,
        "vw_exact": vw_exact,
    }


# ---------------------------------------------------------------------------------------------
# 2. Lift vs thrust at constant total wing force (Fig 6B)


class LiftThrust(TypedDict):
    legs: int
    total: float
    p: FloatArray
    q: FloatArray
    t: FloatArray
    x: FloatArray
    y: FloatArray
    attached: BoolArray
    first_break: FloatArray
    airborne_at_end: BoolArray
    n_breaks: IntArray
    mean_speed: FloatArray
    duration: float


def lift_thrust(
    total: float = 7.0,
    ps: Sequence[float] = (-1.0, 0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0),
    *,
    legs: int = 4,
    duration: float = 0.3,
    dense_per_beat: int = 64,
    rtol: float = 1e-8,
) -> LiftThrust:
    """Trajectories at a constant total wing-force amplitude ``q·√(1+p²) = total`` (in m g)
    for several thrust-to-lift ratios ``p`` (negative: backward), from rest at 116 Hz.
    ``x``, ``y`` are dense ``(len(ps), samples)``; ``mean_speed`` is ``x(duration)/duration``."""
    _, _, period = _scales(legs)
    n = int(math.ceil(duration / period))
    pa = np.asarray(ps, dtype=np.float64)
    qa = total / np.sqrt(1.0 + pa * pa)
    xs, ys, att = [], [], []
    fb = np.full(pa.size, math.nan)
    end = np.zeros(pa.size, dtype=bool)
    nb = np.zeros(pa.size, dtype=np.int64)
    t = np.zeros(0)
    for i, (q, p) in enumerate(zip(qa, pa)):
        r = simulate(float(q), float(p), n, legs=legs, dense=True, dense_per_beat=dense_per_beat, rtol=rtol)
        d = r["dense"]
        t = d["t"]
        xs.append(d["x"])
        ys.append(d["y"])
        att.append(d["attached"])
        fb[i] = _first(r["takeoff_times"], duration)
        nb[i] = sum(1 for s in r["takeoff_times"] if s <= duration)
        end[i] = not bool(np.interp(duration, t, d["attached"].astype(float)) > 0.5)
    x = np.array(xs)
    return LiftThrust(
        legs=legs,
        total=float(total),
        p=pa,
        q=qa,
        t=t,
        x=x,
        y=np.array(ys),
        attached=np.array(att, dtype=bool),
        first_break=fb,
        airborne_at_end=end,
        n_breaks=nb,
        mean_speed=np.array([np.interp(duration, t, xi) / duration for xi in x]),
        duration=float(duration),
    )


# ---------------------------------------------------------------------------------------------
# 3. Take-off maps (Figs 6C–E, S2A–C) and the minimum-lift frequency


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


_DEFAULTS: dict[str, float] = {"f": F_DEFAULT, "r": R_DEFAULT, "phi": PHI_DEFAULT}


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
    up/downstroke ratio ``r`` or initial stroke phase ``phi``; the others at 116 Hz, 0.15, π/2.

    From rest, within a fixed time ``horizon_s`` (so that frequencies compare at equal time,
    not equal wingbeat count). Arrays ``(len(q), len(values))``: ``first_break`` (s; NaN: none
    within the horizon), ``t_to`` (the paper's T_to: the last break within the horizon, NaN
    unless the claw then stays airborne for ``margin_beats`` wingbeats past the horizon — the
    Takeoff-v0 success rule — so that a break just before the horizon followed by a fall back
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
        n = int(math.ceil(horizon_s * F_DEFAULT)) + margin_beats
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
        q_static=float(constants(n_legs=legs)["q_static"]),
        default=_DEFAULTS[param],
        rtol=float(rtol),
        elapsed_s=_elapsed(t0),
    )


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
    q = (np.round(np.concatenate([np.arange(0.95, 1.5, 0.01), np.arange(1.5, 4.5 + 1e-9, 0.02)]), 4)
         if q_values is None else np.asarray(q_values, dtype=np.float64))
    f = np.arange(10.0, 120.0 + 1e-9, 2.5) if f_values is None else np.asarray(f_values, dtype=np.float64)
    m = takeoff_map("f", list(q), list(f), legs=legs, horizon_s=horizon_s, rtol=rtol, threads=threads)
    res: dict[str, Any] = dict(min_lift_by_frequency(m, tol))
    res["map"] = m
    return res


def min_takeoff_lift(legs: int, q_values: Optional[ArrayLike] = None, *, horizon_s: float = 1.0, rtol: float = 1e-7,
                     threads: Optional[int] = None) -> dict[str, float]:
    """At 116 Hz from rest: the smallest q whose meniscus breaks within ``horizon_s`` (and the
    smallest airborne at the horizon, the paper's T_to), against the static threshold."""
    q = np.round(np.arange(0.9, 7.0, 0.02), 4) if q_values is None else np.asarray(q_values, dtype=np.float64)
    m = takeoff_map("r", q, [R_DEFAULT], legs=legs, horizon_s=horizon_s, rtol=rtol, threads=threads)
    fb = np.isfinite(m["first_break"][:, 0])
    tt = np.isfinite(m["t_to"][:, 0])
    return {
        "legs": float(legs),
        "q_min_first_break": float(q[fb].min()) if fb.any() else math.nan,
        "q_min_t_to": float(q[tt].min()) if tt.any() else math.nan,
        "q_static": m["q_static"],
        "horizon_s": horizon_s,
    }


# ---------------------------------------------------------------------------------------------
# 4. Bifurcation diagram and regimes (Fig 7A)


class Bifurcation(TypedDict):
    legs: int
    q: FloatArray
    transient: int
    record: int
    y0: Optional[float]
    y: FloatArray
    ydot: FloatArray
    attached: BoolArray
    first_break_beats: FloatArray
    regime: IntArray
    regime_names: list[str]
    period: IntArray
    period_approx: IntArray
    resting: BoolArray
    period_max: int
    period_tol: float
    period_tol_approx: float
    period_window: int
    instant_beats: float
    rtol: float
    sim_elapsed_s: float
    elapsed_s: float


def detect_period(z: FloatArray, period_max: int = 12, tol: float = 1e-6) -> int:
    """Smallest ``p ≤ period_max`` with ``max |z[k+p] − z[k]| ≤ tol`` over all ``k`` of the
    strobe samples ``z`` (shape ``(K,)`` or ``(K, d)``, scaled); 0 when none."""
    for p in range(1, period_max + 1):
        if z.shape[0] <= p:
            break
        if float(np.max(np.abs(z[p:] - z[:-p]))) <= tol:
            return p
    return 0


def period_residuals(z: FloatArray, period_max: int = 12) -> FloatArray:
    """``max_k |z[k+p] − z[k]|`` for p = 1…``period_max`` (NaN where too few samples)."""
    return np.array([float(np.max(np.abs(z[p:] - z[:-p]))) if z.shape[0] > p else math.nan for p in range(1, period_max + 1)])


def robust_period(res: FloatArray, tol: float, factor: float = 3.0) -> int:
    """From :func:`period_residuals`: 0 unless some period repeats to ``tol``; else the smallest
    p whose residual is within ``factor`` of the best one (so an orbit still converging on
    period 2 is not called period 4 because its 4-step residual happens to be a little smaller)."""
    ok = np.isfinite(res)
    if not np.any(ok & (res <= tol)):
        return 0
    best = float(np.min(res[ok]))
    return int(np.flatnonzero(ok & (res <= max(factor * best, 0.0)))[0]) + 1


def bifurcation(
    q_values: Optional[ArrayLike] = None,
    *,
    n_q: int = 400,
    q_range: tuple[float, float] = (0.5, 7.0),
    transient: int = 200,
    record: int = 300,
    legs: int = 4,
    y0: Optional[float] = None,
    rtol: float = 1e-10,
    period_max: int = 12,
    period_tol: float = 1e-6,
    period_tol_approx: float = 1e-2,
    period_window: int = 120,
    instant_beats: float = 2.0,
    threads: Optional[int] = None,
) -> Bifurcation:
    """Stroboscopic ``(y/H, ẏ/2πfH)`` at the start of each wingbeat (stroke phase π/2) after
    ``transient`` wingbeats, over ``record`` wingbeats, for each ``q`` (4 legs, 116 Hz, r = 0.15,
    from rest), and each ``q`` classified (``regime`` codes, names in ``REGIMES``):

    - ``takeoff_instant``: the meniscus breaks within the first ``instant_beats`` wingbeats;
    - ``takeoff_delayed``: it breaks later, within the ``transient + record`` wingbeats;
    - ``periodic`` (``period`` = 1…``period_max``): the last ``period_window`` strobes repeat
      with that period to ``period_tol`` in both scaled coordinates (``resting``: period 1 at
      rest on ``y = −H``);
    - ``chaotic``: attached throughout and no period found (aperiodic; the Lyapunov exponent
      tells chaotic from quasi-periodic, see :func:`lyapunov_scan`).

    ``period_approx`` repeats the period test at ``period_tol_approx`` (1 % of H by default):
    weakly damped orbits that have not converged after the transient. Strobes after the first
    break are NaN."""
    t0 = time.perf_counter()
    q = np.linspace(q_range[0], q_range[1], n_q) if q_values is None else np.asarray(q_values, dtype=np.float64)
    h, ys, period = _scales(legs)
    n = transient + record
    ts = time.perf_counter()
    out = simulate_batch(q, 0.0, n, legs=legs, y0=None if y0 is None else float(y0), rtol=rtol, threads=threads)
    sim_elapsed = _elapsed(ts)
    y = np.asarray(out["y"])[:, transient:] / h
    yd = np.asarray(out["ydot"])[:, transient:] / ys
    att = np.asarray(out["attached"])[:, transient:]
    fb = np.array([_first(tt) / period for tt in out["takeoff_times"]])
    # strobes at or after the first break are not interfacial flight
    tk = np.arange(transient, n + 1)[None, :]
    after = np.isfinite(fb)[:, None] & (tk >= np.where(np.isfinite(fb), fb, np.inf)[:, None])
    y = np.where(after, np.nan, y)
    yd = np.where(after, np.nan, yd)
    regime = np.zeros(q.size, dtype=np.int64)
    per = np.zeros(q.size, dtype=np.int64)
    per_a = np.zeros(q.size, dtype=np.int64)
    resting = np.zeros(q.size, dtype=bool)
    for i in range(q.size):
        if np.isfinite(fb[i]):
            regime[i] = TAKEOFF_INSTANT if fb[i] < instant_beats else TAKEOFF_DELAYED
            continue
        z = np.stack([y[i, -period_window:], yd[i, -period_window:]], axis=1)
        per[i] = detect_period(z, period_max, period_tol)
        per_a[i] = per[i] or detect_period(z, period_max, period_tol_approx)
        regime[i] = PERIODIC if per[i] else CHAOTIC
        resting[i] = per[i] == 1 and abs(z[-1, 0] + 1.0) < 1e-9 and z[-1, 1] == 0.0
    return Bifurcation(
        legs=legs,
        q=q,
        transient=transient,
        record=record,
        y0=y0,
        y=y,
        ydot=yd,
        attached=att,
        first_break_beats=fb,
        regime=regime,
        regime_names=list(REGIMES),
        period=per,
        period_approx=per_a,
        resting=resting,
        period_max=period_max,
        period_tol=period_tol,
        period_tol_approx=period_tol_approx,
        period_window=period_window,
        instant_beats=instant_beats,
        rtol=rtol,
        sim_elapsed_s=sim_elapsed,
        elapsed_s=_elapsed(t0),
    )


class RegimeSummary(TypedDict):
    q_periodic_max: float
    q_first_chaotic: float
    q_first_takeoff: float
    q_instant_min: float
    counts: dict[str, int]
    periods: dict[str, int]
    period3_q: list[float]
    periodic_q_above_first_chaotic: list[float]
    confined_q_above_first_takeoff: list[float]
    confined_periodic_q_above_first_takeoff: list[float]
    confined_approx_periodic_above_first_takeoff: dict[str, list[float]]
    chaotic_fraction_1p1_2p8: float
    takeoff_fraction_2p8_qstatic: float


def regime_summary(b: Bifurcation) -> RegimeSummary:
    """The regime boundaries of a bifurcation scan (q sorted ascending)."""
    q, reg, per = b["q"], b["regime"], b["period"]
    nonper = np.flatnonzero(reg != PERIODIC)
    q_per_max = float(q[nonper[0] - 1]) if nonper.size and nonper[0] > 0 else (float(q[-1]) if not nonper.size else math.nan)
    cha = np.flatnonzero(reg == CHAOTIC)
    tak = np.flatnonzero(reg >= TAKEOFF_DELAYED)
    notinst = np.flatnonzero(reg != TAKEOFF_INSTANT)
    q_inst = float(q[notinst[-1] + 1]) if notinst.size and notinst[-1] + 1 < q.size else (float(q[0]) if not notinst.size else math.nan)
    q_fc = float(q[cha[0]]) if cha.size else math.nan
    q_ft = float(q[tak[0]]) if tak.size else math.nan
    above_t = q >= q_ft if tak.size else np.zeros(q.size, dtype=bool)
    belt = (q >= 1.1) & (q <= 2.8) & (reg <= CHAOTIC)
    qs = constants(n_legs=b["legs"])["q_static"]
    band = (q >= 2.8) & (q <= qs)
    return RegimeSummary(
        q_periodic_max=q_per_max,
        q_first_chaotic=q_fc,
        q_first_takeoff=q_ft,
        q_instant_min=q_inst,
        counts={name: int(np.sum(reg == k)) for k, name in enumerate(REGIMES)},
        periods={str(p): int(np.sum((reg == PERIODIC) & (per == p))) for p in range(1, b["period_max"] + 1) if np.any((reg == PERIODIC) & (per == p))},
        period3_q=[float(x) for x in q[(reg == PERIODIC) & (per == 3)]],
        periodic_q_above_first_chaotic=[float(x) for x in q[(reg == PERIODIC) & (q > q_fc)]] if cha.size else [],
        confined_q_above_first_takeoff=[float(x) for x in q[above_t & (reg <= CHAOTIC)]],
        confined_periodic_q_above_first_takeoff=[float(x) for x in q[above_t & (reg == PERIODIC)]],
        confined_approx_periodic_above_first_takeoff={
            str(p): [float(x) for x in q[above_t & (reg <= CHAOTIC) & (b["period_approx"] == p)]]
            for p in range(1, b["period_max"] + 1) if np.any(above_t & (reg <= CHAOTIC) & (b["period_approx"] == p))},
        chaotic_fraction_1p1_2p8=float(np.mean(reg[belt] == CHAOTIC)) if belt.any() else math.nan,
        takeoff_fraction_2p8_qstatic=float(np.mean(reg[band] >= TAKEOFF_DELAYED)) if band.any() else math.nan,
    )


# ---------------------------------------------------------------------------------------------
# 5. Phase portraits and sensitivity (Figs 7B, 7C)


class Portrait(TypedDict):
    q: float
    y0: Optional[float]
    t: FloatArray
    y: FloatArray
    ydot: FloatArray
    strobe_y: FloatArray
    strobe_ydot: FloatArray
    period: int
    broke: bool


def portrait(
    q: float,
    *,
    legs: int = 4,
    y0: Optional[float] = None,
    ydot0: float = 0.0,
    transient: int = 200,
    beats: int = 40,
    dense_per_beat: int = 128,
    rtol: float = 1e-9,
    period_tol: float = 1e-4,
) -> Portrait:
    """Dense ``(y/H, ẏ/2πfH)`` over ``beats`` wingbeats after ``transient`` (Fig 7B), with its
    strobe period (``period_tol`` looser than the bifurcation's: a weakly damped orbit
    converges slowly)."""
    h, ys, period = _scales(legs)
    r = simulate(q, 0.0, transient + beats, legs=legs, y0=y0, ydot0=ydot0, dense=True, dense_per_beat=dense_per_beat, rtol=rtol)
    d = r["dense"]
    sel = d["t"] >= transient * period - 1e-12
    sy = np.asarray(r["y"])[transient:] / h
    syd = np.asarray(r["ydot"])[transient:] / ys
    broke = len(r["takeoff_times"]) > 0
    return Portrait(
        q=float(q),
        y0=y0,
        t=d["t"][sel],
        y=d["y"][sel] / h,
        ydot=d["ydot"][sel] / ys,
        strobe_y=sy,
        strobe_ydot=syd,
        period=0 if broke else detect_period(np.stack([sy, syd], axis=1), 12, period_tol),
        broke=broke,
    )


class StartScan(TypedDict):
    q: float
    y0: FloatArray
    period: IntArray
    period_robust: IntArray
    residuals: FloatArray
    broke: BoolArray
    beats: int
    window: int
    tol: float
    histogram: dict[str, int]
    histogram_robust: dict[str, int]


def start_scan(
    q: float = 0.99,
    *,
    legs: int = 4,
    y0: Optional[Sequence[float]] = None,
    beats: int = 1500,
    window: int = 200,
    tol: float = 1e-3,
    rtol: float = 1e-9,
    threads: Optional[int] = None,
) -> StartScan:
    """Which orbit each start ``y0`` (at ẏ = 0) settles on at ``q``: the strobe period of the
    last ``window`` of ``beats`` wingbeats (0: none ≤ 12 to ``tol``), raw (smallest p within
    ``tol``) and robust (:func:`robust_period`). Rest (y0 = −H) is one attractor; this finds
    the others (Fig 7B's period-4 cycle at q = 0.99)."""
    h, ys, _ = _scales(legs)
    y0a = np.linspace(-1.2, 0.95, 44) * h if y0 is None else np.asarray(y0, dtype=np.float64)
    out = simulate_batch(np.full(y0a.size, q), 0.0, beats, legs=legs, y0=y0a, rtol=rtol, threads=threads)
    per = np.zeros(y0a.size, dtype=np.int64)
    rob = np.zeros(y0a.size, dtype=np.int64)
    res = np.full((y0a.size, 12), math.nan)
    broke = np.array([len(tt) > 0 for tt in out["takeoff_times"]])
    for i in range(y0a.size):
        if not broke[i]:
            z = np.stack([out["y"][i, -window:] / h, out["ydot"][i, -window:] / ys], axis=1)
            res[i] = period_residuals(z, 12)
            per[i] = detect_period(z, 12, tol)
            rob[i] = robust_period(res[i], tol)

    def hist(a: IntArray) -> dict[str, int]:
        d: dict[str, int] = {}
        for p in a[~broke]:
            d[str(int(p))] = d.get(str(int(p)), 0) + 1
        return dict(sorted(d.items(), key=lambda kv: int(kv[0])))

    return StartScan(q=float(q), y0=y0a / h, period=per, period_robust=rob, residuals=res, broke=broke, beats=beats,
                     window=window, tol=tol, histogram=hist(per), histogram_robust=hist(rob))


class Sensitivity(TypedDict):
    q: float
    legs: int
    delta: float
    t: FloatArray
    y_a: FloatArray
    y_b: FloatArray
    separation: FloatArray
    growth_rate: float
    first_break_a: float
    first_break_b: float
    start_a: tuple[float, float]
    start_b: tuple[float, float]


def _pair(q: float, legs: int, start_a: tuple[float, float], start_b: tuple[float, float], beats: int, dense_per_beat: int, rtol: float) -> tuple[dict[str, Any], dict[str, Any]]:
    ra = simulate(q, 0.0, beats, legs=legs, y0=start_a[0], ydot0=start_a[1], dense=True, dense_per_beat=dense_per_beat, rtol=rtol)
    rb = simulate(q, 0.0, beats, legs=legs, y0=start_b[0], ydot0=start_b[1], dense=True, dense_per_beat=dense_per_beat, rtol=rtol)
    return ra, rb


def sensitivity(
    q: float = 1.48,
    *,
    legs: int = 4,
    delta: float = 1e-6,
    transient: int = 200,
    beats: int = 60,
    dense_per_beat: int = 64,
    rtol: float = 1e-10,
) -> Sensitivity:
    """Two trajectories at ``q`` from a point on the attractor (after ``transient`` wingbeats
    from rest) and that point shifted by ``delta·H`` in y (Fig 7C): their scaled separation
    ``|Δ(y/H, ẏ/2πfH)|`` over time and its exponential growth rate (1/s, a least-squares fit
    of ``ln`` separation while it is below 0.1)."""
    h, ys, period = _scales(legs)
    pre = simulate(q, 0.0, transient, legs=legs, rtol=rtol)
    if pre["takeoff_times"]:
        raise ValueError(f"q = {q} takes off during the transient")
    a = (float(pre["y"][-1]), float(pre["ydot"][-1]))
    b = (a[0] + delta * h, a[1])
    ra, rb = _pair(q, legs, a, b, beats, dense_per_beat, rtol)
    da, db = ra["dense"], rb["dense"]
    sep = np.hypot((da["y"] - db["y"]) / h, (da["ydot"] - db["ydot"]) / ys)
    both = da["attached"] & db["attached"]
    ok = both & (sep > 0) & (sep < 0.1)
    k = np.flatnonzero(~ok)
    stop = int(k[k > 0][0]) if np.any(k > 0) else sep.size
    tt, ss = da["t"][:stop], sep[:stop]
    m = ss > 0
    rate = float(np.polyfit(tt[m], np.log(ss[m]), 1)[0]) if np.sum(m) > 2 else math.nan
    return Sensitivity(
        q=float(q),
        legs=legs,
        delta=float(delta),
        t=da["t"],
        y_a=da["y"] / h,
        y_b=db["y"] / h,
        separation=sep,
        growth_rate=rate,
        first_break_a=_first(ra["takeoff_times"]),
        first_break_b=_first(rb["takeoff_times"]),
        start_a=a,
        start_b=b,
    )


class TakeoffPair(TypedDict):
    q: float
    legs: int
    delta: float
    found: bool
    t: FloatArray
    y_a: FloatArray
    y_b: FloatArray
    first_break_a: float
    first_break_b: float
    relanded_a: bool
    start_a: tuple[float, float]
    start_b: tuple[float, float]
    beats: int


def takeoff_pair(
    q: float = 3.8,
    *,
    legs: int = 4,
    delta: float = 1e-6,
    candidates: int = 24,
    show_beats: int = 60,
    beats: int = 150,
    dense_per_beat: int = 64,
    rtol: float = 1e-10,
) -> TakeoffPair:
    """Fig 7C's other half: two starts ``delta·H`` apart in y, one of which takes off within
    ``show_beats`` wingbeats while the other stays on the water for all ``beats`` (default
    q = 3.8: mean lift q(1−r)/π just above the weight, so a take-off is for good). Searched
    deterministically over starts ``y0 = −H + (k + 1)·H/100`` (k < ``candidates``), ẏ = 0."""
    h, _, period = _scales(legs)
    for k in range(candidates):
        a = (-h + (k + 1) * h / 100.0, 0.0)
        b = (a[0] + delta * h, 0.0)
        out = simulate_batch(np.array([q, q]), 0.0, beats, legs=legs, y0=np.array([a[0], b[0]]), rtol=rtol)
        fa, fb = (_first(tt) / period for tt in out["takeoff_times"])
        early_a = math.isfinite(fa) and fa <= show_beats and not math.isfinite(fb)
        early_b = math.isfinite(fb) and fb <= show_beats and not math.isfinite(fa)
        if early_a or early_b:
            if early_b:
                a, b = b, a
            ra, rb = _pair(q, legs, a, b, show_beats, dense_per_beat, rtol)
            return TakeoffPair(
                q=float(q), legs=legs, delta=float(delta), found=True,
                t=ra["dense"]["t"], y_a=ra["dense"]["y"] / h, y_b=rb["dense"]["y"] / h,
                first_break_a=_first(ra["takeoff_times"]), first_break_b=_first(rb["takeoff_times"]),
                relanded_a=len(ra["reattach_times"]) > 0, start_a=a, start_b=b, beats=beats,
            )
    empty = np.zeros(0)
    return TakeoffPair(q=float(q), legs=legs, delta=float(delta), found=False, t=empty, y_a=empty, y_b=empty,
                       first_break_a=math.nan, first_break_b=math.nan, relanded_a=False, start_a=(math.nan, math.nan),
                       start_b=(math.nan, math.nan), beats=beats)


def attractor_height(q: float, *, legs: int = 4, transient: int = 200, beats: int = 300, dense_per_beat: int = 64, rtol: float = 1e-9) -> dict[str, float]:
    """Range of ``y/H`` visited on the attractor at ``q`` from rest (can it reach +H?)."""
    h, _, _ = _scales(legs)
    r = simulate(q, 0.0, transient + beats, legs=legs, dense=True, dense_per_beat=dense_per_beat, rtol=rtol)
    d = r["dense"]
    sel = d["t"] >= transient / F_DEFAULT
    return {"q": float(q), "legs": float(legs), "y_min": float(np.min(d["y"][sel]) / h), "y_max": float(np.max(d["y"][sel]) / h),
            "broke": float(len(r["takeoff_times"]) > 0)}


# ---------------------------------------------------------------------------------------------
# 6. Lyapunov exponents (Suppl. Sec. 4)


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
    legs: int = 4,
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
    r = lyapunov(np.asarray(q_values, dtype=np.float64), 0.0, transient=transient, beats=beats, d0=d0,
                 threads=threads, legs=legs, rtol=rtol, y0=y0)
    return LyapunovScan(
        legs=legs,
        q=np.asarray(r["q"], dtype=np.float64),
        exponent=np.asarray(r["exponent"], dtype=np.float64),
        beats=np.asarray(r["beats"], dtype=np.int64),
        broke=np.asarray(r["broke"], dtype=bool),
        transient=transient,
        n_beats=beats,
        d0=d0,
        rtol=rtol,
        elapsed_s=_elapsed(t0),
    )


def saddle_time_fraction(q: float, *, legs: int = 4, y0: Optional[float] = None, transient: int = 300, beats: int = 100, rtol: float = 1e-10) -> dict[str, float]:
    """Fraction of time the claw spends where Suppl. Sec. 4's local Jacobian is a saddle
    (``−H ≤ y < 0``, the region it calls chaotic), on the rest boundary ``y = −H`` itself,
    below ``−H`` and above 0, on the attractor at ``q``."""
    h, _, period = _scales(legs)
    r = simulate(q, 0.0, transient + beats, legs=legs, y0=y0, dense=True, dense_per_beat=256, rtol=rtol)
    d = r["dense"]
    sel = (d["t"] >= transient * period) & d["attached"]
    y = d["y"][sel] / h
    on = np.abs(y + 1.0) < 1e-9
    ly = lyapunov(np.array([q]), 0.0, transient=transient, beats=beats, legs=legs, rtol=rtol, y0=y0)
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


# ---------------------------------------------------------------------------------------------
# 7. Delay plot (Fig 7D)


class DelayPlot(TypedDict):
    q: float
    legs: int
    t: FloatArray
    y: FloatArray
    y_delayed: FloatArray
    strobe: FloatArray
    peaks: FloatArray
    corr_dense: float
    corr_strobe: float
    corr_peaks: float
    samples_per_beat: int


def delay_plot(q: float = 1.48, *, legs: int = 4, transient: int = 200, beats: int = 120, samples_per_beat: int = 26, rtol: float = 1e-9) -> DelayPlot:
    """``y(t)`` against ``y(t + τ)``, τ = one wingbeat, for a simulated trajectory (Fig 7D
    plots the experiment's; 26 samples per wingbeat ≈ the 3000 fps film). Also the stroboscopic
    return map and the per-wingbeat peak heights, with their lag-one correlation coefficients."""
    h, _, period = _scales(legs)
    r = simulate(q, 0.0, transient + beats, legs=legs, dense=True, dense_per_beat=samples_per_beat, rtol=rtol)
    d = r["dense"]
    start = transient * samples_per_beat
    y = d["y"][start:] / h
    t = d["t"][start:]
    k = samples_per_beat
    beats_y = y[: (y.size - 1) // k * k].reshape(-1, k)
    peaks = beats_y.max(axis=1)
    strobe = np.asarray(r["y"])[transient:] / h

    def corr(a: FloatArray, b: FloatArray) -> float:
        return float(np.corrcoef(a, b)[0, 1]) if a.size > 2 and np.std(a) > 0 and np.std(b) > 0 else math.nan

    return DelayPlot(
        q=float(q), legs=legs, t=t[:-k], y=y[:-k], y_delayed=y[k:], strobe=strobe, peaks=peaks,
        corr_dense=corr(y[:-k], y[k:]), corr_strobe=corr(strobe[:-1], strobe[1:]), corr_peaks=corr(peaks[:-1], peaks[1:]),
        samples_per_beat=samples_per_beat,
    )


# ---------------------------------------------------------------------------------------------
# Kinematics for the table: oscillation amplitude, horizontal motion, decoupling


def oscillation_amplitude(q_values: Sequence[float] = (1.2, 1.5, 2.0, 2.5), *, legs: int = 4, transient: int = 100, beats: int = 200,
                          rtol: float = 1e-9, meniscus: str = "literal") -> dict[str, Any]:
    """Per-wingbeat peak-to-peak of ``y`` (µm) on the attractor at each ``q`` (attached only),
    the dominant frequency of ``y`` (Hz) and the oscillations of ``y`` per wingbeat (upward
    crossings of its mean, hysteresis 0.05 H)."""
    h, _, period = _scales(legs)
    k = 128
    res: dict[str, Any] = {"q": list(map(float, q_values)), "meniscus": meniscus, "median_um": [], "p90_um": [], "max_um": [],
                           "dominant_hz": [], "oscillations_per_beat": []}
    for q in q_values:
        r = simulate(float(q), 0.0, transient + beats, legs=legs, dense=True, dense_per_beat=k, rtol=rtol, meniscus=meniscus)
        d = r["dense"]
        y = d["y"][transient * k : (transient + beats) * k].reshape(beats, k)
        att = d["attached"][transient * k : (transient + beats) * k].reshape(beats, k).all(axis=1)
        pp = (y.max(axis=1) - y.min(axis=1))[att] * 1e6
        res["median_um"].append(float(np.median(pp)) if pp.size else math.nan)
        res["p90_um"].append(float(np.percentile(pp, 90)) if pp.size else math.nan)
        res["max_um"].append(float(pp.max()) if pp.size else math.nan)
        yy = y[att].ravel() if att.all() else d["y"][transient * k : (transient + beats) * k]
        spec = np.abs(np.fft.rfft(yy - yy.mean()))
        freqs = np.fft.rfftfreq(yy.size, d=period / k)
        res["dominant_hz"].append(float(freqs[int(np.argmax(spec[1:])) + 1]))
        res["oscillations_per_beat"].append(_count_crossings(yy / h, 0.05) / (yy.size / k))
    res["two_H_um"] = 2e6 * h
    return res


def _count_crossings(y: FloatArray, band: float) -> int:
    """Upward crossings of the mean of ``y`` with hysteresis ``band`` (count a crossing when
    ``y`` rises from below ``mean − band`` to above ``mean + band``): one per oscillation."""
    m = float(np.mean(y))
    n, low = 0, bool(y[0] < m - band)
    for v in y:
        if low and v > m + band:
            n, low = n + 1, False
        elif not low and v < m - band:
            low = True
    return n


def horizontal_kinematics(q_values: Sequence[float] = (1.5, 2.0, 2.5), p_values: Sequence[float] = (1.0, 2.0, 3.0), *, legs: int = 4, duration: float = 0.1, rtol: float = 1e-8) -> dict[str, Any]:
    """From rest, ``x(duration)`` (mm) and the mean speed over the last wingbeat before it
    (m/s) for constant ``(q, p)`` in the chaotic belt (Suppl. Sec. 1 validation (1)–(2)), and
    the terminal mean speed after 100 wingbeats."""
    _, _, period = _scales(legs)
    qq, pp = np.meshgrid(np.asarray(q_values, float), np.asarray(p_values, float), indexing="ij")
    out = simulate_batch(qq.ravel(), pp.ravel(), 100, legs=legs, rtol=rtol)
    t = np.asarray(out["t"][0])
    x = np.asarray(out["x"])
    x_d = np.array([np.interp(duration, t, xi) for xi in x]) * 1e3
    j = int(math.floor(duration / period))
    v_last = (x[:, j] - x[:, j - 1]) / period
    v_term = (x[:, -1] - x[:, -11]) / (10 * period)
    broke = np.array([len(tt) > 0 and tt[0] <= duration for tt in out["takeoff_times"]])
    return {
        "q": qq.ravel(), "p": pp.ravel(), "x_mm": x_d, "speed_last_beat": v_last, "speed_terminal": v_term,
        "broke": broke, "duration": duration,
    }


def decoupling_check(q: float = 3.0, ps: Sequence[float] = (0.0, 0.5, 1.0, 2.0), *, legs: int = 4, rtols: Sequence[float] = (1e-8, 1e-10), beats: int = 400) -> dict[str, Any]:
    """First-break time (wingbeats) at one chaotic ``q`` for several ``p`` and tolerances: the
    paper's check that take-off time is the same for every ``p`` (Suppl. Sec. 1, Validation)."""
    _, _, period = _scales(legs)
    res: dict[str, Any] = {"q": q, "p": list(map(float, ps)), "rtol": list(map(float, rtols)), "first_break_beats": []}
    for rt in rtols:
        out = simulate_batch(np.full(len(ps), q), np.asarray(ps, float), beats, legs=legs, rtol=rt)
        res["first_break_beats"].append([_first(tt) / period for tt in out["takeoff_times"]])
    return res


# ---------------------------------------------------------------------------------------------
# The README reproduction table


class TableRow(TypedDict):
    claim: str
    paper: str
    skimmer: str
    agreement: str
    command: str
    note: str


def _fmt(x: float, nd: int = 3) -> str:
    return "—" if not math.isfinite(x) else f"{x:.{nd}g}"


def _qlist(xs: Sequence[float], n: int = 8) -> str:
    s = ", ".join(f"{x:.3f}" for x in xs[:n])
    return s + (f", … ({len(xs)} in all)" if len(xs) > n else "")


TABLE_KEYS: tuple[str, ...] = (
    "drag", "cl", "bif", "bif_zoom", "bif_y0", "lyap", "opt2", "opt4", "start_scan", "sat148", "sat148_2", "sens", "pair",
    "osc", "osc_sym", "horiz", "decoupling", "saddle", "delay", "lift_thrust", "q637", "q637_2", "below2", "below4",
)


def table_input(key: str, quick: bool = False, threads: Optional[int] = None) -> Any:
    """One input of the reproduction table (``TABLE_KEYS``) at the table's settings (``quick``:
    coarse grids, for tests). ``skimmer.figures`` draws from the same calls, so a figure and the
    table always show the same numbers."""
    h, w = constants()["H"], constants()["weight"]
    tr, rec = (100, 150) if quick else (200, 300)
    if key == "drag":
        return drag_curves(check_speeds=(0.3,) if quick else (0.1, 0.3, 0.6, 1.0, 1.5))
    if key == "cl":
        return lift_coefficient()
    if key == "bif":
        return bifurcation(n_q=80 if quick else 400, transient=tr, record=rec, threads=threads)
    if key == "bif_y0":
        return bifurcation(n_q=80 if quick else 400, transient=tr, record=rec, y0=0.0, threads=threads)
    if key == "bif_zoom":
        return bifurcation(np.linspace(0.98, 1.12, 57 if quick else 281), transient=tr, record=rec, threads=threads)
    if key == "lyap":
        return lyapunov_scan(list(np.linspace(0.5, 4.0, 36 if quick else 176)), transient=100 if quick else 200,
                             beats=100 if quick else 300, threads=threads)
    if key in ("opt2", "opt4"):
        ff = np.arange(10.0, 120.0 + 1e-9, 10.0 if quick else 2.5)
        if quick:
            fq = np.round(np.concatenate([np.arange(0.95, 1.5, 0.05), np.arange(1.5, 4.5 + 1e-9, 0.25)]), 4)
            return optimal_takeoff_frequency(2 if key == "opt2" else 4, q_values=list(fq), f_values=list(ff), threads=threads)
        return optimal_takeoff_frequency(2 if key == "opt2" else 4, f_values=list(ff), threads=threads)
    if key == "start_scan":
        return start_scan(0.99, beats=400 if quick else 1500, window=100 if quick else 200, threads=threads,
                          y0=list(np.linspace(-1.2, 0.95, 12 if quick else 44) * h))
    if key in ("sat148", "sat148_2"):
        return attractor_height(1.48, legs=4 if key == "sat148" else 2, beats=100 if quick else 300)
    if key == "sens":
        return sensitivity(1.48, transient=tr, beats=30 if quick else 60)
    if key == "pair":
        return takeoff_pair(3.8, candidates=4 if quick else 24, beats=80 if quick else 150, show_beats=40 if quick else 60)
    if key in ("osc", "osc_sym"):
        return oscillation_amplitude(beats=50 if quick else 200, meniscus="literal" if key == "osc" else "symmetric")
    if key == "horiz":
        return horizontal_kinematics()
    if key == "decoupling":
        return decoupling_check(beats=150 if quick else 400)
    if key == "saddle":
        return [saddle_time_fraction(q) for q in ((1.013,) if quick else (0.8, 1.01, 1.013, 1.48))]
    if key == "delay":
        return delay_plot(1.48, beats=40 if quick else 120)
    if key == "lift_thrust":
        return lift_thrust(duration=0.1 if quick else 0.3, dense_per_beat=16 if quick else 64)
    if key in ("q637", "q637_2"):
        return simulate(137e-6 / w, 0.0, 4, legs=4 if key == "q637" else 2)
    if key in ("below2", "below4"):
        legs = 2 if key == "below2" else 4
        return min_takeoff_lift(legs, np.round(np.arange(0.9, constants(n_legs=legs)["q_static"] + 0.5, 0.1 if quick else 0.02), 4),
                                threads=threads)
    raise KeyError(f"unknown table input {key!r}; known: {', '.join(TABLE_KEYS)}")


def compute_table_inputs(quick: bool = False, threads: Optional[int] = None, have: Optional[Mapping[str, Any]] = None) -> dict[str, Any]:
    """All of ``TABLE_KEYS`` (taking those already in ``have``)."""
    return {k: have[k] if have is not None and k in have else table_input(k, quick, threads) for k in TABLE_KEYS}


def reproduction_table(quick: bool = False, results: Optional[Mapping[str, Any]] = None, threads: Optional[int] = None) -> list[TableRow]:
    """The README's reproduction table: each quantitative claim of the paper, the paper's
    value, skimmer's, whether they agree, and the command that computes skimmer's value.
    ``results``: :func:`compute_table_inputs`'s dict (computed here when ``None``)."""
    r = dict(results) if results is not None else compute_table_inputs(quick, threads)
    c4, c2 = constants(n_legs=4), constants(n_legs=2)
    h, w = c4["H"], c4["weight"]
    rows: list[TableRow] = []
    fig = "python -m skimmer.figures {} --out DIR"

    def add(claim: str, paper: str, sk: str, agree: str, cmd: str, note: str = "") -> None:
        rows.append(TableRow(claim=claim, paper=paper, skimmer=sk, agreement=agree, command=cmd, note=note))

    def rel(x: float, ref: float) -> float:
        return (x - ref) / ref

    def close(x: float, ref: float, tol: float) -> str:
        e = rel(x, ref)
        return ("agrees" if abs(e) <= tol else "differs") + f" ({100 * e:+.1f} %)"

    # --- constants
    add("Maximum meniscus height H_claw = R ln(2κ⁻¹/R)", "≈ 250 µm (text), 260 µm (Fig 6B)", f"{h * 1e6:.1f} µm",
        close(h * 1e6, 260.0, 0.05), "python -c \"import skimmer; print(skimmer.constants()['H'])\"")
    add("Surface-tension force F = 4·2πσR (4 legs)", "\"several times the body weight\"",
        f"{c4['F'] * 1e6:.1f} µN = {c4['F'] / w:.2f} m g", "agrees", "python -c \"import skimmer; print(skimmer.constants()['F'])\"")
    add("Static take-off lift L_max = 2·2πσR + m g (2 legs)", "73.2 µN (Suppl. Sec. 3); main text: \"2πσR + mg ≈ 73 µN\"",
        f"{(c2['F'] + w) * 1e6:.2f} µN", close((c2["F"] + w) * 1e6, 73.2, 0.01),
        "python -c \"import skimmer; c=skimmer.constants(n_legs=2); print(c['F']+c['weight'])\"",
        f"the main text's formula drops the factor 2 (2πσR + mg = {(c2['F'] / 2 + w) * 1e6:.1f} µN); its number is the 2-leg value")
    add("Static threshold q = L_max/(m g), 2 legs", "3.4", f"{c2['q_static']:.3f}", close(c2["q_static"], 3.4, 0.02),
        "python -c \"import skimmer; print(skimmer.constants(n_legs=2)['q_static'])\"")
    add("Static threshold q, 4 legs", "5.8", f"{c4['q_static']:.3f}", close(c4["q_static"], 5.8, 0.02),
        "python -c \"import skimmer; print(skimmer.constants()['q_static'])\"")
    cl = r["cl"]
    add("Lift coefficient C_L = L_max/(½ρ_air S V_w²)", "1.55", f"{cl['C_L_vw_2p7']:.3f} (V_w = 2.7 m/s); {cl['C_L_vw_exact']:.3f} (V_w = Cω = {cl['vw_exact']:.3f} m/s)",
        close(cl["C_L_vw_2p7"], 1.55, 0.01), "python -c \"from skimmer import analysis; print(analysis.lift_coefficient())\"",
        "arithmetic of the paper's own numbers (S = 11 mm²), no simulation; 1.55 would need S ≈ 10.8 mm² or V_w ≈ 2.67 m/s")
    add("Wingbeat period", "τ = 8.67 ms (text) at f = 116 Hz", f"{c4['period'] * 1e3:.3f} ms (1/116 Hz)", close(c4["period"] * 1e3, 8.67, 0.002),
        "python -c \"import skimmer; print(skimmer.constants()['period'])\"",
        "8.67 ms is 1/115.4 Hz = 26 frames at 3000 fps (Suppl. Sec. 3's ν = 3000/26 Hz); the model's f = 116 Hz gives 8.62 ms")
    # --- drags
    d = r["drag"]
    a = d["at_0p3_uN"]
    add("Air drag at ẋ = 0.3 m/s (airborne drag)", "≈ 6 µN", f"{a['air']:.2f} µN", close(a["air"], 6.0, 0.05), fig.format("drag") + "  (drag.json: at_0p3_uN)",
        f"the core's force functions; they match the core's integrated deceleration to {d['core_check']['max_rel_err']:.1e}")
    add("Capillary–gravity wave drag at 0.3 m/s", "≈ 36 µN", f"{a['capillary']:.2f} µN", close(a["capillary"], 36.0, 0.05), fig.format("drag"))
    add("Interfacial drag at 0.3 m/s, ratio to airborne", "42 µN ≈ 7×", f"A + C = {a['air'] + a['capillary']:.1f} µN = {d['ratio_0p3_air_plus_capillary']:.2f}×; "
        f"with the claws' water drag W = {a['water']:.2f} µN: {a['interfacial']:.1f} µN = {d['ratio_0p3_interfacial']:.2f}×",
        close(a["air"] + a["capillary"], 42.0, 0.05) + " for A + C",
        fig.format("drag"), "the paper's total leaves out the water drag W_x of its own model")
    add("Speed at which air drag equals capillary drag", "≈ 1.52 m/s", f"{d['crossover_speed']:.3f} m/s", close(d["crossover_speed"], 1.52, 0.03), fig.format("drag") + "  (crossover_speed)")
    add("Onset of capillary drag c_min", "0.23 m/s", f"{d['c_min']:.2f} m/s (input; C > 0 only above it)", "agrees (input)", fig.format("drag"))
    # --- regimes
    b, bz = r["bif"], r["bif_zoom"]
    s, sz = regime_summary(b), regime_summary(bz)
    bif_cmd = fig.format("bifurcation") + "  (bifurcation.json: summary)"
    add("Periodic regime below q ≈ 1 (Fig 7A (i))", "periodic, period 1 or ½ wingbeat, below q ≈ 1",
        f"from rest: rests on y = −H (period 1, ẏ = 0) up to q = {sz['q_periodic_max']:.4f}",
        "agrees (the periodic orbit is the rest)" if 0.95 <= sz["q_periodic_max"] <= 1.1 else "differs",
        bif_cmd, "in the literal reading the claw sits on the y = −H switch (Filippov sliding) until the peak lift exceeds the weight; "
        "off-rest starts oscillate instead (see the q = 0.99 row)")
    p3 = [x for x in sz["period3_q"] if 1.0 <= x <= 1.1]
    win = [f"P{int(bz['period'][i])} at {bz['q'][i]:.4f}" for i in range(bz["q"].size) if bz["regime"][i] == PERIODIC and bz["q"][i] > sz["q_first_chaotic"]]
    amp = {round(x["q"], 4): x["amplitude_H"] for x in r["saddle"]}
    add("Period-3 windows between q = 1 and 1.1", "small period-3 regions", f"period 3 at q = {_qlist(p3) if p3 else 'none found'} (grid {bz['q'][1] - bz['q'][0]:.1e}, rtol {bz['rtol']:g})",
        "agrees" if p3 else "differs", fig.format("bifurcation") + "  (bifurcation.json: zoom_summary)",
        f"periodic windows above the onset of aperiodic motion (q = {sz['q_first_chaotic']:.4f}): {', '.join(win) or 'none'}; all other q up to {bz['q'][-1]:.2f} aperiodic. "
        + (f"The period-3 orbit hops {amp[1.013]:.1e} H ({amp[1.013] * h * 1e9:.0f} nm) on y = −H and coexists with the chaotic attractor (at rtol 1e-8 the transient lands on the latter)" if 1.013 in amp else ""))
    edge = (s["q_first_takeoff"] - 2.8) / 2.8
    add("Chaotic belt", "q ≈ 1.1 – 2.8", f"aperiodic and attached from q = {s['q_first_chaotic']:.3f} to the first take-off at q = {s['q_first_takeoff']:.3f}; "
        f"{100 * s['chaotic_fraction_1p1_2p8']:.0f} % of attached q in [1.1, 2.8] aperiodic", f"agrees (upper edge {100 * edge:+.0f} %)" if abs(edge) < 0.1 else f"differs (upper edge {100 * edge:+.0f} %)",
        bif_cmd, f"horizon {b['transient'] + b['record']} wingbeats from rest: the edge moves with the horizon (chaotic transients); the aperiodic motion starts at q = {sz['q_first_chaotic']:.4f} (close-up)")
    add("Take-off beyond q ≈ 2.8 (Fig 7A (iii))", "chaotic, take-off with delay",
        f"{100 * s['takeoff_fraction_2p8_qstatic']:.0f} % of q in [2.8, {c4['q_static']:.2f}] break within {b['transient'] + b['record']} wingbeats; "
        f"still attached: q = {_qlist(s['confined_q_above_first_takeoff'], 6)}", "agrees" if s["takeoff_fraction_2p8_qstatic"] > 0.8 else "partly", bif_cmd,
        "a first break below q ≈ 3.7 is followed by re-landing (mean lift q(1−r)/π < m g)")
    b0 = r["bif_y0"]
    s0 = regime_summary(b0)
    ap0 = s0["confined_approx_periodic_above_first_takeoff"].get("1", [])
    apr = s["confined_approx_periodic_above_first_takeoff"].get("1", [])
    add("Periodic confined regime (iv) between delayed and instant take-off", "periodic, period = wingbeat",
        f"from rest: periodic (to {b['period_tol']:g}) above the first take-off: {_qlist(s['confined_periodic_q_above_first_takeoff']) or 'none'}; period 1 to {b['period_tol_approx']:g}: {_qlist(apr, 5) or 'none'}. "
        f"From y0 = 0 (water level): {len(ap0)} q values in [{min(ap0) if ap0 else math.nan:.2f}, {max(ap0) if ap0 else math.nan:.2f}] stay on a weakly damped near-period-1 orbit just below y = 0",
        "partly" if ap0 or apr else "differs", bif_cmd + "  (y0_0_summary)",
        "a slowly converging period-1 orbit near the water level: reached from y0 = 0 for most q up to the static threshold, from rest only in windows")
    add("Instant take-off (Fig 7A (v))", "at high q (static threshold 5.8)", f"break within 2 wingbeats for q ≥ {s['q_instant_min']:.3f}",
        "agrees (at the static threshold" + f", {100 * rel(s['q_instant_min'], c4['q_static']):+.1f} %)" if abs(rel(s["q_instant_min"], c4["q_static"])) < 0.05 else "differs", bif_cmd)
    ss = r["start_scan"]
    hr = ss["histogram_robust"]
    p4 = hr.get("4", 0)
    top = max(((k, v) for k, v in hr.items() if k != "0"), key=lambda kv: kv[1], default=("0", 0))
    add("Fig 7B: q = 0.99 orbit", "self-intersecting period-4 cycle",
        f"from rest: the rest point (period 1); from {len(ss['y0'])} starts y0 ∈ [−1.2H, 0.95H], ẏ0 = 0: strobe periods {hr} "
        f"(0 = none ≤ 12 to {ss['tol']:g} over wingbeats {ss['beats'] - ss['window']}–{ss['beats']}); most common: period {top[0]} ({top[1]} starts)",
        "agrees" if p4 and p4 >= top[1] else ("partly" if p4 else "differs"), fig.format("phase") + "  (phase.json: start_scan)",
        f"the rest coexists with weakly damped orbits (the only damping is the claws' quadratic water drag); the raw test at {ss['tol']:g} also flags period 4 for "
        f"{ss['histogram'].get('4', 0)} starts, but their 2-step residual is within 3× of the 4-step one: the period-2 orbit not yet converged")
    ly = r["lyap"]
    q148 = float(np.interp(1.48, ly["q"], ly["exponent"]))
    i148 = int(np.argmin(np.abs(b["q"] - 1.48)))
    add("Fig 7B: q = 1.48 chaotic attractor", "chaotic", f"{REGIMES[int(b['regime'][i148])]} at q = {b['q'][i148]:.3f}; largest Lyapunov exponent ≈ {q148:.0f} /s (interpolated)",
        "agrees" if b["regime"][i148] == CHAOTIC and q148 > 0 else "differs", fig.format("phase"))
    sens, pair = r["sens"], r["pair"]
    add("Fig 7C: L = 137 µN is q = 1.48", "L = 137 µN, q = 1.48, f = 116 Hz, r = 0.15, φ = π/2",
        f"137 µN / m g = {137e-6 / w:.2f} (m = 2.2 mg); q = 1.48 is L = {1.48 * w * 1e6:.1f} µN; q = {137e-6 / w:.2f} breaks at t = {_first(r['q637']['takeoff_times']) / c4['period']:.2f} wingbeats (4 legs), "
        f"{_first(r['q637_2']['takeoff_times']) / c4['period']:.2f} (2 legs)", "differs (paper inconsistent)", fig.format("phase"),
        f"L = 137 µN would be q = 1.48 for m = {137e-6 / 1.48 / 9.81 * 1e6:.1f} mg")
    add("Fig 7C: nearby starts diverge, one takes off (q = 1.48)", "one of two close trajectories takes off",
        f"q = 1.48: separation grows at {sens['growth_rate']:.0f} /s but neither can take off (attractor y/H ∈ [{r['sat148']['y_min']:.2f}, {r['sat148']['y_max']:.2f}], 2 legs [{r['sat148_2']['y_min']:.2f}, {r['sat148_2']['y_max']:.2f}]); "
        + (f"at q = {pair['q']:.1f} two starts {pair['delta']:g} H apart: one breaks at {pair['first_break_a'] / c4['period']:.1f} wingbeats"
           f"{' and re-lands' if pair['relanded_a'] else ' and flies off'}, the other stays on the water for all {pair['beats']}" if pair["found"] else "no take-off pair found"),
        "partly" if pair["found"] else "differs", fig.format("phase"), "sensitivity reproduced; the take-off needs q in the delayed take-off band, not 1.48")
    # --- Lyapunov
    ex = ly["exponent"]
    fin = np.isfinite(ex)
    reg = b["regime"]
    lq = ly["q"]
    # compare signs with the bifurcation's classes at the nearest q
    idx = np.clip(np.searchsorted(b["q"], lq), 0, b["q"].size - 1)
    cls = reg[idx]
    chaotic_pos = float(np.mean(ex[fin & (cls == CHAOTIC)] > 0)) if np.any(fin & (cls == CHAOTIC)) else math.nan
    per_neg = float(np.mean(~(ex[cls == PERIODIC] > 0))) if np.any(cls == PERIODIC) else math.nan
    belt = fin & (lq >= 1.1) & (lq <= 2.5)
    sad = {round(x["q"], 4): x for x in r["saddle"]}
    s1013 = sad.get(1.013)
    add("Lyapunov signs {0, +, −} (Suppl. Sec. 4): chaos wherever −H ≤ y < 0",
        "local Jacobian eigenvalues real, opposite signs on −H ≤ y < 0 ⇒ \"every trajectory that lies at least partially\" there is chaotic; low lift ⇒ chaotic",
        f"largest exponent −∞ (superstable rest) for q ≤ {lq[np.flatnonzero(ex != -np.inf)[0] - 1] if np.any(ex != -np.inf) else math.nan:.3f}; "
        f"> 0 for {100 * chaotic_pos:.0f} % of aperiodic q (median {np.median(ex[belt]):.0f} /s over q ∈ [1.1, 2.5]); "
        f"≤ 0 or −∞ for {100 * per_neg:.0f} % of periodic q"
        + (f"; q = 1.013 (period 3) spends {100 * s1013['saddle_region']:.0f} % of its time in −H ≤ y < 0 with exponent {s1013['exponent']:.0f} /s" if s1013 else ""),
        "differs (sign structure of the belt agrees)", fig.format("lyapunov"),
        "local eigenvalues are not Lyapunov exponents: a saddle region does not make every orbit through it chaotic (periodic orbits and the rest on −H pass through it)")
    # --- optimal frequency
    for legs, key, paper, target in ((2, "opt2", "≈ 30 Hz (Discussion: \"Fig. S2A\")", 30.0), (4, "opt4", "≈ 60 Hz (Discussion: \"Fig. 6C\")", 60.0)):
        o = r[key]["first_break"]
        o2 = r[key]["t_to"]
        inside = o["band_lo"] <= target <= o["band_hi"]
        add(f"Frequency minimising the lift needed to take off, {legs} legs", paper,
            f"first break: minimum lift q = {o['q_floor']:.2f} over f ∈ [{o['band_lo']:.1f}, {o['band_hi']:.1f}] Hz (centre {o['band_centre']:.1f} Hz; "
            f"all f within {o['tol']:g} of the floor: {_qlist(list(o['band']), 16)}). Sustained take-off (T_to): q = {o2['q_floor']:.2f} over "
            f"[{o2['band_lo']:.1f}, {o2['band_hi']:.1f}] Hz (all: {_qlist(list(o2['band']), 8)})",
            ("agrees" if inside else "differs") + f" for the first break (band centre {100 * rel(o['band_centre'], target):+.0f} %)",
            fig.format("takeoff_maps") + f"  (takeoff_maps.json: optimal_{legs}legs)",
            "the minimum is a flat floor just above q = 1 across a band of f, so a band, not one frequency. It is the lift to break the meniscus: "
            "a beetle whose mean lift q(1−r)/π is below its weight falls back, so flying off for good needs q > π/(1−r) = 3.70 at any f; "
            "the T_to values (airborne ≥ 20 wingbeats after the last break) below that are long hops. "
            "The Discussion cites Fig 6C (2 legs) for the 4-leg value and Fig S2A (4 legs) for the 2-leg one: the references are swapped")
    bl = [r["below2"], r["below4"]]
    add("Take-off possible below the static lift requirement", "yes: \"take-off is possible even below the static lift requirements\" (Fig 6C–E, S2)",
        "; ".join(f"{int(x['legs'])} legs at 116 Hz: first break within 1 s from q = {x['q_min_first_break']:.2f}, airborne at 1 s from q = {x['q_min_t_to']:.2f} (static {x['q_static']:.2f})" for x in bl),
        ("agrees" if all(x["q_min_first_break"] < x["q_static"] for x in bl) else "differs") + " (meniscus break)",
        "python -c \"from skimmer import analysis; print(analysis.min_takeoff_lift(2), analysis.min_takeoff_lift(4))\"",
        "staying airborne needs mean lift above the weight (q > 3.70 at r = 0.15) whatever the legs, which is above the 2-leg static threshold")
    # --- kinematics
    osc = r["osc"]
    add("Vertical oscillation amplitude", "300–500 µm; peak-to-peak up to ≈ 2H ≈ 500 µm; validation: 0.2–0.5 mm",
        "per-wingbeat peak-to-peak at q = " + ", ".join(f"{q:g}: median {m:.0f}, max {x:.0f} µm" for q, m, x in zip(osc["q"], osc["median_um"], osc["max_um"]))
        + f" (2H = {osc['two_H_um']:.0f} µm)",
        "agrees" if 300.0 <= max(osc["max_um"]) <= 1.2 * osc["two_H_um"] else "differs", "python -c \"from skimmer import analysis; print(analysis.oscillation_amplitude())\"",
        "at the claw; the paper tracked the femur–tibia joint")
    osy = r["osc_sym"]
    fr = np.asarray(osc["dominant_hz"]) / F_DEFAULT
    add("Oscillation frequency", "≈ the wingbeat frequency (116 Hz)",
        "dominant frequency of y at q = " + ", ".join(f"{q:g}: {f:.0f} Hz" for q, f in zip(osc["q"], osc["dominant_hz"]))
        + "; oscillations per wingbeat " + ", ".join(f"{x:.2f}" for x in osc["oscillations_per_beat"]),
        "agrees" if np.all(np.abs(fr - 1) < 0.2) else f"differs (≈ f/{1 / float(np.median(fr)):.1f})",
        "python -c \"from skimmer import analysis; print(analysis.oscillation_amplitude())\"",
        "the literal S(y) has almost no restoring force on [−H, 0): the claw falls freely to −H and bounces off the +F branch, a period set by the bounce, ≈ 2 wingbeats. "
        "The symmetric reading (meniscus='symmetric') oscillates at the wingbeat (" + ", ".join(f"{f:.0f}" for f in osy["dominant_hz"]) + " Hz) but with peak-to-peak only "
        + ", ".join(f"{m:.0f}" for m in osy["median_um"]) + " µm (medians)")
    hz = r["horiz"]
    ok = ~hz["broke"]
    add("Horizontal displacement in ≈ 100 ms", "15–25 mm", f"{hz['x_mm'][ok].min():.1f}–{hz['x_mm'][ok].max():.1f} mm for q ∈ {{1.5, 2, 2.5}}, p ∈ {{1, 2, 3}} (from rest)",
        "agrees" if hz["x_mm"][ok].min() <= 25.0 and hz["x_mm"][ok].max() >= 15.0 else "differs", "python -c \"from skimmer import analysis; print(analysis.horizontal_kinematics())\"")
    add("Mean horizontal speed", "rising to 0.25–0.5 m/s, then levelling off",
        f"{hz['speed_last_beat'][ok].min():.2f}–{hz['speed_last_beat'][ok].max():.2f} m/s at 100 ms, terminal {hz['speed_terminal'][ok].min():.2f}–{hz['speed_terminal'][ok].max():.2f} m/s (same grid)",
        ("agrees" if hz["speed_terminal"][ok].max() >= 0.45 else ("partly (lower end)" if hz["speed_terminal"][ok].max() >= 0.25 else "differs")), "python -c \"from skimmer import analysis; print(analysis.horizontal_kinematics())\"",
        "0.5 m/s needs p·q ≈ 17 (mean thrust pq(1−r)/π m g against A + W + C ≈ 103 µN); the speed saturates within ~5 wingbeats rather than rising linearly")
    lt = r["lift_thrust"]
    took = [f"{p:g}" for p, fb in zip(lt["p"], lt["first_break"]) if math.isfinite(fb)]
    stay = [f"{p:g}" for p, fb in zip(lt["p"], lt["first_break"]) if not math.isfinite(fb)]
    add("Fig 6B: constant total force, low p takes off, high p stays", "take off at low p, confined at high p",
        f"q√(1+p²) = {lt['total']:g}: breaks within {lt['duration'] * 1e3:.0f} ms for p = {', '.join(took)}; stays for p = {', '.join(stay)}",
        "agrees" if took and stay and max(abs(float(x)) for x in took) < min(abs(float(x)) for x in stay) else "differs", fig.format("lift_thrust"),
        "p and −p give the same vertical motion (backward flight)")
    dc = r["decoupling"]
    add("Validation: take-off time the same for every p (decoupling)", "repeatably constant for a given L",
        "first break (wingbeats) at q = 3, p = " + ", ".join(f"{p:g}" for p in dc["p"]) + ": "
        + "; ".join(f"rtol {rt:g}: " + ", ".join(_fmt(x, 4) for x in row) for rt, row in zip(dc["rtol"], dc["first_break_beats"])),
        "differs in the chaotic regime" if len({_fmt(x, 4) for row in dc["first_break_beats"] for x in row}) > 1 else "agrees", "python -c \"from skimmer import analysis; print(analysis.decoupling_check())\"",
        "the vertical equations do not contain p, but chaos amplifies the integrator's tolerance-level differences (the ẋ = c_min events change the steps), so chaotic take-off times are not reproducible across p or rtol")
    dl = r["delay"]
    add("Fig 7D: delay plot, no repeated structure", "experimental y(t) vs y(t+τ): uncorrelated",
        f"simulated q = 1.48: corr(y(t), y(t+τ)) = {dl['corr_dense']:.2f}, strobe return map corr {dl['corr_strobe']:.2f}, peak heights lag-1 corr {dl['corr_peaks']:.2f}",
        "not comparable (experiment)", fig.format("delay"), "the model's chaos is low-dimensional: its delay plot is a structured band, not a cloud")
    return rows


def table_markdown(rows: Sequence[TableRow]) -> str:
    """The rows as a GitHub markdown table."""
    def esc(s: str) -> str:
        return s.replace("|", "\\|")

    out = ["| claim | paper | skimmer | agreement | command | note |", "|---|---|---|---|---|---|"]
    for r in rows:
        cells = (r["claim"], r["paper"], r["skimmer"], r["agreement"], f"`{r['command']}`", r["note"])
        out.append("| " + " | ".join(esc(c) for c in cells) + " |")
    return "\n".join(out) + "\n"
