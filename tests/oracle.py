"""An independent, slow, pure-Python oracle of skimmer's interfacial-flight model.

Written from the model specification (``docs/model.md``) only (the Rust core in ``src/`` was not read), for
cross-checking ``skimmer.simulate`` and the environments in tests.

Integrator: scipy's DOP853 (``scipy.integrate.DOP853``, the stepper that
``solve_ivp(method="DOP853")`` drives), stepped here by hand rather than through
``solve_ivp(events=...)`` because (a) a stretch that starts exactly on a switch (every restart
does) makes solve_ivp's brentq return the start time again when the claw comes back within the
first step, and (b) solve_ivp takes the event state from the dense output, whose error DOP853
does not control (at rtol 1e-10 that cost ~1e-9 scaled per bounce in the chattering literal
cases). Every switch of the model is handled by restarting in the new mode:

* stroke reversals ``sin(2πft+φ) = 0`` and wingbeat boundaries are known times: the
  integration is split there;
* ``y = -H``, ``y = 0``, ``y = +H`` (break → detached unless ``wetted``), re-attachment at
  ``y = 0`` when detached, ``|ẋ| = c_min``, and ``ẋ = 0``, ``ẏ = 0`` (the sign branch of the
  quadratic drags ``v|v|``, whose second derivative jumps there): events. Each is bracketed on
  the step's dense output (8 samples a step, geometric ones near a start on a switch),
  located with brentq, then the step is re-integrated to the root and the root polished by
  Newton steps along the flow, and the crossed coordinate snapped onto the switch;
* each integration stretch uses one fixed branch of every piecewise formula (the mode:
  contact state, ``y`` branch, ``ẋ`` branch of the wave drag, drag sign branches, stroke sign,
  q and p), so no stage straddles a jump;
* Filippov sliding at ``y = -H`` and ``y = 0``: entered when the claw reaches the switch with
  ``|ẏ| < 1e-4 m/s`` and both one-sided accelerations point into it (``ẏ`` set to 0, ``y``
  held); left when the one-sided acceleration of one side turns outward (the time is a root
  of the analytic wing force, since ``y`` and ``ẏ`` are frozen), into that side.

Tolerances: ``rtol`` and ``atol = rtol × (1 mm, c_min, H, 2πfH)`` for ``(x, ẋ, y, ẏ)``; steps
are capped at 1/32 wingbeat (DOP853's automatic first step after a restart was seen to take
1.1 ms at rtol 1e-10 and pass its error estimate with a 4e-8 scaled error).
"""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq

__all__ = ["Model", "simulate_oracle", "OracleEnv", "CAPTURE_SPEED"]

CAPTURE_SPEED = 1e-4  # m/s, the specification's capture speed for Filippov sliding
MAX_STEP_PER_PERIOD = 1.0 / 32.0  # largest DOP853 step, in wingbeat periods (see _Sim)

# y branches while attached
_BELOW = 0  # y < -H          S = +F
_MID = 1  # -H <= y < 0       S = +F sech((y - H)/R)  (symmetric: sech((|y| - H)/R))
_UP = 2  # 0 <= y <= H        S = -F sech((y - H)/R)
_WET = 3  # y > H (wetted)    S = -F
# xdot branches while attached
_XNEG, _XSLOW, _XPOS = 0, 1, 2  # xdot < -c_min, |xdot| <= c_min, xdot > c_min

_MAX_EVENTS_PER_BEAT = 200_000


def _sech(z: float) -> float:
    return 1.0 / math.cosh(z)


