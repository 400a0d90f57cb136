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

import dataclasses
import math
import operator
from collections.abc import Mapping
from typing import Any, Callable, Optional, SupportsFloat, TypeVar, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit
from numpy.typing import NDArray

from . import _core
from .render import Window, render_side_view, state_of

__all__ = [
    "SkimmerEnv",
    "task_spec",
    "single_spaces",
    "as_action",
    "get_state",
    "set_state",
    "check_seed",
    "horizon_of",
    "start_value",
    "start_options",
    "plain_config",
    "state_bytes",
    "reset_core",
]

ObsType = NDArray[np.float32]
ActType = NDArray[np.float32]
T = TypeVar("T")
StateBytes = Union[bytes, bytearray, memoryview]
"""An env state: ``bytes`` or any bytes-like object (``bytearray``, ``memoryview``, a uint8 array)."""

_START_KEYS = ("y", "ydot", "xdot", "x")
_U64 = 2**64  # the core's seeds are unsigned 64-bit integers


def check_seed(seed: Any, n: int = 1, what: str = "seed") -> Optional[int]:
    """``seed`` as a Python int such that ``seed, …, seed + n - 1`` (the seeds of ``n`` envs) are
    unsigned 64-bit integers; ``None`` stays ``None``. ``TypeError`` for a non-integer (a bool or
    a float too), ``ValueError`` naming the value when out of range."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)):
        raise TypeError(f"{what} must be an integer, got {seed!r}")
    try:
        s = operator.index(seed)
    except TypeError:
        raise TypeError(f"{what} must be an integer, got {seed!r}") from None
    if s < 0 or s + n - 1 >= _U64:
        span = "" if n == 1 else f" (and {what} + {n - 1} for the last of {n} envs)"
        raise ValueError(f"{what} must be in [0, 2**64){span}, got {s}")
    return s


def reset_core(env: Any, seed: Optional[int], draw_below: int, reset: Callable[[Optional[int]], T]) -> T:
    """``reset(core_seed)`` for :class:`SkimmerEnv` and the vector env: the core is seeded ``seed``,
    or before its first seeding a seed drawn from ``env.np_random`` (below ``draw_below``), or else
    continues its random stream (``None``). If ``reset`` raises, the draw is undone."""
    rng, rng_seed = env._np_random, env._np_random_seed
    rng_state = None if rng is None else rng.bit_generator.state
    if seed is not None:
        core_seed: Optional[int] = seed
    elif not env._seeded:
        core_seed = int(env.np_random.integers(0, draw_below))
    else:
        core_seed = None  # continue the core's random stream
    try:
        return reset(core_seed)
    except BaseException:
        env._np_random, env._np_random_seed = rng, rng_seed  # undo the draw
        if rng is not None and rng_state is not None:
            rng.bit_generator.state = rng_state
        raise


def refuse_masked(what: str, v: Any) -> None:
    """``ValueError`` for a numpy masked array: ``np.asarray`` would drop its mask and use the
    masked-out values as if they were data."""
    if isinstance(v, np.ma.MaskedArray):
        raise ValueError(f"{what} must not be a masked array (its mask would be ignored); got {v!r}")


def start_value(key: str, v: Any) -> float:
    """One reset option's value: a finite real number (``ValueError`` naming ``key`` otherwise)."""
    refuse_masked(f"reset option {key!r}", v)
    try:
        a = np.asarray(v)
    except Exception:  # pragma: no cover - exotic objects
        a = np.asarray(None, dtype=object)
    if a.ndim != 0 or a.dtype.kind not in "iuf":
        raise ValueError(f"reset option {key!r} must be a finite number, got {v!r}")
    fv = float(a)
    if not math.isfinite(fv):
        raise ValueError(f"reset option {key!r} must be finite, got {v!r}")
    return fv


