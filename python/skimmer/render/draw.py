"""Drawing primitives of the side-view renderer, in place on a uint8 ``(H, W, 3)`` canvas.

Anti-aliased shapes (float math on the shape's bounding box only), pixel units, 0 = top edge.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Image",
    "FloatArray",
    "Color",
    "bbox",
    "blend",
    "centres",
    "fill_ellipse",
    "thick_line",
    "fill_triangle",
    "fill_rect",
    "rect_outline",
    "dashed_hline",
    "arrow",
]

Image = NDArray[np.uint8]
FloatArray = NDArray[np.float32]
Color = tuple[float, float, float]


def bbox(img: Image, x0: float, x1: float, y0: float, y1: float) -> tuple[int, int, int, int] | None:
    """Integer pixel box ``(r0, r1, c0, c1)`` covering [x0, x1] x [y0, y1], clipped."""
    h, w = img.shape[:2]
    c0 = max(int(math.floor(x0)), 0)
    c1 = min(int(math.ceil(x1)) + 1, w)
    r0 = max(int(math.floor(y0)), 0)
    r1 = min(int(math.ceil(y1)) + 1, h)
    if c0 >= c1 or r0 >= r1:
        return None
    return r0, r1, c0, c1


def blend(img: Image, box: tuple[int, int, int, int], alpha: FloatArray, color: Color) -> None:
    r0, r1, c0, c1 = box
    sub = img[r0:r1, c0:c1]
    f = sub.astype(np.float32)
    f += (np.asarray(color, dtype=np.float32) - f) * alpha[..., None]
    f += 0.5  # round; values stay within [0.5, 255.5)
    sub[...] = f.astype(np.uint8)


def centres(box: tuple[int, int, int, int]) -> tuple[FloatArray, FloatArray]:
    """Pixel-centre coordinates (column vector of rows ys, row vector of columns xs)."""
    r0, r1, c0, c1 = box
    ys = (np.arange(r0, r1, dtype=np.float32) + 0.5)[:, None]
    xs = (np.arange(c0, c1, dtype=np.float32) + 0.5)[None, :]
    return ys, xs


def fill_ellipse(
    img: Image,
    cx: float,
    cy: float,
    rx: float,
    ry: float,
    color: Color,
    alpha: float = 1.0,
) -> None:
    """Anti-aliased filled axis-aligned ellipse."""
    rx, ry = max(rx, 0.5), max(ry, 0.5)
    box = bbox(img, cx - rx - 1, cx + rx + 1, cy - ry - 1, cy + ry + 1)
    if box is None:
        return
    ys, xs = centres(box)
    q = np.sqrt(((xs - cx) / rx) ** 2 + ((ys - cy) / ry) ** 2)
    a = np.clip(0.5 - (q - 1.0) * min(rx, ry), 0.0, 1.0) * alpha
    blend(img, box, a.astype(np.float32), color)


def _half_width(width: float) -> float:
    """Half a stroke's width (px); strokes thinner than 0.5 px are drawn 0.5 px wide."""
    return max(width, 0.5) * 0.5


def _stroke(d: FloatArray, width: float) -> FloatArray:
    """Anti-aliased coverage at distance ``d`` (px) from the centre line of a stroke ``width`` px wide."""
    a: FloatArray = np.clip(_half_width(width) + 0.5 - d, 0.0, 1.0)
    return a


def thick_line(
    img: Image,
    x0: float,
    y0: float,
    x1: float,
    y1: float,
    width: float,
    color: Color,
    alpha: float = 1.0,
) -> None:
    """Anti-aliased thick segment with round caps (distance-to-segment mask)."""
    pad = _half_width(width) + 1.0
    box = bbox(img, min(x0, x1) - pad, max(x0, x1) + pad, min(y0, y1) - pad, max(y0, y1) + pad)
    if box is None:
        return
    ys, xs = centres(box)
    vx, vy = x1 - x0, y1 - y0
    len2 = vx * vx + vy * vy
    px, py = xs - x0, ys - y0
    if len2 > 1e-12:
        tt = np.clip((px * vx + py * vy) / len2, 0.0, 1.0)
    else:
        tt = np.zeros((1, 1), dtype=np.float32)
    d = np.hypot(px - tt * vx, py - tt * vy)
    a = _stroke(d, width) * alpha
    blend(img, box, a.astype(np.float32), color)