class Model:
    """The model's parameters (defaults: G. nymphaeae) and derived constants."""

    def __init__(
        self,
        legs: int = 4,
        r: float = 0.15,
        f: float = 116.0,
        meniscus: str = "literal",
        wetted: bool = False,
        **over: float,
    ) -> None:
        if meniscus not in ("literal", "symmetric"):
            raise ValueError(f"meniscus must be 'literal' or 'symmetric', got {meniscus!r}")
        self.m = over.get("mass", 2.2e-6)
        self.g = over.get("gravity", 9.81)
        self.sigma = over.get("sigma", 0.072)
        self.R = over.get("r_claw", 57e-6)
        self.kinv = over.get("capillary_length", 2.709e-3)
        self.c = over.get("c_min", 0.23)
        self.rho_w = over.get("rho_water", 1000.0)
        self.rho_a = over.get("rho_air", 1.2)
        self.cd_body = over.get("cd_body", 1.5)
        self.a = over.get("body_a", 6e-3)
        self.b = over.get("body_b", 4e-3)
        self.cd_leg = over.get("cd_leg", 3.0)
        self.legs = int(legs)
        self.r = float(r)
        self.f = float(f)
        self.meniscus = meniscus
        self.wetted = bool(wetted)
        # derived
        self.mg = self.m * self.g
        self.F = self.legs * 2.0 * math.pi * self.sigma * self.R
        self.H = self.R * math.log(2.0 * self.kinv / self.R)
        self.ydot_scale = 2.0 * math.pi * self.f * self.H
        self.kA = 0.5 * self.rho_a * self.cd_body * math.pi * self.a * self.b  # A_x = kA xd|xd|
        self.kW = self.legs * 0.5 * self.rho_w * self.cd_leg * math.pi * self.R**2  # W = kW v|v|
        self.kC = self.legs * self.rho_w * self.c**2 * self.kinv * 2.0 * self.R  # C = kC sqrt(..)
        if self.meniscus == "literal":
            self.rest_height = -self.H
        else:  # lower branch of F sech((|y| - H)/R) = m g, -H <= y < 0
            self.rest_height = -(self.H - self.R * math.acosh(self.F / self.mg))

    # surface tension on a fixed branch
    def S(self, y: float, yb: int) -> float:
        if yb == _BELOW:
            return self.F
        if yb == _MID:
            if self.meniscus == "literal":
                return self.F * _sech((y - self.H) / self.R)
            return self.F * _sech((abs(y) - self.H) / self.R)
        if yb == _UP:
            return -self.F * _sech((y - self.H) / self.R)
        return -self.F  # _WET

    def Ax(self, xd: float) -> float:
        """Air drag on the body."""
        return self.kA * xd * abs(xd)

    def Cx(self, xd: float, xb: int) -> float:
        """Capillary-gravity wave drag on the wave-drag branch xb."""
        if xb == _XPOS:
            return self.kC * math.sqrt(max(xd / self.c - 1.0, 0.0))
        if xb == _XNEG:
            return -self.kC * math.sqrt(max(-xd / self.c - 1.0, 0.0))
        return 0.0


