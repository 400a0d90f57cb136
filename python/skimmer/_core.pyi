"""Type stubs for the compiled extension ``skimmer._core`` (source: ``src/python/``).

The module only converts values, releases the GIL and maps errors: configuration and input
errors raise ``ValueError`` (``TypeError`` for values of an unsupported Python type), calls
outside an episode and integrator failures raise ``RuntimeError``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any, Optional, SupportsFloat, Union, final

import numpy as np
from numpy.typing import NDArray
from typing_extensions import Self

__all__ = [
    "Env",
    "BatchEnv",
    "ActionMap",
    "simulate",
    "simulate_batch",
    "lyapunov",
    "constants",
    "defaults",
    "tasks",
    "builtin_config",
    "_debug_panic",
    "_at_exit",
    "state_with_stream",
    "drag_forces",
    "__version__",
    "OBS_LIMIT",
    "EPISODE_VALUES",
]

__version__: str
"""The crate version (``CARGO_PKG_VERSION``)."""

OBS_LIMIT: float
"""The scaled ``y``, ``ẏ`` and ``ẋ`` of an observation are clipped to ``±OBS_LIMIT``."""

EPISODE_VALUES: dict[str, str]
"""The per-episode values a task's metric can summarise (``tasks()[i]["metrics"][j]["of"]``),
each with how it is computed from the steps' infos."""

_Action = Union[NDArray[Any], Sequence[SupportsFloat]]
"""A length-2 action: any numeric (float, int or bool) array-like of shape ``(2,)``, not a masked
array. The core checks the shape and type (``ValueError``) and reads it as float64."""

_Overrides = dict[str, Any]
"""Config overrides ``{"key" or "section.key": value}`` (bool, int, float, str, lists)."""

_Info = dict[str, Union[float, int, bool]]
"""One env's info: every key of the core's step-info table (``src/env/info.rs``)."""

