"""What the renderer draws: :class:`RenderState`, and :func:`state_of` to build one from an env.

Every physical size comes from the env (its resolved constants and config); the renderer keeps
no copy of the model's numbers. The model is specified in docs/model.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Mapping, Optional

__all__ = ["RenderState", "state_of", "default_constants"]


@dataclass(frozen=True)
class RenderState:
    """What the renderer needs from the simulator (SI units)."""

    y: float  # claw height above the undisturbed water level, m (negative = below)
    ydot: float  # claw vertical velocity, m/s (small velocity arrow)
    x: float  # forward position, m (scrolls the water texture)
    attached: bool  # meniscus exists (claw pinned) or airborne
    H: float  # maximum meniscus height before break, m (the env's constants["H"])
    r_claw: float  # contact-line radius at the claw, m (the env's constants["r_claw"])
    stroke_phase: float  # wing stroke phase, rad in [0, 2*pi); downstroke while sin >= 0
    q: float  # lift amplitude / body weight this wingbeat, gauge q / q_max
    p: float  # thrust-to-lift ratio, gauge p / p_max
    t: float  # time, s (text-free progress indicator)
    q_max: Optional[float] = None  # the env's action limits (gauge full scale; None: a fixed display scale)
    p_max: Optional[float] = None


@lru_cache(maxsize=1)
def default_constants() -> dict[str, float]:
    """The core's constants for the default parameters (envs/beetle.toml): the fallback for an
    unusable ``H`` or ``r_claw`` (NaN, zero, infinite)."""
    from .. import _core

    return {k: float(v) for k, v in dict(_core.constants()).items()}


def state_of(
    state: Mapping[str, Any],
    constants: Mapping[str, float],
    q: float = 0.0,
    p: float = 0.0,
    action: Optional[Mapping[str, float]] = None,
) -> RenderState:
    """The :class:`RenderState` of an env state.

    ``state``: the SI state (``t, x, y, ydot, attached``: ``env.unwrapped._core.state()``, a
    reset or step info, a :class:`skimmer.rollout.Trajectory` state); ``constants``: the env's
    (``env.unwrapped.constants``: ``H``, ``r_claw``, ``frequency``); ``q, p``: the last applied
    action (0 after a reset); ``action``: the env's ``config["action"]`` (gauge full scales
    ``q_max``, ``p_max``). The stroke phase is ``2π f t`` modulo 2π (0 at every step boundary).
    """
    t = float(state["t"])
    return RenderState(
        y=float(state["y"]),
        ydot=float(state["ydot"]),
        x=float(state["x"]),
        attached=bool(state["attached"]),
        H=float(constants["H"]),
        r_claw=float(constants["r_claw"]),
        stroke_phase=(2.0 * math.pi * t * float(constants["frequency"])) % (2.0 * math.pi),
        q=float(q),
        p=float(p),
        t=t,
        q_max=None if action is None else float(action["q_max"]),
        p_max=None if action is None else float(action["p_max"]),
    )