class _Sim:
    """The hybrid state and the event-driven integration of one run."""

    def __init__(self, model: Model, phi: float, rtol: float) -> None:
        self.M = model
        self.phi = float(phi)
        self.w = 2.0 * math.pi * model.f
        self.rtol = float(rtol)
        M = model
        self.atol = self.rtol * np.array([1e-3, M.c, M.H, M.ydot_scale])
        # DOP853's automatic first step after a restart can be huge and still pass its embedded
        # error estimate (seen: a 1.1 ms step at rtol 1e-10 with a 4e-8 scaled error): cap it
        self.max_step = MAX_STEP_PER_PERIOD / model.f
        self.t = 0.0
        self.s = np.zeros(4)  # x, xd, y, yd
        self.attached = True
        self.yb = _MID  # y branch (attached, not sliding)
        self.xb = _XSLOW  # xdot branch of the wave drag (attached)
        self.sx = 1.0  # sign branch of xd|xd| (air and water drag)
        self.sy = 1.0  # sign branch of yd|yd| (water drag, attached)
        self.slide: Optional[float] = None  # the switch y = b while sliding on it
        self.takeoff_times: list[float] = []
        self.reattach_times: list[float] = []
        self.n_events = 0
        self.n_steps = 0
        self.log: Optional[list[tuple[float, str, Any]]] = None  # set to [] to record events

    def _log(self, what: str) -> None:
        if self.log is not None:
            self.log.append((self.t, what, (self.s.copy(), self.attached, self.yb, self.xb, self.slide)))

    # ---- branches ------------------------------------------------------------------------
    def _branch_of(self, y: float) -> int:
        H = self.M.H
        if y < -H:
            return _BELOW
        if y < 0.0:
            return _MID
        if y <= H:
            return _UP
        return _WET

    def _xbranch_of(self, xd: float) -> int:
        c = self.M.c
        if xd > c:
            return _XPOS
        if xd < -c:
            return _XNEG
        return _XSLOW

    def _sides(self, b: float) -> tuple[int, int]:
        """(branch below, branch above) the switch y = b."""
        if b == -self.M.H:
            return _BELOW, _MID
        if b == 0.0:
            return _MID, _UP
        return _UP, _WET  # b = +H

    def _Ly(self, t: float, q: float, down: Optional[bool] = None) -> float:
        s = math.sin(self.w * t + self.phi)
        if down is None:
            down = s >= 0.0
        L = q * self.M.mg
        return L * s if down else self.M.r * L * s

    def _acc_side(self, Ly: float, b: float, yb: int) -> float:
        """One-sided vertical acceleration at y = b, ẏ = 0, on branch yb (attached)."""
        M = self.M
        return (Ly - M.mg + M.S(b, yb)) / M.m

    def _both_in(self, Ly: float, b: float) -> bool:
        lo, hi = self._sides(b)
        return self._acc_side(Ly, b, lo) > 0.0 and self._acc_side(Ly, b, hi) < 0.0

    def _set_signs(
        self, Ly: float, p: float, flip_x: bool = False, flip_y: bool = False, at_start: bool = False
    ) -> None:
        """Sign branches of the quadratic drags v|v|: flipped when the velocity crossed zero,
        else the velocity's sign; at zero velocity kept (at the start: the acceleration's). A
        wrong guess at zero velocity corrects itself: the claw crosses the switch at once."""
        M = self.M
        xd, y, yd = self.s[1], self.s[2], self.s[3]
        if flip_x:
            self.sx = -self.sx
        elif xd != 0.0:
            self.sx = math.copysign(1.0, xd)
        elif at_start and p * Ly != 0.0:  # all drags vanish at xd = 0
            self.sx = math.copysign(1.0, p * Ly)
        if not self.attached or self.slide is not None:
            return
        if flip_y:
            self.sy = -self.sy
        elif yd != 0.0:
            self.sy = math.copysign(1.0, yd)
        elif at_start:
            ay = Ly - M.mg + M.S(y, self.yb)
            if ay != 0.0:
                self.sy = math.copysign(1.0, ay)

    def _resolve_on_boundary(self, b: float, v: float, Ly: float, came_from: Optional[int]) -> None:
        """Attached, claw at y = b (snapped) with vertical speed v: sets the y mode."""
        lo, hi = self._sides(b)
        if b != self.M.H and abs(v) < CAPTURE_SPEED and self._both_in(Ly, b):
            self.slide = b
            self.s[3] = 0.0
            return
        self.slide = None
        if came_from is not None:  # a crossing: on to the other side
            self.yb = hi if came_from == lo else lo
        elif v > 0.0:
            self.yb = hi
        elif v < 0.0:
            self.yb = lo
        else:
            self.yb = hi if self._acc_side(Ly, b, hi) > 0.0 else lo

    def init_state(self, x: float, xd: float, y: float, yd: float, q: float, p: float) -> None:
        M = self.M
        for b in (-M.H, 0.0, M.H):  # an exact start on a switch (allowing for rounding of H)
            if abs(y - b) <= 1e-12 * M.H:
                y = b
        self.s = np.array([x, xd, y, yd], dtype=float)
        self.attached = True
        self.slide = None
        self.xb = self._xbranch_of(xd)
        Ly = self._Ly(self.t, q)
        if y > M.H and not M.wetted:
            self.attached = False
        elif y == M.H and not M.wetted and yd > 0.0:
            self.attached = False
            self.takeoff_times.append(self.t)
        elif y == M.H and M.wetted:
            self.yb = _WET if yd > 0.0 else _UP
        elif y in (-M.H, 0.0):
            self._resolve_on_boundary(y, yd, Ly, None)
        else:
            self.yb = self._branch_of(y)
        self._set_signs(Ly, p, at_start=True)

    # ---- right-hand side and switching functions of the current mode ---------------------
    def _make_rhs(self, q: float, p: float, down: bool):
        M = self.M
        m, mg, kA, kW = M.m, M.mg, M.kA, M.kW
        w, phi = self.w, self.phi
        Lamp = q * mg * (1.0 if down else M.r)
        sin, sqrt = math.sin, math.sqrt
        sx, sy = self.sx, self.sy
        if not self.attached:

            def rhs(t, s):
                Ly = Lamp * sin(w * t + phi)
                xd = s[1]
                return np.array([xd, (p * Ly - sx * kA * xd * xd) / m, s[3], (Ly - mg) / m])

            return rhs
        xb, c, kC = self.xb, M.c, M.kC
        sliding = self.slide is not None
        yb = self.yb
        S = M.S
        kAW = kA + kW

        def rhs(t, s):
            Ly = Lamp * sin(w * t + phi)
            xd = s[1]
            if xb == _XPOS:
                C = kC * sqrt(max(xd / c - 1.0, 0.0))
            elif xb == _XNEG:
                C = -kC * sqrt(max(-xd / c - 1.0, 0.0))
            else:
                C = 0.0
            ax = (p * Ly - sx * kAW * xd * xd - C) / m
            if sliding:
                return np.array([xd, ax, 0.0, 0.0])
            yd = s[3]
            ay = (Ly - mg - sy * kW * yd * yd + S(s[2], yb)) / m
            return np.array([xd, ax, yd, ay])

        return rhs

    def _events(self) -> list[tuple[int, float, float, str]]:
        """(component, sign, switch, name): g = sign·(state[component] − switch) ≥ 0 while the
        mode is valid; the event is g turning negative."""
        M = self.M
        ev: list[tuple[int, float, float, str]] = [(1, self.sx, 0.0, "vx")]
        if not self.attached:
            ev.append((2, 1.0, 0.0, "land"))
            return ev
        if self.slide is None:
            ev.append((3, self.sy, 0.0, "vy"))
            if self.yb == _BELOW:
                ev.append((2, -1.0, -M.H, "y"))
            elif self.yb == _MID:
                ev.append((2, 1.0, -M.H, "y"))
                ev.append((2, -1.0, 0.0, "y"))
            elif self.yb == _UP:
                ev.append((2, 1.0, 0.0, "y"))
                ev.append((2, -1.0, M.H, "y"))
            else:
                ev.append((2, 1.0, M.H, "y"))
        if self.xb == _XNEG:
            ev.append((1, -1.0, -M.c, "x"))
        elif self.xb == _XSLOW:
            ev.append((1, 1.0, -M.c, "x"))
            ev.append((1, -1.0, M.c, "x"))
        else:
            ev.append((1, 1.0, M.c, "x"))
        return ev

    # ---- sliding exit (y, ẏ frozen: the one-sided accelerations depend on t only) --------
    def _slide_exit(self, t0: float, t1: float, q: float, down: bool) -> tuple[float, Optional[int]]:
        """First t in [t0, t1] where a one-sided acceleration points outward, and that side."""
        b = self.slide
        lo, hi = self._sides(b)
        M = self.M
        thr_up = M.mg - M.S(b, hi)  # a_above > 0  <=>  Ly > thr_up
        thr_dn = M.mg - M.S(b, lo)  # a_below < 0  <=>  Ly < thr_dn

        def out(t: float) -> Optional[int]:
            Ly = self._Ly(t, q, down)
            if self._acc_side(Ly, b, hi) > 0.0:
                return hi
            if self._acc_side(Ly, b, lo) < 0.0:
                return lo
            return None

        side = out(t0)
        if side is not None:
            return t0, side
        # Ly(t) is unimodal on a stroke stretch: split at the |sin| = 1 peaks, monotone pieces
        pts = [t0]
        k = math.ceil(((self.w * t0 + self.phi) - math.pi / 2) / math.pi)
        while True:
            tp = (math.pi / 2 + k * math.pi - self.phi) / self.w
            if tp >= t1:
                break
            if tp > t0:
                pts.append(tp)
            k += 1
        pts.append(t1)
        for a, bnd in zip(pts[:-1], pts[1:]):
            best: Optional[float] = None
            for thr, sgn in ((thr_up, 1.0), (thr_dn, -1.0)):
                g = lambda t, thr=thr, sgn=sgn: sgn * (self._Ly(t, q, down) - thr)
                if g(a) <= 0.0 < g(bnd):
                    tr = brentq(g, a, bnd, xtol=1e-18, rtol=8.9e-16, maxiter=200)
                    for _ in range(64):  # onto the outward side (rounding)
                        if out(tr) is not None or tr >= bnd:
                            break
                        tr = float(np.nextafter(tr, np.inf))
                    if best is None or tr < best:
                        best = tr
            if best is not None:
                side = out(best)
                if side is None:
                    Ly = self._Ly(best, q, down)
                    side = hi if abs(Ly - thr_up) < abs(Ly - thr_dn) else lo
                return best, side
        return t1, None

    def _leave_slide(self, side: int) -> None:
        self.yb = side
        self.slide = None
        self.s[3] = 0.0
        self.sy = 1.0 if side == self._sides(self.s[2])[1] else -1.0
        self._log("slide-exit")

    # ---- integration ---------------------------------------------------------------------
    def _integrate(self, rhs, t0: float, y0: np.ndarray, t1: float) -> np.ndarray:
        """DOP853 from (t0, y0) to t1, returning the step end point (whose error is
        controlled, unlike the dense output's)."""
        if t1 == t0:
            return y0.copy()
        sv = DOP853(rhs, t0, y0.copy(), t1, rtol=self.rtol, atol=self.atol, max_step=self.max_step)
        while sv.status == "running":
            sv.step()
            self.n_steps += 1
        if sv.status == "failed":
            raise RuntimeError(f"DOP853 failed at t = {sv.t}")
        return sv.y.copy()

    def _refine(self, rhs, ta: float, ya: np.ndarray, tr: float, comp: int, bnd: float) -> tuple[float, np.ndarray]:
        """Event near tr (a root on the dense output of the step from (ta, ya)): re-integrates
        to tr, then polishes the root with Newton steps along the flow."""
        y = self._integrate(rhs, ta, ya, tr)
        tol = 1e-3 * self.atol[comp]
        for _ in range(4):
            gval = y[comp] - bnd
            if abs(gval) <= tol:
                break
            rate = float(rhs(tr, y)[comp])
            if rate == 0.0:
                break
            dt = -gval / rate
            if not abs(dt) < 1e-3 / self.M.f or tr + dt < ta:
                break
            y = self._integrate(rhs, tr, y, tr + dt)
            tr = tr + dt
        return tr, y

    def run_stretch(self, t_end: float, q: float, p: float, down: bool) -> None:
        """Integrates to t_end with a fixed stroke sign, q and p, restarting at every event."""
        M = self.M
        n_ev = 0
        while self.t < t_end:
            if n_ev > _MAX_EVENTS_PER_BEAT:
                raise RuntimeError(f"Zeno guard: more than {_MAX_EVENTS_PER_BEAT} events near t = {self.t}")
            t_bound = t_end
            exit_side = None
            if self.attached and self.slide is not None:
                t_bound, exit_side = self._slide_exit(self.t, t_end, q, down)
                if t_bound <= self.t:  # leave sliding now
                    self._leave_slide(exit_side)
                    n_ev += 1
                    self.n_events += 1
                    continue
            events = self._events()
            rhs = self._make_rhs(q, p, down)
            solver = DOP853(rhs, self.t, self.s.copy(), t_bound, rtol=self.rtol, atol=self.atol, max_step=self.max_step)
            # switches the stretch starts on (g = 0): their first crossing is a return, found
            # after a sample on the valid side (geometric samples near the start)
            on_start = any(e[1] * (self.s[e[0]] - e[2]) == 0.0 for e in events)
            hit = None
            first = True
            while solver.status == "running":
                y_old = solver.y.copy()
                msg = solver.step()
                if solver.status == "failed":
                    raise RuntimeError(f"DOP853 failed at t = {solver.t}: {msg}")
                self.n_steps += 1
                ta, tb = solver.t_old, solver.t
                sol = solver.dense_output()
                if first and on_start:
                    u = np.concatenate([2.0 ** -np.arange(30, 0, -1), np.arange(1, 17) / 16.0])
                else:
                    u = np.arange(1, 9) / 8.0
                ts = ta + (tb - ta) * u
                ts[-1] = tb
                Y = sol(ts)
                Y[:, -1] = solver.y
                best = None
                for i, (comp, sgn, bnd, name) in enumerate(events):
                    g = sgn * (Y[comp] - bnd)
                    bad = np.nonzero(g < 0.0)[0]
                    if bad.size == 0:
                        continue
                    j = int(bad[0])
                    if j == 0:
                        lo_t = ta
                        g_lo = sgn * (y_old[comp] - bnd)
                    else:
                        lo_t = float(ts[j - 1])
                        g_lo = float(g[j - 1])
                    if g_lo <= 0.0:
                        tr = lo_t  # on the switch at a sample (or the start): crossing there
                    else:
                        fun = lambda tt, comp=comp, sgn=sgn, bnd=bnd: sgn * (float(sol(tt)[comp]) - bnd)
                        tr = brentq(fun, lo_t, float(ts[j]), xtol=1e-18, rtol=8.9e-16, maxiter=200)
                    if best is None or tr < best[0]:
                        best = (tr, i)
                first = False
                if best is not None:
                    hit = (best[0], best[1], ta, y_old)
                    break
            if hit is None:
                self.t = t_bound
                self.s = solver.y.copy()
                if exit_side is not None and t_bound < t_end:  # sliding ends at t_bound
                    self._leave_slide(exit_side)
                    n_ev += 1
                    self.n_events += 1
                continue
            tr, i, ta, y_old = hit
            comp, sgn, bnd, name = events[i]
            tr, st = self._refine(rhs, ta, y_old, tr, comp, bnd)
            st[comp] = bnd
            self.t = tr
            self.s = st
            n_ev += 1
            self.n_events += 1
            Ly = self._Ly(tr, q, down)
            flip_x = flip_y = False
            if name == "vx":
                flip_x = True
            elif name == "vy":
                flip_y = True
            elif name == "x":
                self.xb = (_XPOS if bnd > 0 else _XNEG) if self.xb == _XSLOW else _XSLOW
            elif name == "land":
                self.attached = True
                self.reattach_times.append(tr)
                self.xb = self._xbranch_of(st[1])
                self._resolve_on_boundary(0.0, st[3], Ly, _UP)
            else:  # y switch
                if bnd == M.H and self.yb == _UP and not M.wetted:
                    self.attached = False
                    self.slide = None
                    self.takeoff_times.append(tr)
                else:
                    self._resolve_on_boundary(bnd, st[3], Ly, self.yb)
            self._set_signs(Ly, p, flip_x, flip_y)
            self._log(f"{name}={bnd:+.3e}")

    def run_beat(self, t0: float, t1: float, q: float, p: float) -> None:
        """Integrates [t0, t1] with (q, p), split at the stroke reversals."""
        w, phi = self.w, self.phi
        cuts = [t0]
        n = math.ceil((w * t0 + phi) / math.pi)
        tol = 1e-12 / self.M.f
        while True:
            tr = (n * math.pi - phi) / w
            if tr >= t1 - tol:
                break
            if tr > t0 + tol:
                cuts.append(tr)
            n += 1
        cuts.append(t1)
        self.t = t0
        for a, b in zip(cuts[:-1], cuts[1:]):
            down = math.sin(w * 0.5 * (a + b) + phi) >= 0.0
            self.run_stretch(b, q, p, down)
            self.t = b


