"""The oracle's integration (tests/oracle.py): ``_Sim``, the hybrid state and the event-driven
DOP853 integration of one run, restarted in the new mode at every switch (the module docstring
of tests/oracle.py says how)."""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq

from oracle_model import _MAX_EVENTS_PER_BEAT, _MID, _UP, _XNEG, _XPOS, _XSLOW, MAX_STEP_PER_PERIOD, Model, _Modes


class _Sim(_Modes):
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
