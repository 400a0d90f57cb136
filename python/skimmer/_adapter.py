"""What the adapters (``env``, ``vector``, ``sb3``) and ``simulate`` share: the checks of what
Python hands the core (seeds, reset options, configs, states, actions) and the spaces.

Private: the public names are the adapters'. Each check raises ``ValueError`` naming the bad value
before the core is touched, so a refused call leaves the env as it was.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Mapping
from typing import Any, Callable, Optional, TypeVar, Union

import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from numpy.typing import NDArray

from . import _core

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


def start_columns(options: Optional[Mapping[str, Any]], n: int) -> dict[str, NDArray[np.float64]]:
    """Reset options (finite numbers: scalars, or one value per env, of y, ydot, xdot, x in SI) as
    per-env columns; ``ValueError`` naming the option otherwise (as the single env's checks)."""
    cols: dict[str, NDArray[np.float64]] = {}
    for k, v in start_options(options).items():
        refuse_masked(f"reset option {k!r}", v)
        try:
            a = np.asarray(v)
        except Exception:  # pragma: no cover - ragged or exotic values
            a = np.asarray(None, dtype=object)
        if a.dtype.kind not in "iuf":
            raise ValueError(f"reset option {k!r} must be finite numbers, got {v!r}")
        if a.shape not in ((), (n,)):
            raise ValueError(f"reset option {k!r} must be a number or one per env ({n}), got shape {a.shape}")
        col = np.broadcast_to(a.astype(np.float64), (n,)).copy()
        if not np.all(np.isfinite(col)):
            raise ValueError(f"reset option {k!r} must be finite, got {v!r}")
        cols[k] = col
    return cols


INFO_GROUPS = ("f64", "i64", "bool")
"""The batch's packed infos: per dtype, ``<group>_keys`` (names) and ``<group>`` (a keys × envs matrix)."""


def unpack_info(packed: dict[str, Any]) -> dict[str, NDArray[Any]]:
    """The batch's packed infos as one row view per key (all envs): the gymnasium vector layout."""
    return {k: row for group in INFO_GROUPS for k, row in zip(packed[group + "_keys"], packed[group])}


def info_dicts(packed: dict[str, Any]) -> list[dict[str, Any]]:
    """The batch's packed infos as one dict of Python scalars per env (SB3's layout): one
    ``tolist()`` per matrix, then the rows zipped with the keys (no per-env, per-key lookups)."""
    keys: list[str] = []
    rows: list[Any] = []
    for group in INFO_GROUPS:
        keys += packed[group + "_keys"]
        rows.append(zip(*packed[group].tolist()))  # per env: that dtype's values
    return [dict(zip(keys, f + i + b)) for f, i, b in zip(*rows)]
