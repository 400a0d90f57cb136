"""The open-loop science API: ``skimmer.simulate``."""

from __future__ import annotations

import math
from typing import Any, Optional, Union

import numpy as np
from numpy.typing import ArrayLike

from . import _core
from ._adapter import refuse_masked


def _schedule(name: str, v: ArrayLike, n: int) -> np.ndarray:
    a = np.atleast_1d(np.asarray(v, dtype=np.float64))
    if a.ndim != 1 or (a.size != 1 and a.size != n):
        raise ValueError(f"`{name}` must be a scalar or an array of length n_wingbeats = {n}, got shape {np.shape(v)}")
    return np.ascontiguousarray(a)


def _count(name: str, n: Any, minimum: int = 0) -> int:
    """An integer argument (not a bool, not a float that would be truncated) >= ``minimum``."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {n!r}")
    return int(n)


def _n_wingbeats(n: Any) -> int:
    return _count("n_wingbeats", n)


def simulate(
    q: Union[float, ArrayLike],
    p: Union[float, ArrayLike],
    n_wingbeats: int,
    *,
    legs: Optional[int] = None,
    r: Optional[float] = None,
    phi: Optional[float] = None,
    f: Optional[float] = None,
    y0: Optional[float] = None,
    ydot0: float = 0.0,
    xdot0: float = 0.0,
    meniscus: Optional[str] = None,
    rtol: Optional[float] = None,
    dense: bool = False,
    dense_per_beat: Optional[int] = None,
    wetted: Optional[bool] = None,
    x0: float = 0.0,
    params: Optional[dict[str, Any]] = None,
) -> dict[str, Any]:
    """Integrates the model open loop over ``n_wingbeats`` wingbeats.

    ``q`` (lift amplitude / weight) and ``p`` (thrust-to-lift ratio) are scalars or arrays of
    length ``n_wingbeats``, held over each wingbeat ``t ∈ [k/f, (k+1)/f)``; the stroke phase at
    ``t = 0`` is ``phi``. ``y0=None`` starts at rest (``y = -H, ẏ = 0`` in the literal model).
    ``params`` overrides other keys of ``envs/beetle.toml`` (e.g. ``{"sigma": 0.05}``).

    Every keyword left at ``None`` takes the core's default (one source: ``envs/beetle.toml``
    for ``legs`` = ``n_legs``, ``r``, ``f`` = ``frequency``, ``meniscus``, ``wetted``;
    ``envs/simulate.toml`` for ``phi``, ``rtol`` and ``dense_per_beat``; see
    :func:`skimmer.defaults`). A key given both as a keyword and in ``params`` is an error.

    Returns numpy arrays ``t, x, xdot, y, ydot, attached, wing_work`` of length
    ``n_wingbeats + 1`` (state at each ``t = k/f``, SI units), lists ``takeoff_times`` (every
    meniscus break) and ``reattach_times``, integrator ``stats``, and with ``dense=True`` a
    ``dense`` dict sampled ``dense_per_beat`` times per wingbeat.
    """
    _no_masks(q=q, p=p)
    n = _n_wingbeats(n_wingbeats)
    qa = _schedule("q", q, n)
    pa = _schedule("p", p, n)
    if dense_per_beat is not None:
        dense_per_beat = _count("dense_per_beat", dense_per_beat, minimum=1)
    args = _setup_args(legs=legs, r=r, f=f, phi=phi, meniscus=meniscus, rtol=rtol, wetted=wetted)
    return _core.simulate(
        qa,
        pa,
        n,
        args,
        params,
        None if y0 is None else float(y0),
        float(ydot0),
        float(xdot0),
        float(x0),
        bool(dense),
        dense_per_beat,
    )


# simulate()'s keyword names -> the config keys of envs/beetle.toml and envs/simulate.toml
_KEYS = {
    "legs": "n_legs",
    "f": "frequency",
    "r": "r",
    "phi": "phi",
    "meniscus": "meniscus",
    "rtol": "rtol",
    "wetted": "wetted",
}


def _no_masks(**arrays: Any) -> None:
    """``ValueError`` for a masked array among ``arrays``: its mask would be dropped."""
    for name, v in arrays.items():
        refuse_masked(f"`{name}`", v)


def _setup_args(**kw: Any) -> dict[str, Any]:
    """The keyword arguments the caller set, under their config keys (checked in Rust)."""
    return {_KEYS[k]: v for k, v in kw.items() if v is not None}


def defaults() -> dict[str, Any]:
    """The core's defaults: ``{"physics": envs/beetle.toml, "simulate": envs/simulate.toml}``."""
    return dict(_core.defaults())


def constants(**params: Any) -> dict[str, float]:
    """Derived constants (H, F, weight, ydot_scale, c_min, period, rest_height, q_static, …)
    for the default parameters with ``params`` overriding keys of ``envs/beetle.toml``."""
    return dict(_core.constants(params or None))


