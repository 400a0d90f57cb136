"""skimmer: the interfacial flight of the water-lily beetle as gymnasium environments.

``import skimmer`` registers ``skimmer/Takeoff-v0`` and ``skimmer/Skim-v0``.
"""

from __future__ import annotations

import gymnasium as gym

from . import _core
from .env import SkimEnv, SkimmerEnv, TakeoffEnv
from .simulate import constants, simulate

__version__: str = _core.__version__

__all__ = ["SkimEnv", "SkimmerEnv", "TakeoffEnv", "simulate", "constants", "__version__"]


def _register() -> None:
    for env_id, entry in (
        ("skimmer/Takeoff-v0", "skimmer.env:TakeoffEnv"),
        ("skimmer/Skim-v0", "skimmer.env:SkimEnv"),
    ):
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry)


_register()