def _sched(name: str, v: Any, n: int) -> np.ndarray:
    a = np.atleast_1d(np.asarray(v, dtype=float))
    if a.ndim != 1 or (a.size != 1 and a.size != n):
        raise ValueError(f"`{name}` must be a scalar or an array of length {n}")
    return np.broadcast_to(a, (n,)) if a.size == 1 else a


def simulate_oracle(
    q: Any,
    p: Any,
    n_wingbeats: int,
    *,
    legs: int = 4,
    r: float = 0.15,
    phi: float = math.pi / 2,
    f: float = 116.0,
    y0: Optional[float] = None,
    ydot0: float = 0.0,
    xdot0: float = 0.0,
    meniscus: str = "literal",
    rtol: float = 1e-10,
    wetted: bool = False,
    _debug_log: Optional[list] = None,
) -> dict[str, Any]:
    """Open-loop run of the model, same conventions and keys as ``skimmer.simulate``."""
    n = int(n_wingbeats)
    qa = _sched("q", q, n)
    pa = _sched("p", p, n)
    M = Model(legs=legs, r=r, f=f, meniscus=meniscus, wetted=wetted)
    sim = _Sim(M, phi, rtol)
    if _debug_log is not None:
        sim.log = _debug_log
    ystart = M.rest_height if y0 is None else float(y0)
    sim.init_state(
        0.0,
        float(xdot0),
        ystart,
        0.0 if y0 is None else float(ydot0),
        float(qa[0]) if n else 0.0,
        float(pa[0]) if n else 0.0,
    )
    out = {k: np.zeros(n + 1) for k in ("t", "x", "xdot", "y", "ydot")}
    att = np.zeros(n + 1, dtype=bool)

    def record(k: int) -> None:
        out["t"][k] = sim.t
        out["x"][k], out["xdot"][k], out["y"][k], out["ydot"][k] = sim.s
        att[k] = sim.attached

    record(0)
    for k in range(n):
        t0, t1 = k / M.f, (k + 1) / M.f
        sim.run_beat(t0, t1, float(qa[k]), float(pa[k]))
        record(k + 1)
    out["attached"] = att
    out["takeoff_times"] = list(sim.takeoff_times)
    out["reattach_times"] = list(sim.reattach_times)
    out["stats"] = {"steps": sim.n_steps, "events": sim.n_events}
    return out


class OracleEnv:
    """One wingbeat per step; stroke phase 0 at every step boundary (φ = 0 at t = 0)."""

    def __init__(self, legs: int = 4, rtol: float = 1e-6, meniscus: str = "literal", wetted: bool = False) -> None:
        self.M = Model(legs=legs, meniscus=meniscus, wetted=wetted)
        self.rtol = float(rtol)
        self.sim: Optional[_Sim] = None
        self.k = 0

    def reset(self, y: float, ydot: float, xdot: float) -> None:
        self.sim = _Sim(self.M, 0.0, self.rtol)
        self.k = 0
        self.sim.init_state(0.0, float(xdot), float(y), float(ydot), 0.0, 0.0)

    def state(self) -> np.ndarray:
        s = self.sim
        return np.array([s.s[2], s.s[3], s.s[1], 1.0 if s.attached else 0.0])

    def step(self, q: float, p: float) -> np.ndarray:
        if self.sim is None:
            raise RuntimeError("reset() first")
        f = self.M.f
        t0, t1 = self.k / f, (self.k + 1) / f
        self.sim.run_beat(t0, t1, float(q), float(p))
        self.k += 1
        return self.state()
