"""Helpers shared by the :mod:`skimmer.analysis` modules: array types, the core's defaults, the
paper's values (``paper_values.toml``) and small utilities."""

from __future__ import annotations

import functools
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Optional

import numpy as np
from numpy.typing import NDArray

from ..simulate import constants, defaults

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

PAPER_VALUES = Path(__file__).with_name("paper_values.toml")
"""The paper's claims and values, one entry per row of the reproduction table."""


def physics() -> dict[str, Any]:
    """The physical defaults (``envs/beetle.toml``, the core's one source of parameters)."""
    return dict(defaults()["physics"])


def given(**kwargs: Any) -> dict[str, Any]:
    """The keyword arguments that are not ``None``: a ``None`` parameter means the core's default,
    so it is left out of the call it is forwarded to."""
    return {k: v for k, v in kwargs.items() if v is not None}


def model_constants(legs: Optional[int] = None) -> dict[str, float]:
    """``skimmer.constants`` for ``legs`` claws in the water (``None``: the core's default)."""
    return constants(**given(n_legs=legs))


def n_legs(legs: Optional[int]) -> int:
    """``legs``, or the core's default number of claws in the water when ``None``."""
    return int(physics()["n_legs"]) if legs is None else int(legs)


def frequency() -> float:
    """The core's default wingbeat frequency (Hz)."""
    return float(constants()["frequency"])


def stroke_phase() -> float:
    """The core's default stroke phase at ``t = 0`` (rad, ``envs/simulate.toml``)."""
    return float(defaults()["simulate"]["phi"])


def stroke_defaults() -> dict[str, float]:
    """The core's defaults of the three take-off map parameters: wingbeat frequency ``f`` (Hz),
    up/downstroke force ratio ``r`` and initial stroke phase ``phi`` (rad)."""
    return {"f": frequency(), "r": float(physics()["r"]), "phi": stroke_phase()}


def lift_for_weight(r: Optional[float] = None) -> float:
    """The lift amplitude ``q = π/(1−r)`` whose mean over a wingbeat, ``q(1−r)/π``, equals the
    weight (``r``: the core's default when ``None``)."""
    rr = float(physics()["r"]) if r is None else float(r)
    return math.pi / (1.0 - rr)


def scales(legs: Optional[int] = None) -> tuple[float, float, float]:
    """``H`` (m), the ẏ scale ``2πfH`` (m/s) and the wingbeat period (s)."""
    c = model_constants(legs)
    return c["H"], c["ydot_scale"], c["period"]


def first(times: Sequence[float], limit: float = math.inf) -> float:
    """The first of ``times`` when it is at most ``limit``, else NaN."""
    return float(times[0]) if len(times) and times[0] <= limit else math.nan


def elapsed(t0: float) -> float:
    return float(time.perf_counter() - t0)


@functools.lru_cache(maxsize=1)
def _paper_values() -> dict[str, Any]:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python < 3.11 reads the file with the tomli backport
        import tomli as tomllib
    with PAPER_VALUES.open("rb") as fh:
        data: dict[str, Any] = tomllib.load(fh)
    return data


def paper_values() -> dict[str, dict[str, Any]]:
    """The entries of ``paper_values.toml`` in the file's order, by key (a fresh copy)."""
    return {k: dict(v) for k, v in _paper_values().items()}


def paper_value(key: str) -> dict[str, Any]:
    """One entry of ``paper_values.toml`` (``KeyError`` naming the known keys otherwise)."""
    values = paper_values()
    if key not in values:
        raise KeyError(f"no paper value {key!r}; known: {', '.join(values)}")
    return values[key]
