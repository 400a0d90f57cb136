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

The oracle's parts: ``tests/oracle_model.py`` (the model's parameters and forces, and the hybrid
state's modes), ``tests/oracle_sim.py`` (the event-driven integration of one run) and this
module, the entry point (``simulate_oracle``, ``OracleEnv``).
"""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

from oracle_model import CAPTURE_SPEED, Model  # tests/ is on sys.path wherever the oracle is imported
from oracle_sim import _Sim

__all__ = ["Model", "simulate_oracle", "OracleEnv", "CAPTURE_SPEED", "PHYSICS_KEYWORDS", "physics_keywords"]

PHYSICS_KEYWORDS = {"n_legs": "legs", "r": "r", "frequency": "f", "meniscus": "meniscus", "wetted": "wetted"}
"""The keys of a physics table (``envs/beetle.toml``, ``env.config["physics"]``) that
:func:`simulate_oracle` takes as keywords (named as ``skimmer.simulate`` names them), with those names."""


def physics_keywords(physics: dict[str, Any]) -> dict[str, Any]:
    """The :data:`PHYSICS_KEYWORDS` of ``physics`` as keyword arguments of :func:`simulate_oracle`
    and ``skimmer.simulate``."""
    return {kw: physics[key] for key, kw in PHYSICS_KEYWORDS.items()}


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