def start_options(options: Any) -> Mapping[str, Any]:
    """Checks that reset ``options`` are a mapping of known start keys (``y``, ``ydot``, ``xdot``,
    ``x``); returns it (``{}`` for ``None``). The values are checked by the caller."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"reset options must be a dict, got {options!r}")
    for k in options:
        if k not in _START_KEYS:
            raise ValueError(f"unknown reset option {k!r}; known: {', '.join(_START_KEYS)}")
    return options


def plain_config(config: Mapping[str, Any]) -> dict[str, Any]:
    """Config overrides with numpy arrays and scalars as Python lists and scalars (what the core
    reads), inside lists, tuples and dicts too."""

    def plain(v: Any) -> Any:
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if isinstance(v, Mapping):
            return {k: plain(x) for k, x in v.items()}
        return v

    return {k: plain(v) for k, v in config.items()}


def state_bytes(state: Any) -> bytes:
    """An env state (bytes or any bytes-like object) as ``bytes`` (``TypeError`` otherwise)."""
    if isinstance(state, bytes):
        return state
    if isinstance(state, str):
        raise TypeError("an env state is bytes (from get_state()), got a str")
    try:
        return bytes(memoryview(state))
    except TypeError:
        raise TypeError(f"an env state is bytes (from get_state()), got {type(state).__name__}") from None


def task_spec(task: str) -> dict[str, Any]:
    """The core's registry entry of the task or level ``task``: ``name``, ``id``, ``task``,
    ``level``, ``doc``, ``config``."""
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
    refuse_masked("action", action)
    try:
        a = np.asarray(action)
    except Exception as e:  # pragma: no cover - exotic objects
        raise ValueError(f"action must be an array of 2 floats, got {action!r}") from e
    if a.dtype.kind not in "fiub":
        raise ValueError(f"action must be numeric, got dtype {a.dtype} ({action!r})")
    if a.shape != (2,):
        raise ValueError(f"action must have shape (2,), got shape {a.shape}")
    return a.astype(np.float64)


def check_spec_task(spec: Optional[EnvSpec], task: str) -> None:
    """``ValueError`` when ``spec`` (what ``gymnasium.make`` sets on a new env) is a skimmer id of
    another task than ``task``: ``gymnasium.make("skimmer/Takeoff-v1", task="skim")`` would build
    a skim env under the take-off id (the id fixes its task; ``task`` is not one of its keys)."""
    if spec is None:
        return
    fixed = next((t["name"] for t in _core.tasks() if t["id"] == spec.id), None)
    if fixed is not None and fixed != task:
        other = next((t["id"] for t in _core.tasks() if t["name"] == task), None)
        hint = f"; for that task make {other!r}" if other else ""
        raise ValueError(f"{spec.id!r} is the {fixed!r} task: task={task!r} cannot change it{hint}")


def horizon_of(config: Mapping[str, Any]) -> int:
    """The horizon (wingbeats before truncation) of a resolved task config (``env.config``)."""
    return int(config[config["task"]]["horizon"])


class TaskFixedBySpec:
    """The ``spec`` that ``gymnasium.make`` / ``make_vec`` set on a new env, checked against the
    env's ``task`` (:func:`check_spec_task`), with ``max_episode_steps`` the env's own horizon
    (the single env and the vector env share it).

    The registry leaves ``max_episode_steps`` None: the env truncates at its ``horizon`` itself
    (a config key, overridable), and a registered value would make ``gymnasium.make`` wrap every
    env in a ``TimeLimit`` at that value, which would cut a longer ``horizon=`` short. So the spec
    of each env made reports the horizon it truncates at, whatever ``horizon=`` was given; a spec
    that says otherwise is refused (``ValueError``)."""

    task: str
    horizon: int  # set by the env's constructor (:func:`horizon_of` its config)
    _spec: Optional[EnvSpec] = None

    @property
    def spec(self) -> Optional[EnvSpec]:
        return self._spec

    @spec.setter
    def spec(self, value: Optional[EnvSpec]) -> None:
        check_spec_task(value, self.task)
        if value is not None:
            horizon = self.horizon
            if value.max_episode_steps is None:
                value = dataclasses.replace(value, max_episode_steps=horizon)
            elif value.max_episode_steps != horizon:
                raise ValueError(
                    f"{value.id!r}: max_episode_steps={value.max_episode_steps!r} is not the env's horizon "
                    f"({horizon} wingbeats, where it truncates): pass horizon={value.max_episode_steps!r} to change it"
                )
        self._spec = value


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
        obs, reward, terminated, truncated, info = self._core.step(as_action(action))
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
