"""A stable-baselines3 ``VecEnv`` over one native batch (not a wrapper over DummyVecEnv).

Same-step reset, as SB3 expects: a done env's ``infos[i]`` carries ``terminal_observation``,
``TimeLimit.truncated`` and ``episode`` (``r``, ``l``, ``t``), so ``VecMonitor``,
``VecNormalize`` and ``evaluate_policy`` work unchanged. Every observation array returned is
fresh: SB3 keeps ``_last_obs`` across steps.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from typing import Any, Optional, Union

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from . import _core
from .vector import as_actions, single_spaces, start_columns, unpack_info

# Per-env info dicts cost Python time per env and step; SB3 reads none of these, so keep the few
# a user inspects (the full set is in the gymnasium backend's array infos).
_INFO_KEYS = ("t", "x", "y", "attached", "q", "p", "effort", "breaks", "success", "budget_exceeded")


class EnvView:
    """What ``env_method`` / ``get_attr`` see for env i of the batch."""

    def __init__(self, vec: "SkimmerVecEnv", i: int) -> None:
        self._vec = vec
        self._i = i
        self.render_mode: Optional[str] = None

    def state(self) -> dict[str, Any]:
        return dict(self._vec._batch.state(self._i))

    @property
    def config(self) -> dict[str, Any]:
        return dict(self._vec._batch.config)

    @property
    def constants(self) -> dict[str, float]:
        return dict(self._vec._batch.constants)


def _fresh_seed() -> int:
    """An OS-entropy seed below 2**62 (what an unseeded SB3 reset uses)."""
    return int(np.random.SeedSequence().generate_state(1, dtype=np.uint64)[0] >> np.uint64(2))


class SkimmerVecEnv(VecEnv):
    """``n_envs`` envs of ``task`` stepped in Rust on ``threads`` workers (``None``: all cores)."""

    def __init__(
        self,
        n_envs: int,
        task: str = "takeoff",
        *,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
        config_path: Optional[str] = None,
        **config: Any,
    ) -> None:
        self._batch = _core.BatchEnv(task, int(n_envs), dict(config), config_path, threads, "same_step")
        obs_space, act_space = single_spaces()
        self.num_envs = int(n_envs)
        self._views = [EnvView(self, i) for i in range(self.num_envs)]  # before VecEnv asks for render_mode
        super().__init__(int(n_envs), obs_space, act_space)
        self.task = task
        self._seed: Optional[int] = seed
        self._start_options: dict[str, Any] = {}
        self._actions: Optional[NDArray[np.float64]] = None
        self._ep_ret = np.zeros(self.num_envs)
        self._ep_len = np.zeros(self.num_envs, dtype=np.int64)
        self._t0 = time.perf_counter()
        self._reset_once = False

    # --- VecEnv interface ----------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        seed = self._seed
        if seed is None and not self._reset_once:
            seed = _fresh_seed()
        obs, _ = self._batch.reset(seed, **start_columns(self._start_options, self.num_envs))
        self._seed = None  # seeds apply to the next reset only, as in SB3
        self._start_options = {}
        self._reset_once = True
        self._ep_ret[:] = 0.0
        self._ep_len[:] = 0
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = as_actions(np.asarray(actions).reshape(self.num_envs, -1), self.num_envs)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        obs, rew, term, trunc, info, _, final_obs, final_info = self._batch.step(self._actions)
        assert final_obs is not None and final_info is not None  # same-step batch
        self._actions = None
        self._ep_ret += rew
        self._ep_len += 1
        done = term | trunc
        infos: list[dict[str, Any]] = []
        # Python scalars per key in one tolist() each (not one .item() per env and key); the
        # final infos only when some env ended.
        unpacked = unpack_info(info)
        cols = {k: unpacked[k].tolist() for k in _INFO_KEYS}
        final_cols = cols
        if done.any():
            unpacked_final = unpack_info(final_info)
            final_cols = {k: unpacked_final[k].tolist() for k in _INFO_KEYS}
        for i in range(self.num_envs):
            # SB3's convention: a done env reports the info of the step that ended its episode.
            d = {k: v[i] for k, v in (final_cols if done[i] else cols).items()}
            if done[i]:
                d["terminal_observation"] = final_obs[i].copy()
                d["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                d["episode"] = {"r": float(self._ep_ret[i]), "l": int(self._ep_len[i]),
                                "t": round(time.perf_counter() - self._t0, 6)}
                self._ep_ret[i] = 0.0
                self._ep_len[i] = 0
            infos.append(d)
        return obs, rew.astype(np.float32), done, infos

    def close(self) -> None:
        self._actions = None

    def seed(self, seed: Optional[int] = None) -> Sequence[Optional[int]]:
        if seed is None:
            seed = _fresh_seed()
        self._seed = int(seed)
        return [int(seed) + i for i in range(self.num_envs)]

    def set_options(self, options: Optional[Union[list[dict[str, Any]], dict[str, Any]]] = None) -> None:
        if isinstance(options, list):
            keys = {k for o in options for k in o}
            self._start_options = {k: np.array([o[k] for o in options], dtype=np.float64) for k in keys}
        else:
            self._start_options = dict(options or {})

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self._views[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            setattr(self._views[i], attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any) -> list[Any]:
        return [getattr(self._views[i], method_name)(*method_args, **method_kwargs) for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[Optional[np.ndarray]]:
        return [None for _ in range(self.num_envs)]

    def _get_indices(self, indices: VecEnvIndices) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices
