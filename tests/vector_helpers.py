"""What the batched-env tests (tests/test_vector_*.py, tests/test_simulate_batch.py) share: the
ids and short horizons, the native batch and its reference (gymnasium's ``SyncVectorEnv`` of
single envs), random actions, bit-for-bit comparison, rollouts and per-env states."""

from __future__ import annotations

from typing import Any, Callable

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from numpy.typing import NDArray

from skimmer.vector import SkimmerVectorEnv

IDS = ["skimmer/Takeoff-v1", "skimmer/Skim-v1"]
MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP]
STATE_KEYS = ("t", "x", "xdot", "y", "ydot", "attached")
# Horizons short enough that a few dozen random steps cross several episode boundaries
# (Skim also terminates on meniscus breaks).
SHORT = {"skimmer/Takeoff-v1": 7, "skimmer/Skim-v1": 15}


def native(env_id: str, n: int, **kw: Any) -> SkimmerVectorEnv:
    v = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    assert isinstance(v, SkimmerVectorEnv)
    return v


def sync(env_id: str, n: int, mode: AutoresetMode, **kw: Any) -> SyncVectorEnv:
    fns: list[Callable[[], gymnasium.Env]] = [lambda: gymnasium.make(env_id, **kw) for _ in range(n)]
    return SyncVectorEnv(fns, autoreset_mode=mode)


def random_actions(n: int, steps: int, seed: int = 0) -> NDArray[np.float32]:
    """(steps, n, 2) actions, a little outside [-1, 1] (the env clips)."""
    return np.random.default_rng(seed).uniform(-1.1, 1.1, (steps, n, 2)).astype(np.float32)


def same_bits(a: Any, b: Any) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_bits(a: Any, b: Any, what: str = "") -> None:
    assert same_bits(a, b), f"{what}: {np.asarray(a)!r} != {np.asarray(b)!r}"


def rollout(venv: Any, seed: int, actions: NDArray[np.float32]) -> list[tuple[Any, ...]]:
    """[reset obs, then (obs, rew, term, trunc, info) per step]."""
    obs, _ = venv.reset(seed=seed)
    out: list[tuple[Any, ...]] = [(obs,)]
    for a in actions:
        out.append(venv.step(a))
    return out


def states(venv: Any) -> list[dict[str, Any]]:
    return [venv.state(i) for i in range(venv.num_envs)]