def simulate_batch(
    q: ArrayLike,
    p: ArrayLike,
    n_wingbeats: int,
    *,
    y0: Optional[ArrayLike] = None,
    ydot0: ArrayLike = 0.0,
    xdot0: ArrayLike = 0.0,
    threads: Optional[int] = None,
    legs: Optional[int] = None,
    r: Optional[ArrayLike] = None,
    phi: Optional[ArrayLike] = None,
    f: Optional[ArrayLike] = None,
    meniscus: Optional[str] = None,
    rtol: Optional[float] = None,
    wetted: Optional[bool] = None,
    params: Optional[dict[str, Any]] = None,
) -> dict[str, Any]:
    """Many open-loop runs at once, in parallel in Rust (``threads=None``: all cores).

    Rows b = 0…B−1: ``q``, ``p`` of shape ``(B,)`` (held) or ``(B, n_wingbeats)`` (schedules);
    ``y0`` (``None`` or NaN entries: rest), ``ydot0``, ``xdot0``, and ``f``, ``r``, ``phi`` (for
    parameter sweeps such as take-off maps) scalars or ``(B,)``. Returns
    arrays ``t, x, xdot, y, ydot, attached`` of shape ``(B, n_wingbeats + 1)`` and per-row lists
    ``takeoff_times``, ``reattach_times``; row b equals ``simulate`` of row b, bit for bit.
    Keywords left at ``None`` take the core's defaults, as in :func:`simulate`.
    """
    _no_masks(q=q, p=p, y0=y0, ydot0=ydot0, xdot0=xdot0, r=r, phi=phi, f=f)
    n = _n_wingbeats(n_wingbeats)
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1):
        raise ValueError(f"threads must be a positive integer or None, got {threads!r}")
    qa = np.asarray(q, dtype=np.float64)
    pa = np.asarray(p, dtype=np.float64)
    if qa.ndim == 0 and pa.ndim == 0:
        raise ValueError("simulate_batch needs at least one of q, p with a batch dimension")
    b = qa.shape[0] if qa.ndim > 0 else pa.shape[0]

    def rows(name: str, a: np.ndarray) -> np.ndarray:
        if a.ndim == 0:
            a = np.full(b, float(a))
        if a.ndim == 1:
            a = a.reshape(b if a.shape[0] == b else -1, 1)
        if a.ndim != 2 or a.shape[0] != b or a.shape[1] not in (1, n):
            raise ValueError(f"`{name}` must have shape ({b},) or ({b}, {n}), got {a.shape}")
        return np.ascontiguousarray(a)

    def col(v: Any, default: float) -> np.ndarray:
        a = np.full(b, default) if v is None else np.broadcast_to(np.asarray(v, dtype=np.float64), (b,))
        return np.ascontiguousarray(a, dtype=np.float64)

    def per_row(v: Optional[ArrayLike]) -> Optional[np.ndarray]:
        if v is None or np.ndim(v) == 0:
            return None
        return col(v, 0.0)

    def scalar(v: Optional[ArrayLike]) -> Optional[float]:
        return None if v is None or np.ndim(v) > 0 else float(np.asarray(v, dtype=np.float64))

    args = _setup_args(
        legs=legs, r=scalar(r), f=scalar(f), phi=scalar(phi), meniscus=meniscus, rtol=rtol, wetted=wetted
    )
    return _core.simulate_batch(
        rows("q", qa),
        rows("p", pa),
        n,
        col(y0, math.nan),
        col(ydot0, 0.0),
        col(xdot0, 0.0),
        threads,
        args,
        params,
        per_row(f),
        per_row(r),
        per_row(phi),
    )


def lyapunov(
    q: ArrayLike,
    p: float = 1.0,
    *,
    transient: int = 100,
    beats: int = 300,
    d0: float = 1e-7,
    threads: Optional[int] = None,
    legs: Optional[int] = None,
    r: Optional[float] = None,
    phi: Optional[float] = None,
    f: Optional[float] = None,
    meniscus: Optional[str] = None,
    rtol: Optional[float] = None,
    wetted: Optional[bool] = None,
    y0: Optional[float] = None,
    params: Optional[dict[str, Any]] = None,
) -> dict[str, Any]:
    """Largest Lyapunov exponent (1/s) of the vertical motion for each q (constant q, p), from
    rest (or ``y0``), after ``transient`` wingbeats, over ``beats`` wingbeats; two-trajectory
    method renormalised every wingbeat at separation ``d0`` in the scaled (y/H, ẏ/2πfH) plane.

    Returns arrays ``q``, ``exponent`` (−inf: both trajectories came to rest on a switch — a
    superstable orbit; NaN: took off during the transient), ``beats`` averaged, ``broke``."""
    _no_masks(q=q)
    qa = np.ascontiguousarray(np.atleast_1d(np.asarray(q, dtype=np.float64)))
    args = _setup_args(legs=legs, r=r, f=f, phi=phi, meniscus=meniscus, rtol=rtol, wetted=wetted)
    return _core.lyapunov(
        qa,
        float(p),
        _count("transient", transient),
        _count("beats", beats),
        float(d0),
        threads,
        args,
        params,
        None if y0 is None else float(y0),
    )