@final
class ActionMap:
    """A task's action ↔ (q, p) map, from its resolved ``[action]`` limits (vectorised)."""

    def __new__(
        cls,
        task: str,
        overrides: Optional[_Overrides] = None,
        config_path: Optional[Union[str, os.PathLike[str]]] = None,
    ) -> Self:
        """The map of the config ``Env(task, overrides, config_path)`` would use."""
    def to_qp(self, actions: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(q, p)`` of actions of shape ``(..., 2)`` (clipped to ``[-1, 1]``, force-capped)."""
    def to_action(self, q: NDArray[np.float64], p: NDArray[np.float64]) -> NDArray[np.float32]:
        """float32 actions ``(..., 2)`` asking for ``(q, p)`` (clipped; the cap is not inverted)."""
    @property
    def limits(self) -> dict[str, float]:
        """``q_min``, ``q_max``, ``p_min``, ``p_max``, ``force_max``."""

@final
class Env:
    """One skimmer environment (a wingbeat per step). Wrapped by ``skimmer.SkimmerEnv``."""

    # pyo3's `#[new]` is `__new__` (the runtime `__init__` is `object.__init__`); for callers
    # this is the constructor `Env(task, overrides=None, config_path=None)`.
    def __new__(
        cls,
        task: str,
        overrides: Optional[_Overrides] = None,
        config_path: Optional[Union[str, os.PathLike[str]]] = None,
    ) -> Self:
        """The built-in ``envs/<task>.toml`` (``task``: ``"takeoff"`` or ``"skim"``), or the
        file at ``config_path``, with ``overrides`` applied. Raises ``ValueError`` naming the
        key on an unknown key or a bad value, ``TypeError`` on an unsupported value type."""

    def reset(
        self,
        seed: Optional[int] = None,
        y: Optional[float] = None,
        ydot: Optional[float] = None,
        xdot: Optional[float] = None,
        x: Optional[float] = None,
    ) -> tuple[NDArray[np.float32], _Info]:
        """Starts an episode; returns the observation ``[y/H, ẏ/(2πfH), ẋ/c_min, attached]`` and
        the info of the start state. ``seed`` (an unsigned 64-bit integer) reseeds the env's
        stream; ``y``, ``ydot``, ``xdot``, ``x`` (SI units) fix the start state."""

    def step(self, action: _Action) -> tuple[NDArray[np.float32], float, bool, bool, _Info]:
        """Advances one wingbeat: ``(obs, reward, terminated, truncated, info)``. Raises
        ``ValueError`` on a malformed or non-finite action (the env is unchanged) and
        ``RuntimeError`` before ``reset`` or after the episode ended."""

    def action_to_qp(self, action: _Action) -> tuple[float, float]:
        """The ``(q, p)`` an action maps to (clipped to ``[-1, 1]``, then force-capped)."""
    @property
    def action_map(self) -> ActionMap:
        """The env's action ↔ (q, p) map."""

    def state(self) -> dict[str, Any]:
        """The SI state: ``t``, ``x``, ``xdot``, ``y``, ``ydot`` (float) and ``attached``
        (bool)."""
    def get_state(self) -> bytes:
        """The exact dynamical state and random stream."""
    def set_state(self, state: bytes) -> None:
        """Restores ``get_state()``: the next steps are bit-identical."""
    def __reduce__(self) -> tuple[Any, tuple[str, bytes]]: ...
    @staticmethod
    def _restore(config: str, state: bytes) -> Env: ...
    @property
    def config(self) -> dict[str, Any]:
        """The whole task config as nested dicts (after overrides)."""

    @property
    def constants(self) -> dict[str, float]:
        """Derived constants: ``H``, ``F``, ``weight``, ``ydot_scale``, ``c_min``, ``period``,
        ``rest_height``, ``q_static``, ``r_claw``, ``frequency``."""

def simulate(
    q: NDArray[np.float64],
    p: NDArray[np.float64],
    n_wingbeats: int,
    args: Optional[_Overrides] = None,
    params: Optional[_Overrides] = None,
    y0: Optional[float] = None,
    ydot0: float = 0.0,
    xdot0: float = 0.0,
    x0: float = 0.0,
    dense: bool = False,
    dense_per_beat: Optional[int] = None,
) -> dict[str, Any]:
    """Open-loop simulation; see ``skimmer.simulate`` for the documented signature.

    ``q``, ``p``: contiguous 1-D float64 arrays of length 1 or ``n_wingbeats``; ``args``: the
    settings the caller gave, under their config keys (``n_legs``, ``r``, ``frequency``, ``phi``,
    ``meniscus``, ``rtol``, ``wetted``), ``params`` further keys of envs/beetle.toml; the rest
    are the core's defaults. Returns float64 arrays ``t, x, xdot, y, ydot, wing_work`` and bool
    array ``attached`` (length ``n_wingbeats + 1``), lists ``takeoff_times`` and
    ``reattach_times``, a ``stats`` dict (``steps``, ``rejected``, ``events``, ``rhs_evals``)
    and, with ``dense``, a ``dense`` dict of arrays ``t, x, xdot, y, ydot, attached``."""

def defaults() -> dict[str, dict[str, Any]]:
    """The core's defaults: ``{"physics": envs/beetle.toml, "simulate": envs/simulate.toml}``."""

def tasks() -> list[dict[str, Any]]:
    """The task registry, one dict per task and level: ``name``, ``id`` (gymnasium id), ``task``,
    ``level`` (bool), ``doc``, ``config`` (TOML), ``survival`` (bool: reaching the horizon is a
    success), ``metrics`` and ``arguments``.

    ``metrics``: what an evaluation reports, dicts of ``name`` (the result's key), ``of`` (a key
    of :data:`EPISODE_VALUES`), ``over`` (``"all"`` or ``"successes"``), ``aggregate``
    (``"mean"``, ``"rate"``, ``"median"`` or ``"p90"``), ``per`` (``None`` or a key of the env's
    ``constants`` each value is divided by), ``factor`` (then multiplied by), ``unit``,
    ``headline`` (exactly one per task: the number a summary across tasks shows) and ``meaning``.

    ``arguments``: the keys of the task's section, dicts of ``key``, ``default`` (this env's) and
    ``meaning``."""

def constants(params: Optional[_Overrides] = None) -> dict[str, float]:
    """The model constants of a parameter set (``params``: overrides of envs/beetle.toml)."""

def drag_forces(xdot: NDArray[np.float64], params: Optional[_Overrides] = None) -> dict[str, NDArray[np.float64]]:
    """The core's horizontal drag terms (N) at speeds ``xdot``: ``air``, ``water``, ``capillary``."""

def _debug_panic(msg: str) -> None:
    """Panics inside the Rust guard on purpose: raises ``RuntimeError`` (tests only)."""

def _at_exit() -> None:
    """The ``atexit`` hook registered at import: no thread re-takes the GIL from a skimmer call
    after it (a daemon thread inside a call at exit parks instead of aborting the process)."""

def state_with_stream(state: bytes, stream: int) -> bytes:
    """``state`` (bytes of ``get_state``) on the random stream ``stream``: the seed and position
    kept, an independent future of the noise. Raises ``ValueError`` on bytes that are not a state."""

def builtin_config(task: str) -> str:
    """The built-in task file ``envs/<task>.toml`` as text (``ValueError`` for another task)."""

# What a batch step returns: obs, rewards, terminated, truncated, infos, reset mask, final obs and
# final infos (the last two only with autoreset="same_step").
_BatchStep = tuple[
    NDArray[np.float32],
    NDArray[np.float64],
    NDArray[np.bool_],
    NDArray[np.bool_],
    dict[str, NDArray[Any]],
    NDArray[np.bool_],
    Optional[NDArray[np.float32]],
    Optional[dict[str, NDArray[Any]]],
]

@final
class BatchEnv:
    """``n_envs`` envs of one task stepped together on a Rust thread pool (GIL released).

    Env i of a reset with ``seed=s`` is seeded ``s + i``; results are bit-identical for any
    thread count. Every returned array is freshly allocated."""

    def __new__(
        cls,
        task: str,
        n_envs: int,
        overrides: Optional[_Overrides] = None,
        config_path: Optional[str] = None,
        threads: Optional[int] = None,
        autoreset: str = "next_step",
    ) -> Self: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def threads(self) -> int: ...
    def reset(
        self,
        seed: Optional[int] = None,
        y: Optional[NDArray[np.float64]] = None,
        ydot: Optional[NDArray[np.float64]] = None,
        xdot: Optional[NDArray[np.float64]] = None,
        x: Optional[NDArray[np.float64]] = None,
    ) -> tuple[NDArray[np.float32], dict[str, NDArray[Any]]]:
        """Resets every env; returns observations ``(n_envs, 4)`` and the packed info columns."""
    def step(self, actions: Union[NDArray[Any], Sequence[Sequence[SupportsFloat]]]) -> _BatchStep:
        """Steps with ``actions``, any numeric array-like of shape ``(n_envs, 2)`` (checked as an
        action of ``Env.step`` is): (obs, rewards, terminated, truncated,
        infos, reset mask, final obs, final infos); the last two only with ``autoreset="same_step"``."""
    def last_step(self) -> _BatchStep:
        """What the last successful ``step`` returned, rebuilt from the batch's records."""
    @property
    def steps(self) -> int:
        """Successful steps since the batch was built (a caller interrupted as a step returned
        tells from it whether the step happened)."""
    def state(self, i: int) -> dict[str, Any]:
        """SI state of env ``i``."""
    def get_state(self) -> list[bytes]:
        """Every env's exact state."""
    def set_state(self, states: Sequence[bytes]) -> None:
        """Restores ``get_state()``; on a bad state no env changes."""
    def __reduce__(self) -> tuple[Any, tuple[str, int, int, str, list[bytes]]]: ...
    @staticmethod
    def _restore(config: str, n_envs: int, threads: int, autoreset: str, states: Sequence[bytes]) -> BatchEnv: ...
    @property
    def config(self) -> dict[str, Any]: ...
    @property
    def constants(self) -> dict[str, float]: ...
    @property
    def action_map(self) -> ActionMap: ...

def simulate_batch(
    q: NDArray[np.float64],
    p: NDArray[np.float64],
    n_wingbeats: int,
    y0: NDArray[np.float64],
    ydot0: NDArray[np.float64],
    xdot0: NDArray[np.float64],
    threads: Optional[int],
    args: Optional[_Overrides] = None,
    params: Optional[_Overrides] = None,
    row_f: Optional[NDArray[np.float64]] = None,
    row_r: Optional[NDArray[np.float64]] = None,
    row_phi: Optional[NDArray[np.float64]] = None,
) -> dict[str, Any]:
    """Batched open-loop simulation; see ``skimmer.simulate_batch``. ``q``, ``p``: ``(B, 1)`` or
    ``(B, n_wingbeats)``; ``y0`` NaN = rest."""

def lyapunov(
    q: NDArray[np.float64],
    p: float,
    transient: int,
    beats: int,
    d0: float,
    threads: Optional[int],
    args: Optional[_Overrides] = None,
    params: Optional[_Overrides] = None,
    y0: Optional[float] = None,
) -> dict[str, Any]:
    """Largest Lyapunov exponents; see ``skimmer.lyapunov``."""
