"""What the figure modules share: the run's :class:`Context`, JSON output and small drawing helpers."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path
from typing import Any, Optional

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .. import analysis as an  # noqa: E402

REGIME_COLOURS: tuple[str, ...] = ("tab:blue", "black", "tab:orange", "tab:red")
"""Colour of each regime code of :data:`skimmer.analysis.REGIMES`."""


class Context:
    """Settings and the analyses computed so far (shared between figures and the table)."""

    def __init__(self, quick: bool, threads: Optional[int]) -> None:
        self.quick = quick
        self.threads = threads
        self.cache: dict[str, Any] = {}

    def get(self, key: str, make: Optional[Callable[[], Any]] = None) -> Any:
        """The analysis ``key``: a reproduction-table input (``analysis.TABLE_KEYS``) unless
        ``make`` builds a figure-only one."""
        if key not in self.cache:
            self.cache[key] = make() if make is not None else an.table_input(key, self.quick, self.threads)
        return self.cache[key]


def jsonable(obj: Any, digits: int = 7) -> Any:
    """Plain JSON values: arrays to lists, floats to ``digits`` significant digits, NaN to
    ``null`` and ±inf to the strings ``"inf"``/``"-inf"``."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, digits) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), digits)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if math.isnan(x):
            return None
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return float(f"{x:.{digits}g}")
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)


def write(out: Path, name: str, fig: Figure, data: dict[str, Any], digits: int = 7) -> None:
    """``out/<name>.png`` (the figure, then closed) and ``out/<name>.json`` (the numbers drawn)."""
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / f"{name}.png", dpi=110)
    plt.close(fig)
    text = json.dumps(jsonable(data, digits), indent=None, separators=(",", ":"), ensure_ascii=False)
    (out / f"{name}.json").write_text(text + "\n")


def hlines(ax: Axes, h: float = 1.0) -> None:
    """Dotted ±``h`` and dashed 0 (the meniscus limits and the water level, scaled)."""
    for v, ls in ((h, ":"), (0.0, "--"), (-h, ":")):
        ax.axhline(v, color="0.5", lw=0.8, ls=ls)


def phase_label(phi: float) -> str:
    """A phase as a simple multiple of π (``π/2``), else in radians."""
    if not math.isfinite(phi):
        return f"{phi}"
    frac = Fraction(phi / math.pi).limit_denominator(12)
    if frac == 0 or abs(float(frac) * math.pi - phi) > 1e-9:
        return f"{phi:.3g}"
    num = {1: "", -1: "−"}.get(frac.numerator, str(frac.numerator))
    return f"{num}π" + ("" if frac.denominator == 1 else f"/{frac.denominator}")
