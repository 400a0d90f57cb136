"""gymnasium environments over the Rust core (``skimmer._core.Env``).

Python only converts and checks shapes here; the physics, the action mapping, the rewards and
the episode ends all live in Rust (``src/env``).

**Exact replay.** ``env.get_state()`` captures an env's dynamics and random stream;
``set_state`` on another env of the same config makes it the same env: the next steps *and* the
next resets (also unseeded ones) are bit-identical. On a ``gymnasium.make`` env, whose wrappers
do not forward attributes, use :func:`get_state` / :func:`set_state` of this module (they reach
the :class:`SkimmerEnv` through ``env.unwrapped`` and update the wrappers that track the episode).
"""

from __future__ import annotations

from typing import Any, Optional, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit
from numpy.typing import NDArray

from . import _core
from ._adapter import (
    ActType,
    ObsType,
    StateBytes,
    TaskFixedBySpec,
    check_seed,
    horizon_of,
    plain_config,
    reset_core,
    single_spaces,
    start_options,
    start_value,
    state_bytes,
)
from .registry import task_spec
from .render import Window, render_side_view, state_of

__all__ = ["SkimmerEnv", "ObsType", "ActType", "StateBytes", "single_spaces", "get_state", "set_state"]


class SkimmerEnv(TaskFixedBySpec, gym.Env[ObsType, ActType]):
    """The water-lily beetle on the water surface, one wingbeat per step.

    ``task`` names a task of the core's registry (:func:`skimmer.tasks`: ``"takeoff"``,
    ``"skim"``, …); ``config`` keyword arguments override keys of ``envs/<task>.toml`` (``key``
    or ``"section.key"``; numpy arrays and scalars are read as lists and numbers),
    ``config_path`` loads another file of the same task. An instance's ``__doc__`` is its task's
    description (action and observation spaces, rewards, starting state, episode end), which the
    core holds next to the task's rules.

    ``render_mode``: ``"rgb_array"`` (:meth:`render` returns the side view) or ``"human"`` (a
    pygame window, the optional extra ``skimmer-gym[human]``, shows the same frames at
    ``metadata["render_fps"]`` after every reset and step; :meth:`close` closes it).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}

    def __init__(
        self,
        task: str = "takeoff",
        render_mode: Optional[str] = None,
        config_path: Optional[str] = None,
        **config: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.task = task
        self.render_mode = render_mode
        self._core = _core.Env(task, plain_config(config), config_path)
        self.horizon = horizon_of(self.config)
        self.__doc__ = task_spec(task)["doc"]
        self.constants: dict[str, float] = dict(self._core.constants)
        self.observation_space, self.action_space = single_spaces()
        self._fresh_state = bytes(self._core.get_state())  # a never-reset env's state
        self._seeded = False  # False until the core's stream is seeded (first reset or a restore)
        self._last_qp = (0.0, 0.0)
        self.window: Optional[Window] = Window(f"skimmer: {task}") if render_mode == "human" else None

    @property
    def config(self) -> dict[str, Any]:
        """The full task config (nested dicts), after overrides."""
        return dict(self._core.config)

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[ObsType, dict[str, Any]]:
        """Starts an episode. ``seed`` (an integer in ``[0, 2**64)``) reseeds the env; without one
        the env continues its random stream (a new env's first reset draws a seed from
        ``np_random``). ``options`` fix parts of the start state: ``y``, ``ydot``, ``xdot``, ``x``
        (SI, finite numbers); the others are drawn as usual. On an error nothing changes."""
        s = check_seed(seed)
        start = {k: start_value(k, v) for k, v in start_options(options).items()}
        obs, info = reset_core(self, s, 2**63 - 1, lambda core_seed: self._core.reset(core_seed, **start))
        super().reset(seed=s)
        self._seeded = True
        self._last_qp = (0.0, 0.0)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: ActType) -> tuple[ObsType, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self._core.step(action)  # checked in the core (shape, dtype, mask)
        self._last_qp = (info["q"], info["p"])
        if self.render_mode == "human":
            self.render()
        return obs, float(reward), bool(terminated), bool(truncated), info

    @property
    def action_map(self) -> "_core.ActionMap":
        """The env's action ↔ (q, p) map (from its resolved ``[action]`` limits)."""
        return self._core.action_map

    def get_state(self) -> bytes:
        """The exact dynamical state and random stream (restore with :meth:`set_state`: the next
        steps are bit-identical). Pickling and ``copy.deepcopy`` carry the same state."""
        return bytes(self._core.get_state())

    def set_state(self, state: StateBytes) -> None:
        """Restores a :meth:`get_state` (``bytes`` or any bytes-like object) of an env of the same
        config: this env becomes that one. The next steps are bit-identical, and so is the next
        reset: an unseeded one continues the restored random stream (a state taken before any
        reset restores a new env, whose first unseeded reset draws a seed from ``np_random``).
        The last action shown by :meth:`render` is cleared. On a bad state nothing changes.

        Through ``gymnasium.make``'s wrappers (``OrderEnforcing`` would refuse a ``step`` before
        ``reset``) call :func:`skimmer.env.set_state` ``(env, state)`` instead; calling
        ``env.unwrapped.set_state(state)`` is equivalent once the wrapped env has been reset.
        """
        b = state_bytes(state)
        self._core.set_state(b)
        self._seeded = b != self._fresh_state
        self._last_qp = (0.0, 0.0)

    def render(self) -> Optional[NDArray[np.uint8]]:
        """The side view, its gauges scaled to the env's action limits, as in the videos: returned
        in ``rgb_array`` mode; in ``human`` mode shown in the window at ``metadata["render_fps"]``
        (``None`` returned; :meth:`reset` and :meth:`step` call this themselves); ``None`` without
        a render mode."""
        if self.render_mode is None:
            return None
        frame = render_side_view(state_of(self._core.state(), self.constants, *self._last_qp, self.config["action"]))
        if self.render_mode == "human":
            if self.window is not None:
                self.window.show(frame, float(self.metadata["render_fps"]))
            return None
        return frame

    def close(self) -> None:
        """Closes the ``human`` window, if open; the env may still be used (the next frame opens a
        new window, unless the window was closed by hand)."""
        if self.window is not None:
            self.window.close()
        super().close()


