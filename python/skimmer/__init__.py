"""skimmer: the interfacial flight of the water-lily beetle as gymnasium environments.

``import skimmer`` registers every task of the Rust core's registry (``skimmer/Takeoff-v0``,
``skimmer/Skim-v0``, …; :func:`tasks` lists them) with gymnasium.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from . import _core
from .env import SkimmerEnv
from .simulate import constants, defaults, lyapunov, simulate, simulate_batch

__version__: str = _core.__version__

__all__ = ["SkimmerEnv", "simulate", "simulate_batch", "lyapunov", "constants", "defaults", "make_vec", "task_of",
           "tasks", "action_map", "__version__"]


def tasks() -> list[dict[str, str]]:
    """The core's task registry: one dict per task with ``name``, ``id`` (the gymnasium id),
    ``doc`` (action, observation, reward, start, end) and ``config`` (its built-in TOML)."""
    return [dict(t) for t in _core.tasks()]


# The registered env ids and their tasks (the Rust task names), from the core.
_TASKS = {t["id"]: t["name"] for t in _core.tasks()}


def task_of(env_id: str) -> str:
    """``"takeoff"`` or ``"skim"`` for a registered env id (``ValueError`` otherwise)."""
    if env_id not in _TASKS:
        raise ValueError(f"unknown env_id {env_id!r}; registered: {', '.join(_TASKS)}")
    return _TASKS[env_id]


def _register() -> None:
    for env_id, task in _TASKS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="skimmer.env:SkimmerEnv",
                vector_entry_point="skimmer.vector:SkimmerVectorEnv",
                kwargs={"task": task},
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


def action_map(env_id: str, *, config_path: "str | None" = None, **config: Any) -> "_core.ActionMap":
    """The action ↔ (q, p) map of ``env_id`` with ``config`` overrides (as for ``gymnasium.make``):
    ``to_qp(actions)`` and ``to_action(q, p)``, vectorised, computed in Rust."""
    return _core.ActionMap(task_of(env_id), dict(config), config_path)
