"""Making envs by gymnasium id: :func:`make_vec` (the native batch, as a gymnasium or an SB3 vector
env) and :func:`action_map` (the id's action ↔ (q, p) map)."""

from __future__ import annotations

from typing import Any

from . import _core
from .registry import env_name

__all__ = ["make_vec", "action_map"]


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