def fill_triangle(
    img: Image,
    pts: tuple[tuple[float, float], tuple[float, float], tuple[float, float]],
    color: Color,
    alpha: float = 1.0,
) -> None:
    """Anti-aliased filled triangle from signed distances to its three edges."""
    xs_p = [p[0] for p in pts]
    ys_p = [p[1] for p in pts]
    box = bbox(img, min(xs_p) - 1, max(xs_p) + 1, min(ys_p) - 1, max(ys_p) + 1)
    if box is None:
        return
    (ax, ay), (bx, by), (qx, qy) = pts
    area2 = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)
    if abs(area2) < 1e-9:
        return
    sign = 1.0 if area2 > 0 else -1.0
    ys, xs = centres(box)
    dists = []
    for (ex0, ey0), (ex1, ey1) in (((ax, ay), (bx, by)), ((bx, by), (qx, qy)), ((qx, qy), (ax, ay))):
        ex, ey = ex1 - ex0, ey1 - ey0
        norm = math.hypot(ex, ey)
        dists.append(sign * (ex * (ys - ey0) - ey * (xs - ex0)) / norm)
    inside = np.minimum(np.minimum(dists[0], dists[1]), dists[2])
    a = np.clip(inside + 0.5, 0.0, 1.0) * alpha
    blend(img, box, a.astype(np.float32), color)


def fill_rect(img: Image, x0: float, y0: float, x1: float, y1: float, color: Color, alpha: float = 1.0) -> None:
    """Filled rectangle [x0, x1) x [y0, y1), snapped to whole pixels."""
    h, w = img.shape[:2]
    c0, c1 = max(int(round(x0)), 0), min(int(round(x1)), w)
    r0, r1 = max(int(round(y0)), 0), min(int(round(y1)), h)
    if c0 >= c1 or r0 >= r1:
        return
    blend(img, (r0, r1, c0, c1), np.full((r1 - r0, c1 - c0), alpha, dtype=np.float32), color)


def rect_outline(img: Image, x0: float, y0: float, x1: float, y1: float, t: float, color: Color) -> None:
    fill_rect(img, x0, y0, x1, y0 + t, color)
    fill_rect(img, x0, y1 - t, x1, y1, color)
    fill_rect(img, x0, y0, x0 + t, y1, color)
    fill_rect(img, x1 - t, y0, x1, y1, color)


def dashed_hline(
    img: Image,
    row: float,
    x0: float,
    x1: float,
    dash: float,
    gap: float,
    thickness: float,
    color: Color,
    alpha: float = 1.0,
) -> None:
    """Horizontal dashed line centred on ``row`` (pixel units), vertically anti-aliased."""
    half = _half_width(thickness)
    box = bbox(img, x0, x1 - 1, row - half - 1, row + half + 1)
    if box is None:
        return
    ys, xs = centres(box)
    period = max(dash + gap, 1.0)
    on = (np.mod(xs - x0, period) < dash).astype(np.float32)
    a_rows = _stroke(np.abs(ys - row), thickness)
    blend(img, box, (a_rows * on * alpha).astype(np.float32), color)


def arrow(
    img: Image,
    x: float,
    y_tail: float,
    y_tip: float,
    shaft: float,
    head: float,
    color: Color,
) -> None:
    """Vertical arrow from ``y_tail`` to ``y_tip`` (rows)."""
    direction = 1.0 if y_tip > y_tail else -1.0
    head = min(head, abs(y_tip - y_tail))
    y_base = y_tip - direction * head
    thick_line(img, x, y_tail, x, y_base, shaft, color)
    fill_triangle(img, ((x, y_tip), (x - 0.6 * head, y_base), (x + 0.6 * head, y_base)), color)
