"""skimmer: the interfacial flight of the water-lily beetle as gymnasium environments.

``import skimmer`` registers every task of the Rust core's registry (``skimmer/Takeoff-v1``,
``skimmer/Skim-v1``, …; :func:`tasks` lists them) with gymnasium.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from . import _core
from .env import SkimmerEnv, get_state, set_state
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


def tasks() -> list[dict[str, Any]]:
    """The core's registry of tasks and benchmark levels: one dict per env id with ``name`` (what
    the core builds), ``id`` (the gymnasium id), ``task`` (the task it is, or is a level of),
    ``level`` (bool), ``doc`` (action, observation, reward, start, end) and ``config``."""
    return [dict(t) for t in _core.tasks()]


# The registered env ids, from the core.
_SPECS: dict[str, dict[str, Any]] = {t["id"]: dict(t) for t in _core.tasks()}


def _spec(env_id: str) -> dict[str, Any]:
    if env_id not in _SPECS:
        base, _, version = env_id.rpartition("-v")
        newer = [i for i in _SPECS if i.rpartition("-v")[0] == base]
        if base and version.isdigit() and newer:
            # gymnasium.make says the same of an old version ("deprecated ... use ...").
            raise ValueError(
                f"{env_id!r} is an old version of the env, whose trajectories changed: use "
                f"{newer[0]!r} (CHANGELOG.md, 'Env ids: version history')"
            )
        raise ValueError(f"unknown env_id {env_id!r}; registered: {', '.join(_SPECS)}")
    return _SPECS[env_id]


def task_of(env_id: str) -> str:
    """The task of a registered env id: ``"takeoff"`` or ``"skim"`` (a level's too); ``ValueError``
    for an unknown id."""
    return str(_spec(env_id)["task"])


def env_name(env_id: str) -> str:
    """The core's name of a registered env id: its task, or its level (e.g. ``"takeoff-noisy"``)."""
    return str(_spec(env_id)["name"])


def nominal() -> dict[str, str]:
    """Each task's own env id (the one that is not a level): ``{"takeoff": "skimmer/Takeoff-v1",
    "skim": "skimmer/Skim-v1"}``, in the registry's order."""
    return {str(t["task"]): i for i, t in _SPECS.items() if not t["level"]}


def levels(task: "str | None" = None) -> list[str]:
    """The benchmark levels' env ids (of one task, if given)."""
    return [i for i, t in _SPECS.items() if t["level"] and (task is None or t["task"] == task)]


def _register() -> None:
    for env_id, spec in _SPECS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="skimmer.env:SkimmerEnv",
                vector_entry_point="skimmer.vector:SkimmerVectorEnv",
                kwargs={"task": spec["name"]},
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
    """``n_envs`` envs of ``env_id`` (e.g. ``"skimmer/Takeoff-v1"``) stepped natively in Rust.

    ``backend="gymnasium"`` gives a ``gymnasium.vector.VectorEnv``
    (:class:`skimmer.vector.SkimmerVectorEnv`; ``seed`` is used by its first ``reset``);
    ``backend="sb3"`` a stable-baselines3 ``VecEnv`` (:class:`skimmer.sb3.SkimmerVecEnv`).
    ``threads=None`` uses all available cores; env i is seeded ``seed + i``. ``config`` keys
    override the task config as for ``gymnasium.make``. One Rust batch underneath both.
    """
    task = env_name(env_id)
    if backend == "gymnasium":
        from .vector import SkimmerVectorEnv

        return SkimmerVectorEnv(n_envs, task, threads=threads, seed=seed, **config)
    if backend == "sb3":
        from .sb3 import SkimmerVecEnv

        return SkimmerVecEnv(n_envs, task, seed=seed, threads=threads, **config)
    raise ValueError(f'backend must be "gymnasium" or "sb3", got {backend!r}')


def action_map(env_id: str, *, config_path: "str | None" = None, **config: Any) -> "_core.ActionMap":
    """The action ↔ (q, p) map of ``env_id`` with ``config`` overrides (as for ``gymnasium.make``):
    ``to_qp(actions)`` and ``to_action(q, p)``, vectorised, computed in Rust."""
    return _core.ActionMap(env_name(env_id), dict(config), config_path)
