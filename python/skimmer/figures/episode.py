"""What the episode pictures share (``skimmer.tools.demo``'s take-off, ``train.plots``): the median
episode's seed, the claw height on a broken axis, and saving a figure as PNG and PDF.

- :func:`median_seed`: the example episode of a policy is its median one, by a stated score
  (the take-off time, a failure ranking last; the return on Skim), so a picture shows what the
  policy usually does rather than a lucky or an unlucky seed.
- :func:`draw_height`: y/H on two axes that share t: the lower one fits the pumping in the
  meniscus band (the dip below −H included), the upper one the whole airborne climb; the axes
  are broken at ``split`` (diagonal marks), so neither clips the data.
- :func:`save`: ``<name>.png`` (150 dpi) and ``<name>.pdf`` (vector) beside it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["draw_height", "median_seed", "save", "takeoff_score", "DPI"]

DPI = 150
"""The PNGs' resolution (the PDF beside each is vector)."""


def median_seed(scores: ArrayLike, seed: int) -> int:
    """The seed of the median episode: episode k (seeded ``seed + k``) has ``scores[k]``; the
    episodes ranked by score (ties by seed), the one at rank ``(n - 1) // 2`` (the median for odd
    n, the lower of the two middle ones for even n). ``inf`` ranks last, NaN is refused."""
    s = np.asarray(scores, dtype=np.float64).ravel()
    if s.size == 0 or np.isnan(s).any():
        raise ValueError("median_seed needs at least one score and no NaN")
    order = np.lexsort((np.arange(s.size), s))
    return seed + int(order[(s.size - 1) // 2])


def takeoff_score(success: ArrayLike, last_break_time: ArrayLike) -> NDArray[np.float64]:
    """The take-off time of each episode (s), ``inf`` where it did not take off."""
    ok = np.asarray(success, dtype=bool)
    t = np.asarray(last_break_time, dtype=np.float64)
    return np.where(ok & np.isfinite(t), t, np.inf)


def draw_height(
    ax_hi: Any,
    ax_lo: Any,
    t_ms: ArrayLike,
    y_h: ArrayLike,
    attached: ArrayLike,
    breaks_ms: ArrayLike = (),
    split: float = 1.6,
    legend: bool = True,
) -> tuple[tuple[float, float], tuple[float, float]]:
    """y/H against t (ms) on a broken axis: ``ax_lo`` from below the data's minimum to ``split``
    (the meniscus band ±H, attached blue), ``ax_hi`` from ``split`` to above its maximum (the
    climb, airborne red). Dotted verticals at the meniscus breaks. Returns the two y ranges.
    Where the claw never rises above ``split`` the upper axis is left empty, marked so."""
    t = np.asarray(t_ms, dtype=np.float64)
    y = np.asarray(y_h, dtype=np.float64)
    att = np.asarray(attached, dtype=bool)
    lo = float(np.nanmin(y))
    hi = float(np.nanmax(y))
    for ax in (ax_hi, ax_lo):
        ax.plot(t, np.where(att, y, np.nan), color="tab:blue", lw=1.1, label="attached (claw pinned)")
        ax.plot(t, np.where(~att, y, np.nan), color="tab:red", lw=1.1, label="airborne")
        for tb in np.asarray(breaks_ms, dtype=np.float64):
            ax.axvline(tb, color="tab:red", ls=":", lw=0.8)
    ax_lo.axhspan(-1, 1, color="tab:blue", alpha=0.08, label="meniscus band ±H")
    ax_lo.axhline(0, color="tab:blue", lw=0.6)
    pad = 0.08 * (split - min(lo, -1.0))
    lo_range = (min(lo, -1.0) - pad, split)
    ax_lo.set_ylim(*lo_range)
    if hi > split:
        hi_range = (split, hi + 0.04 * (hi - split))
    else:
        hi_range = (split, 2.0 * split)
        ax_hi.text(0.5, 0.5, "stays below the break", transform=ax_hi.transAxes, ha="center", va="center", fontsize=8)
    ax_hi.set_ylim(*hi_range)
    ax_hi.spines["bottom"].set_visible(False)
    ax_lo.spines["top"].set_visible(False)
    ax_hi.tick_params(bottom=False, labelbottom=False)
    kw: dict[str, Any] = {"marker": [(-1, -0.5), (1, 0.5)], "markersize": 8, "linestyle": "none", "color": "k"}
    kw["mec"], kw["mew"], kw["clip_on"] = "k", 1, False
    ax_hi.plot([0, 1], [0, 0], transform=ax_hi.transAxes, **kw)
    ax_lo.plot([0, 1], [1, 1], transform=ax_lo.transAxes, **kw)
    if legend:
        handles, labels = [], []
        for ax in (ax_hi, ax_lo):
            h, lab = ax.get_legend_handles_labels()
            for hh, ll in zip(h, lab):
                if ll not in labels:
                    handles.append(hh)
                    labels.append(ll)
        ax_hi.legend(handles, labels, loc="upper left", fontsize=7)
    return lo_range, hi_range


def save(fig: Any, path: Path) -> list[Path]:
    """``path`` (a ``.png``, :data:`DPI`) and the same name ``.pdf``; the figure is closed."""
    import matplotlib.pyplot as plt

    png, pdf = path.with_suffix(".png"), path.with_suffix(".pdf")
    fig.savefig(png, dpi=DPI)
    fig.savefig(pdf)
    plt.close(fig)
    return [png, pdf]
