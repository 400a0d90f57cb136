"""skimmer: the interfacial flight of the water-lily beetle as gymnasium environments.

``import skimmer`` registers every task of the Rust core's registry (``skimmer/Takeoff-v1``,
``skimmer/Skim-v1``, …; :func:`tasks` lists them) with gymnasium.
"""

from __future__ import annotations

from . import _core
from .env import SkimmerEnv, get_state, set_state
from .make import action_map, make_vec
from .registry import env_name, levels, nominal, register, task_of, tasks
from .simulate import constants, defaults, lyapunov, simulate, simulate_batch

__version__: str = _core.__version__

__all__ = [
    "SkimmerEnv",
    "simulate",
    "simulate_batch",
    "lyapunov",
    "constants",
    "defaults",
    "make_vec",
    "task_of",
    "tasks",
    "levels",
    "nominal",
    "env_name",
    "action_map",
    "get_state",
    "set_state",
    "__version__",
]


register()
