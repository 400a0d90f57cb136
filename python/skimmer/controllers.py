"""Hand-written take-off and skimming controllers (baselines; no learning)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Obs = NDArray[np.float32]
Action = NDArray[np.float32]


def resonance_pumping(obs: Obs) -> Action:
    """Full lift while the claw moves up (ẏ > 0) or is airborne, none otherwise; no thrust.

    Pumping in phase with the meniscus spring's rebound breaks the meniscus within a few
    wingbeats at a fraction of the wing effort of constant maximal flapping.
    """
    up = obs[1] > 0.0 or obs[3] < 0.5
    return np.array([1.0 if up else -1.0, -1.0], dtype=np.float32)


class Constant:
    """The same action every wingbeat."""

    def __init__(self, a0: float, a1: float = -1.0) -> None:
        self.action = np.array([a0, a1], dtype=np.float32)

    def __call__(self, obs: Obs) -> Action:
        return self.action.copy()