def _skimmer_env(env: gym.Env[Any, Any]) -> SkimmerEnv:
    base = env.unwrapped
    if not isinstance(base, SkimmerEnv):
        raise TypeError(f"not a skimmer env (its unwrapped env is a {type(base).__name__})")
    return base


def get_state(env: gym.Env[Any, Any]) -> bytes:
    """The state of a :class:`SkimmerEnv`, wrapped or not (``gymnasium.make``): see
    :meth:`SkimmerEnv.get_state`."""
    return _skimmer_env(env).get_state()


def set_state(env: gym.Env[Any, Any], state: StateBytes) -> None:
    """Restores ``state`` (a :meth:`SkimmerEnv.get_state`) into ``env``, a :class:`SkimmerEnv`
    or one wrapped by ``gymnasium.make`` or other wrappers: ``env.unwrapped.set_state(state)``,
    then the wrappers that track the episode are told where it stands, so ``env.step`` may
    follow at once, as after a ``reset``:

    - ``OrderEnforcing``: marked as reset;
    - ``PassiveEnvChecker``: its first-step check still runs, against no earlier reset data;
    - ``TimeLimit``: its step count is the restored episode's (its wingbeats so far).

    Other wrappers' own data (observation statistics, episode returns, …) are not part of the
    env state and are left as they are. On a bad state nothing changes.
    """
    base = _skimmer_env(env)
    base.set_state(state)
    beat = int(round(float(base._core.state()["t"]) / base.constants["period"]))
    e: gym.Env[Any, Any] = env
    while isinstance(e, gym.Wrapper):
        if isinstance(e, OrderEnforcing):
            e._has_reset = True
        elif isinstance(e, PassiveEnvChecker):
            if not e.checked_step and e._previous_data is None:
                e._previous_data = (None, {})  # what its data-reuse check compares the first step with
        elif isinstance(e, TimeLimit):
            e._elapsed_steps = beat  # type: ignore[assignment]  # typed None in gymnasium
        e = e.env
