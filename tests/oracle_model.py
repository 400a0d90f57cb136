"""The oracle's model (tests/oracle.py; written from docs/model.md only): its parameters and derived
constants, the piecewise forces on a fixed branch (``Model``), and the hybrid state's modes
(``_Modes``: the y and xdot branches, entering Filippov sliding, the drags' sign branches, and the
right-hand side and switching functions of the current mode)."""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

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


class _Modes:
    """The modes of ``_Sim``'s hybrid state (tests/oracle_sim.py, whose ``__init__`` sets the state
    these methods read and set): which branch of every piecewise formula holds, and the
    right-hand side and switching functions of that mode."""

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
