"""What the single-env tests (tests/test_env_*.py) share: the two default ids, ``gymnasium.make``,
an action from its two components, the take-off feedback rule and Skim-v1's constant gait."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from numpy.typing import NDArray

from skimmer.controllers import resonance_pumping

IDS = ["skimmer/Takeoff-v1", "skimmer/Skim-v1"]


def make(env_id: str, **kw: Any) -> Any:
    return gymnasium.make(env_id, **kw)


def act(a0: float, a1: float) -> NDArray[np.float32]:
    return np.array([a0, a1], dtype=np.float32)


takeoff_rule = resonance_pumping  # full lift while rising or airborne, none on the way down


SKIM_ACTION = act(2.5 / 4 * 2 - 1, 1.0)  # q = 2.5, p = 2 on Skim-v1
