"""A native gymnasium ``VectorEnv``: N envs stepped together in Rust on a thread pool.

``gymnasium.make_vec("skimmer/Takeoff-v1", num_envs=N, vectorization_mode="vector_entry_point")``
returns one; so does ``skimmer.make_vec(env_id, N)``. Env i of a reset with ``seed=s`` is
seeded ``s + i``; results are bit-identical for any thread count.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Optional, Union

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from . import _core
from ._adapter import (
    StateBytes,
    TaskFixedBySpec,
    check_seed,
    horizon_of,
    plain_config,
    reset_core,
    single_spaces,
    start_columns,
    state_bytes,
    unpack_info,
)

__all__ = ["SkimmerVectorEnv", "with_masks"]

_MODES = {
    AutoresetMode.NEXT_STEP: "next_step",
    AutoresetMode.SAME_STEP: "same_step",
    AutoresetMode.DISABLED: "disabled",
}
_MODE_OF_NAME = {v: k for k, v in _MODES.items()}


_MASK_KEYS: dict[str, str] = {}


def with_masks(info: dict[str, Any], mask: NDArray[np.bool_]) -> dict[str, Any]:
    """gymnasium's vector-info layout: every key has the boolean ``_key`` mask ``mask``."""
    out: dict[str, Any] = {}
    for k, v in info.items():
        out[k] = v
        mk = _MASK_KEYS.get(k)
        if mk is None:
            mk = _MASK_KEYS.setdefault(k, "_" + k)
        out[mk] = mask
    return out


def all_true(n: int) -> NDArray[np.bool_]:
    """A read-only all-true mask of length ``n``: shared between steps, so it must never change."""
    m = np.ones(n, dtype=bool)
    m.flags.writeable = False
    return m


