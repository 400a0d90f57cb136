"""skimmer: the interfacial flight of the water-lily beetle as gymnasium environments.

``import skimmer`` registers ``skimmer/Takeoff-v0`` and ``skimmer/Skim-v0``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from . import _core
from .env import SkimEnv, SkimmerEnv, TakeoffEnv
from .simulate import constants, lyapunov, simulate, simulate_batch

__version__: str = _core.__version__

__all__ = ["SkimEnv", "SkimmerEnv", "TakeoffEnv", "simulate", "simulate_batch", "lyapunov", "constants", "make_vec", "task_of", "__version__"]


# The registered env ids and their tasks (the Rust task names).
_TASKS = {"skimmer/Takeoff-v0": "takeoff", "skimmer/Skim-v0": "skim"}


def task_of(env_id: str) -> str:
    """``"takeoff"`` or ``"skim"`` for a registered env id (``ValueError`` otherwise)."""
    if env_id not in _TASKS:
        raise ValueError(f"unknown env_id {env_id!r}; registered: {', '.join(_TASKS)}")
    return _TASKS[env_id]


def _register() -> None:
    for env_id, task in _TASKS.items():
        entry = task.capitalize()
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=f"skimmer.env:{entry}Env",
                vector_entry_point=f"skimmer.vector:{entry}VectorEnv",
            )


_register()


def make_vec(
    env_id: str,
    n_envs: int,
    *,
    seed: "int | None" = None,
    threads: "int | None" = None,
    backend: str = "gymnasium",
    **config: Any,
) -> Any:
    """``n_envs`` envs of ``env_id`` (e.g. ``"skimmer/Takeoff-v0"``) stepped natively in Rust.

    ``backend="gymnasium"`` gives a ``gymnasium.vector.VectorEnv``
    (:class:`skimmer.vector.SkimmerVectorEnv`; ``seed`` is used by its first ``reset``);
    ``backend="sb3"`` a stable-baselines3 ``VecEnv`` (:class:`skimmer.sb3.SkimmerVecEnv`).
    ``threads=None`` uses all available cores; env i is seeded ``seed + i``. ``config`` keys
    override the task config as for ``gymnasium.make``. One Rust batch underneath both.
    """
    task = task_of(env_id)
    if backend == "gymnasium":
        from .vector import SkimmerVectorEnv

        return SkimmerVectorEnv(n_envs, task, threads=threads, seed=seed, **config)
    if backend == "sb3":
        from .sb3 import SkimmerVecEnv

        return SkimmerVecEnv(n_envs, task, seed=seed, threads=threads, **config)
    raise ValueError(f"backend must be \"gymnasium\" or \"sb3\", got {backend!r}")
