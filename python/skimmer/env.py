"""gymnasium environments over the Rust core (``skimmer._core.Env``).

Python only converts and checks shapes here; the physics, the action mapping, the rewards and
the episode ends all live in Rust (``src/env``).
"""

from __future__ import annotations

import math
from typing import Any, Optional, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from . import _core
from .render import RenderState, render_side_view

ObsType = NDArray[np.float32]
ActType = NDArray[np.float32]

_START_KEYS = ("y", "ydot", "xdot", "x")


def task_spec(task: str) -> dict[str, str]:
    """The core's registry entry of ``task``: ``name``, ``id``, ``doc``, ``config`` (its TOML)."""
    for spec in _core.tasks():
        if spec["name"] == task:
            return dict(spec)
    known = ", ".join(repr(t["name"]) for t in _core.tasks())
    raise ValueError(f"unknown task {task!r}; registered: {known}")


def single_spaces() -> "tuple[spaces.Box[np.float32], spaces.Box[np.float32]]":
    """The single env's (observation, action) spaces."""
    lim = float(_core.OBS_LIMIT)  # scaled y, ẏ, ẋ are clipped to ±lim in Rust
    obs: spaces.Box[np.float32] = spaces.Box(
        low=np.array([-lim, -lim, -lim, 0.0], dtype=np.float32),
        high=np.array([lim, lim, lim, 1.0], dtype=np.float32),
        dtype=np.float32,
    )
    act: spaces.Box[np.float32] = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    return obs, act


def as_action(action: Any) -> NDArray[np.float64]:
    """Checks an action's shape and dtype; returns it as float64 (values are checked in Rust)."""
    try:
        a = np.asarray(action)
    except Exception as e:  # pragma: no cover - exotic objects
        raise ValueError(f"action must be an array of 2 floats, got {action!r}") from e
    if a.dtype.kind not in "fiub":
        raise ValueError(f"action must be numeric, got dtype {a.dtype} ({action!r})")
    if a.shape != (2,):
        raise ValueError(f"action must have shape (2,), got shape {a.shape}")
    return a.astype(np.float64)


class SkimmerEnv(gym.Env[ObsType, ActType]):
    """The water-lily beetle on the water surface, one wingbeat per step.

    ``task`` names a task of the core's registry (:func:`skimmer.tasks`: ``"takeoff"``,
    ``"skim"``, …); ``config`` keyword arguments override keys of ``envs/<task>.toml`` (``key``
    or ``"section.key"``), ``config_path`` loads another file of the same task. An instance's
    ``__doc__`` is its task's description (action and observation spaces, rewards, starting
    state, episode end), which the core holds next to the task's rules.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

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
        self._core = _core.Env(task, dict(config), config_path)
        self.__doc__ = task_spec(task)["doc"]
        self.constants: dict[str, float] = dict(self._core.constants)
        self.observation_space, self.action_space = single_spaces()
        self._seeded = False
        self._last_qp = (0.0, 0.0)

    @property
    def config(self) -> dict[str, Any]:
        """The full task config (nested dicts), after overrides."""
        return dict(self._core.config)

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[ObsType, dict[str, Any]]:
        super().reset(seed=seed)
        start: dict[str, float] = {}
        for k, v in (options or {}).items():
            if k not in _START_KEYS:
                raise ValueError(f"unknown reset option {k!r}; known: {', '.join(_START_KEYS)}")
            fv = float(v)
            if not math.isfinite(fv):
                raise ValueError(f"reset option {k!r} must be finite, got {v!r}")
            start[k] = fv
        if seed is not None:
            core_seed: Optional[int] = int(seed)
        elif not self._seeded:
            core_seed = int(self.np_random.integers(0, 2**63 - 1))
        else:
            core_seed = None  # continue this env's random stream
        obs, info = self._core.reset(core_seed, **start)
        self._seeded = True
        self._last_qp = (0.0, 0.0)
        return obs, info

    def step(self, action: ActType) -> tuple[ObsType, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self._core.step(as_action(action))
        self._last_qp = (info["q"], info["p"])
        return obs, float(reward), bool(terminated), bool(truncated), info

    @property
    def action_map(self) -> "_core.ActionMap":
        """The env's action ↔ (q, p) map (from its resolved ``[action]`` limits)."""
        return self._core.action_map

    def get_state(self) -> bytes:
        """The exact dynamical state and random stream (restore with :meth:`set_state`: the next
        steps are bit-identical). Pickling and ``copy.deepcopy`` carry the same state."""
        return bytes(self._core.get_state())

    def set_state(self, state: bytes) -> None:
        self._core.set_state(state)

    def render(self) -> Optional[NDArray[np.uint8]]:
        if self.render_mode != "rgb_array":
            return None
        s = self._core.state()
        c = self.constants
        phase = (2.0 * math.pi * s["t"] * c["frequency"]) % (2.0 * math.pi)
        q, p = self._last_qp
        return render_side_view(
            RenderState(
                y=s["y"],
                ydot=s["ydot"],
                x=s["x"],
                attached=bool(s["attached"]),
                H=c["H"],
                r_claw=c["r_claw"],
                stroke_phase=phase,
                q=q,
                p=p,
                t=s["t"],
            )
        )