class SkimmerVectorEnv(TaskFixedBySpec, VectorEnv[NDArray[np.float32], NDArray[np.float32], Any]):
    """``num_envs`` skimmer envs of one task, stepped in Rust (GIL released).

    ``threads=None`` uses all available cores; ``seed`` seeds the first ``reset()`` that gives
    none (env i gets ``seed + i``; all must be in ``[0, 2**64)``). ``autoreset_mode`` is
    ``NEXT_STEP`` (default: an ended env is reset by the next step, whose action it ignores, with
    reward 0) or ``SAME_STEP`` (reset at once; ``info["final_obs"]`` / ``info["final_info"]``
    hold the last observation and info). Config keywords are those of the single env.
    ``max_episode_steps`` (what ``gymnasium.make_vec`` passes from a spec) must be the horizon,
    or ``None``: the episodes end at the ``horizon`` config key (``horizon=`` changes it).
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int,
        task: str = "takeoff",
        *,
        threads: Optional[int] = None,
        seed: Optional[int] = None,
        autoreset_mode: Union[AutoresetMode, str] = AutoresetMode.NEXT_STEP,
        config_path: Optional[str] = None,
        render_mode: Optional[str] = None,
        max_episode_steps: Optional[int] = None,
        **config: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError("the native vector env does not render; use gymnasium.make for a rendered env")
        mode = _MODE_OF_NAME[autoreset_mode] if autoreset_mode in _MODE_OF_NAME else AutoresetMode(autoreset_mode)
        if mode not in _MODES:
            raise ValueError(f"unsupported autoreset_mode {autoreset_mode!r}")
        self.task = task
        # the core checks num_envs and threads (an integer in range: TypeError or ValueError)
        self._batch = _core.BatchEnv(task, num_envs, plain_config(config), config_path, threads, _MODES[mode])
        self.num_envs = self._batch.num_envs
        self.horizon = horizon_of(self.config)
        if max_episode_steps is not None and max_episode_steps != self.horizon:
            # gymnasium.make_vec passes a spec's max_episode_steps to a vector entry point
            raise ValueError(
                f"max_episode_steps={max_episode_steps!r} is not the env's horizon ({self.horizon} wingbeats, "
                f"where it truncates): pass horizon={max_episode_steps!r} to change it"
            )
        pending = check_seed(seed, self.num_envs)
        self._all = all_true(self.num_envs)  # the mask of keys every env has, every step (read-only)
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.constants: dict[str, float] = dict(self._batch.constants)
        self.single_observation_space, self.single_action_space = single_spaces()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._fresh_states = self.get_state()  # the states of never-reset envs
        self._seeded = False  # False until the envs' streams are seeded (first reset or a restore)
        self._pending_seed = pending  # used by the first reset() that passes no seed

    @property
    def threads(self) -> int:
        return int(self._batch.threads)

    @property
    def config(self) -> dict[str, Any]:
        return dict(self._batch.config)

    def reset(
        self, *, seed: Optional[Union[int, list[int]]] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Resets every env. ``seed`` (env i gets ``seed + i``; or the list ``[seed, seed + 1, …]``)
        reseeds the envs; without one each env continues its random stream (the first reset uses
        the constructor's ``seed``, or draws one from ``np_random``). ``options``: start values
        ``y``, ``ydot``, ``xdot``, ``x`` (SI; a number for all envs or one per env). On an error
        nothing changes."""
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(f"{len(seed)} per-env seeds for {self.num_envs} envs")
            first = check_seed(seed[0], self.num_envs)
            assert first is not None
            if any(check_seed(x) != first + i for i, x in enumerate(seed)):
                raise ValueError("per-env seeds must be consecutive, [s, s + 1, …] (env i is seeded s + i)")
            s: Optional[int] = first
        else:
            s = check_seed(seed, self.num_envs)
        cols = start_columns(options, self.num_envs)
        if s is None:
            s = self._pending_seed
        obs, info = reset_core(self, s, 2**62, lambda core_seed: self._batch.reset(core_seed, **cols))
        if s is not None:
            self._np_random, self._np_random_seed = seeding.np_random(s)
        self._pending_seed = None
        self._seeded = True
        return obs, with_masks(unpack_info(info), self._all)

    def step(
        self, actions: Any
    ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]]:
        obs, rew, term, trunc, info, _, final_obs, final_info = self._batch.step(actions)  # checked in the core
        infos = with_masks(unpack_info(info), self._all)
        if final_obs is not None and final_info is not None:
            # SAME_STEP, as gymnasium's SyncVectorEnv: a done env's info is its reset info; the
            # ended episode's last observation and info sit in final_obs / final_info.
            done = term | trunc
            if done.any():
                fo = np.empty(self.num_envs, dtype=object)
                for i in np.flatnonzero(done):
                    fo[i] = final_obs[i]
                infos["final_obs"] = fo
                infos["_final_obs"] = done
                infos["final_info"] = with_masks(unpack_info(final_info), done)
                infos["_final_info"] = done
        return obs, rew, term, trunc, infos

    @property
    def action_map(self) -> "_core.ActionMap":
        """The batch's action ↔ (q, p) map (from its resolved ``[action]`` limits)."""
        return self._batch.action_map

    def get_state(self) -> list[bytes]:
        """Every env's exact state (see :meth:`skimmer.SkimmerEnv.get_state`)."""
        return [bytes(b) for b in self._batch.get_state()]

    def set_state(self, states: Sequence[StateBytes]) -> None:
        """Restores a :meth:`get_state` (one bytes-like state per env) of a batch of the same
        config: this batch becomes that one. The next steps are bit-identical, and so is the next
        reset: an unseeded one continues the restored streams. A seed still pending from the
        constructor is dropped (it is not part of the state); restoring the states of never-reset
        envs gives a new batch, whose first unseeded reset draws a seed from ``np_random``. On a
        bad state (or count) nothing changes."""
        if isinstance(states, (bytes, bytearray, memoryview, str)):
            raise TypeError("states must be a list of per-env states (from get_state())")
        bs = [state_bytes(b) for b in states]
        self._batch.set_state(bs)
        self._seeded = bs != self._fresh_states
        self._pending_seed = None

    def state(self, i: int) -> dict[str, Any]:
        """SI state of env ``i``."""
        return dict(self._batch.state(i))
