"""The core's registry of tasks and levels, as gymnasium ids: what every other module asks about
an env id (its task, its core name, the nominal id of each task, the levels).

``skimmer/__init__.py`` re-exports these and calls :func:`register` once.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from . import _core

__all__ = [
    "tasks",
    "task_spec",
    "task_of",
    "env_name",
    "nominal",
    "levels",
    "metrics",
    "headline",
    "survival",
    "register",
]


def tasks() -> list[dict[str, Any]]:
    """The core's registry of tasks and benchmark levels: one dict per env id with ``name`` (what
    the core builds), ``id`` (the gymnasium id), ``task`` (the task it is, or is a level of),
    ``level`` (bool), ``doc`` (action, observation, reward, start, end), ``config``, ``survival``
    (bool: reaching the horizon without an ending is a success), ``metrics``
    (what an evaluation reports about the task, see ``skimmer._core.tasks``) and ``arguments``
    (every key of the task's section: ``key``, ``default``, ``meaning``)."""
    return [dict(t) for t in _core.tasks()]


def task_spec(task: str) -> dict[str, Any]:
    """The core's registry entry of the task or level ``task``: ``name``, ``id``, ``task``,
    ``level``, ``doc``, ``config``."""
    for spec in _core.tasks():
        if spec["name"] == task:
            return dict(spec)
    known = ", ".join(repr(t["name"]) for t in _core.tasks())
    raise ValueError(f"unknown task {task!r}; registered: {known}")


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


def metrics(env_id: str) -> list[dict[str, Any]]:
    """What an evaluation reports about a registered env id: its task's metrics (``name``, ``of``,
    ``over``, ``aggregate``, ``per``, ``factor``, ``unit``, ``headline``, ``meaning``; see
    ``skimmer._core.tasks``), in the task's order."""
    return [dict(m) for m in _spec(env_id)["metrics"]]


def headline(env_id: str) -> dict[str, Any]:
    """The one metric of the env id's task that a summary across tasks shows."""
    return next(m for m in metrics(env_id) if m["headline"])


def survival(env_id: str) -> bool:
    """Whether reaching the horizon without an ending is a success on this env id (Skim's rule)."""
    return bool(_spec(env_id)["survival"])


def nominal() -> dict[str, str]:
    """Each task's own env id (the one that is not a level): ``{"takeoff": "skimmer/Takeoff-v1",
    "skim": "skimmer/Skim-v1"}``, in the registry's order."""
    return {str(t["task"]): i for i, t in _SPECS.items() if not t["level"]}


def levels(task: "str | None" = None) -> list[str]:
    """The benchmark levels' env ids (of one task, if given)."""
    return [i for i, t in _SPECS.items() if t["level"] and (task is None or t["task"] == task)]


def register() -> None:
    """Registers every id of the core's registry with gymnasium (once; a second call does nothing)."""
    for env_id, spec in _SPECS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="skimmer.env:SkimmerEnv",
                vector_entry_point="skimmer.vector:SkimmerVectorEnv",
                kwargs={"task": spec["name"]},
            )
