"""The side-view scene: layout, colours, sky and water, the beetle, gauges; the frame functions.

See :mod:`skimmer.render` for what is drawn and how it scales.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from .draw import Color, FloatArray, Image, arrow, dashed_hline, fill_ellipse, fill_rect, rect_outline, thick_line
from .state import RenderState, default_constants
from .text import draw_text, text_size

__all__ = ["render_side_view", "blank_frame"]

_REF_WIDTH = 480
_REF_HEIGHT = 320

# Geometry (pixels at the 480x320 reference size; scaled by ``k``).
_WATER_ROW_FRAC = 0.55  # undisturbed water line, fraction of the height from the top
_BAND_FRAC = 0.40  # [-H, +H] spans this fraction of the image height
_PX_PER_M = 15_000.0  # horizontal scale: 6 mm body -> 90 px
_BODY_RX = 45.0
_BODY_RY = 15.0
_LEG_LEN = 34.0  # claw point to body underside, vertical
_WING_LEN = 75.0
_MENISCUS_HALF_WIDTH = 70.0  # the meniscus profile reaches 0 this far from the claw
_TEXTURE_PERIOD_M = 12e-3  # every texture wavelength divides this period
_TICK_SPACING_M = 2e-3
_VEL_SCALE = 0.2  # m/s giving ~3/4 of the maximum velocity-arrow length
_GAUGE_Q_FULL = 8.0  # full scale of the q and p gauges when the state carries no action limits
_GAUGE_P_FULL = 3.0

# Colours (RGB, 0..255).
_SKY_TOP: Color = (140, 188, 232)
_SKY_HORIZON: Color = (222, 238, 250)
_WATER_TOP: Color = (58, 122, 184)
_WATER_DEEP: Color = (16, 48, 100)
_SURFACE: Color = (205, 232, 250)
_TICK: Color = (12, 32, 66)
_BAND: Color = (200, 50, 50)
_BODY: Color = (58, 40, 24)
_HEAD: Color = (40, 28, 18)
_ELYTRA_SHINE: Color = (120, 88, 52)
_LEG: Color = (35, 25, 15)
_CLAW_PINNED: Color = (245, 205, 40)
_CLAW_FREE: Color = (150, 150, 150)
_WING_DOWN: Color = (225, 80, 35)
_WING_UP: Color = (105, 70, 175)
_VEL_ARROW: Color = (20, 120, 40)
_CLAMP_ARROW: Color = (210, 30, 30)
_GAUGE_BG: Color = (250, 250, 250)
_GAUGE_FRAME: Color = (30, 30, 30)
_GAUGE_Q: Color = (40, 165, 60)
_GAUGE_P: Color = (235, 140, 30)
_TEXT: Color = (20, 20, 30)
_TEXT_BACK: Color = (250, 250, 250)


@dataclass(frozen=True)
class _Layout:
    width: int
    height: int
    k: float  # pixel scale factor relative to 480x320
    water_row: float  # row (pixel units, 0 = top edge) of the undisturbed water line
    v_px_per_m: float  # vertical scale, px per metre (exaggerated)
    h_px_per_m: float  # horizontal scale, px per metre
    claw_col: float  # column of the claw point (the beetle stays centred)


def _finite(value: float, default: float) -> float:
    """``float(value)`` if finite, else ``default`` (NaN) or a large clamp (+-inf)."""
    v = float(value)
    if math.isnan(v):
        return default
    if math.isinf(v):
        return math.copysign(1e30, v)
    return v


def _layout(width: int, height: int, H: float) -> _Layout:
    k = max(min(width / _REF_WIDTH, height / _REF_HEIGHT), 0.05)
    h_default = default_constants()["H"]
    h_val = _finite(H, h_default)
    if not h_val > 0.0 or h_val > 1e3:
        h_val = h_default
    return _Layout(
        width=width,
        height=height,
        k=k,
        water_row=_WATER_ROW_FRAC * height,
        v_px_per_m=_BAND_FRAC * height / (2.0 * h_val),
        h_px_per_m=_PX_PER_M * k,
        claw_col=0.5 * width,
    )


def _check_size(width: int, height: int) -> tuple[int, int]:
    w, h = int(width), int(height)
    if w < 1 or h < 1:
        raise ValueError(f"frame size must be at least 1x1, got {width}x{height}")
    return w, h


# --------------------------------------------------------------------------
# Scene
# --------------------------------------------------------------------------


def _lerp_colors(c0: Color, c1: Color, s: FloatArray) -> FloatArray:
    a = np.asarray(c0, dtype=np.float32)
    b = np.asarray(c1, dtype=np.float32)
    return a + (b - a) * s[..., None]


@lru_cache(maxsize=8)
def _static_layers(width: int, height: int) -> tuple[Image, Image, float]:
    """Per-size cached layers: sky ``(H, 1, 3)``, water tile ``(H, W + period, 3)``, period px.

    The water texture is periodic in x with period ``_TEXTURE_PERIOD_M``, so a
    frame's water is a column slice of the wider tile (scrolling = slicing).
    Both arrays are read-only.
    """
    lay = _layout(width, height, math.nan)  # H only sets the vertical scale, unused here
    rows = np.arange(height, dtype=np.float32)

    s_sky = np.clip(rows / max(lay.water_row, 1.0), 0.0, 1.0)
    sky = _lerp_colors(_SKY_TOP, _SKY_HORIZON, s_sky)[:, None, :]

    period_px = _TEXTURE_PERIOD_M * lay.h_px_per_m
    n_cols = width + int(math.ceil(period_px)) + 1
    cols = np.arange(n_cols, dtype=np.float64) + 0.5
    depth = np.maximum(rows + 0.5 - lay.water_row, 0.0)
    s_depth = np.clip(depth / max(height - lay.water_row, 1.0), 0.0, 1.0)
    # s_depth is float32 at run time (float32 rows, Python scalars); numpy's stubs widen it to float64
    base = _lerp_colors(_WATER_TOP, _WATER_DEEP, s_depth.astype(np.float32, copy=False))  # (H, 3)
    u = ((cols - lay.claw_col) / lay.h_px_per_m) / _TEXTURE_PERIOD_M  # texture periods
    phase_c = 2.0 * np.pi * 4.0 * u  # 3 mm ripples ...
    phase_r = depth * (0.35 / lay.k)  # ... slanting with depth
    fade = 0.10 * np.exp(-depth / (60.0 * lay.k)) + 0.03
    tex = np.sin(phase_r[:, None] + phase_c[None, :]) * fade[:, None]
    tex += 0.04 * np.sin(2.0 * np.pi * 3.0 * u + 1.0)[None, :]  # 4 mm swell
    water = base[:, None, :] * (1.0 + tex[..., None])

    sky_u8 = np.clip(sky + 0.5, 0.0, 255.0).astype(np.uint8)
    water_u8 = np.clip(water + 0.5, 0.0, 255.0).astype(np.uint8)
    sky_u8.setflags(write=False)
    water_u8.setflags(write=False)
    return sky_u8, water_u8, period_px


def _surface_row(lay: _Layout, claw_row: float, r_claw: float, attached: bool) -> FloatArray:
    """Row of the water surface per column (meniscus when attached, flat otherwise)."""
    cols = np.arange(lay.width, dtype=np.float64) + 0.5
    flat = np.full(lay.width, lay.water_row, dtype=np.float64)
    if not attached:
        return flat.astype(np.float32)
    lift = lay.water_row - claw_row  # pixels, positive = pulled up
    r_px = max(r_claw, 0.0) * lay.h_px_per_m
    d = np.maximum(np.abs(cols - lay.claw_col) - r_px, 0.0)
    shape = (1.0 - np.clip(d / (_MENISCUS_HALF_WIDTH * lay.k), 0.0, 1.0)) ** 2
    return (flat - lift * shape).astype(np.float32)


def _water_scene(lay: _Layout, surface: FloatArray, x_mod: float) -> Image:
    """Sky, scrolled water texture below ``surface`` (row per column), surface line, ticks.

    Only pixels near the surface need per-pixel work: a full-width strip around
    the undisturbed water line plus the meniscus columns' band (disjoint boxes).
    Above them it is plain sky, below them plain (cached) water texture.
    """
    w, h = lay.width, lay.height
    k = lay.k
    sky, tile, period_px = _static_layers(w, h)
    offset = int(math.floor((x_mod * lay.h_px_per_m) % period_px))  # 1 px scroll steps
    offset = min(max(offset, 0), tile.shape[1] - w)
    water = tile[:, offset : offset + w]

    tick_long = 10.0 * k
    pad_up = 2.0 * k + 2.0
    pad_down = tick_long + 1.5 * k + 2.0

    def rows_for(s_lo: float, s_hi: float) -> tuple[int, int]:
        r0 = min(max(int(math.floor(s_lo - pad_up)), 0), h)
        r1 = min(max(int(math.ceil(s_hi + pad_down)), r0), h)
        return r0, r1

    a0, a1 = rows_for(lay.water_row, lay.water_row)
    img = np.empty((h, w, 3), dtype=np.uint8)
    img[:a0] = sky[:a0]
    img[a0:] = water[a0:]

    boxes = [(a0, a1, 0, w)]
    bent = np.flatnonzero(np.abs(surface - lay.water_row) > 1e-4)
    if bent.size:
        c0, c1 = int(bent[0]), int(bent[-1]) + 1
        b0, b1 = rows_for(float(surface[c0:c1].min()), float(surface[c0:c1].max()))
        b0, b1 = min(b0, a0), max(b1, a1)
        boxes += [(b0, a0, c0, c1), (a1, b1, c0, c1)]

    # Per-column quantities (1-D, cheap).
    slope = np.gradient(surface) if w > 1 else np.zeros_like(surface)
    inv_norm = (1.0 / np.sqrt(1.0 + slope * slope)).astype(np.float32)
    cols = np.arange(w, dtype=np.float64) + 0.5
    u = (x_mod + (cols - lay.claw_col) / lay.h_px_per_m) / _TICK_SPACING_M  # tick units
    nearest = np.floor(u + 0.5)
    dist_px = np.abs(u - nearest) * _TICK_SPACING_M * lay.h_px_per_m
    tick_a = (np.clip(1.0 * k + 0.5 - dist_px, 0.0, 1.0) * 0.8).astype(np.float32)
    tick_len = np.where(np.mod(nearest, 3.0) == 0.0, tick_long, 5.0 * k).astype(np.float32)
    surf_c = np.asarray(_SURFACE, dtype=np.float32)
    tick_c = np.asarray(_TICK, dtype=np.float32)

    for r0, r1, c0, c1 in boxes:
        if r0 >= r1 or c0 >= c1:
            continue
        ys = (np.arange(r0, r1, dtype=np.float32) + 0.5)[:, None]
        s_box = surface[None, c0:c1]
        below = ys - s_box  # > 0 under the surface
        sky_b = sky[r0:r1].astype(np.float32)
        # Anti-aliased water coverage of the pixel row [r, r + 1).
        cov = np.clip(below + 0.5, 0.0, 1.0)[..., None]
        f = sky_b + (water[r0:r1, c0:c1].astype(np.float32) - sky_b) * cov
        # Bright surface line, thickness measured normal to the (possibly steep) profile.
        a_line = np.clip(1.0 * k + 0.5 - np.abs(below) * inv_norm[None, c0:c1], 0.0, 1.0) * 0.9
        f += (surf_c - f) * a_line[..., None]
        # Scrolling ticks hanging below the surface every 2 mm, long ones every 6 mm.
        in_tick = (below > 1.5 * k) & (below < tick_len[None, c0:c1] + 1.5 * k)
        a_tick = in_tick * tick_a[None, c0:c1]
        f += (tick_c - f) * a_tick[..., None]
        img[r0:r1, c0:c1] = (f + 0.5).astype(np.uint8)
    return img


def _draw_band(img: Image, lay: _Layout, H: float = math.nan) -> None:
    """The dashed ±H lines (at the layout's vertical scale), labelled where they are apart."""
    h_val = _finite(H, 0.0)
    half_band = lay.v_px_per_m * h_val if h_val > 0.0 else 0.5 * _BAND_FRAC * lay.height  # = H in pixels
    for row in (lay.water_row - half_band, lay.water_row + half_band):
        dashed_hline(img, row, 0.0, float(lay.width), 8.0 * lay.k, 6.0 * lay.k, 1.2 * lay.k, _BAND, 0.85)
    if half_band > 9.0 * lay.k:
        tw, th = text_size("+H", lay.k)  # inside the band, at the right edge: clear of the gauges' labels
        for row, label in (
            (lay.water_row - half_band + 3.0 * lay.k, "+H"),
            (lay.water_row + half_band - th - 3.0 * lay.k, "-H"),
        ):
            draw_text(img, lay.width - tw - 4.0 * lay.k, row, label, lay.k, _BAND, _TEXT_BACK)


def _draw_beetle(img: Image, lay: _Layout, claw_row: float, attached: bool, stroke_phase: float) -> tuple[float, float]:
    """Draw legs, body, head and wing; returns the body centre (col, row)."""
    k = lay.k
    cx = lay.claw_col
    rx, ry = _BODY_RX * k, _BODY_RY * k
    body_cy = claw_row - _LEG_LEN * k - ry
    claw_x, claw_y = cx, claw_row

    # Legs: the pinned mid leg (hip -> knee -> claw) and a raised fore leg.
    hip = (cx - 4.0 * k, body_cy + 0.6 * ry)
    knee = (cx + 14.0 * k, 0.5 * (hip[1] + claw_y))
    thick_line(img, hip[0], hip[1], knee[0], knee[1], 3.0 * k, _LEG)
    thick_line(img, knee[0], knee[1], claw_x, claw_y, 2.5 * k, _LEG)
    thick_line(img, cx + 26 * k, body_cy + 0.6 * ry, cx + 48 * k, body_cy + ry + 10 * k, 2.5 * k, _LEG)
    thick_line(img, cx - 28 * k, body_cy + 0.5 * ry, cx - 50 * k, body_cy + ry + 12 * k, 2.5 * k, _LEG)

    # Body, elytra shine, head, antenna.
    fill_ellipse(img, cx, body_cy, rx, ry, _BODY)
    fill_ellipse(img, cx - 6 * k, body_cy - 0.45 * ry, 0.7 * rx, 0.28 * ry, _ELYTRA_SHINE, 0.6)
    head_x = cx + 0.95 * rx
    fill_ellipse(img, head_x, body_cy + 0.15 * ry, 11.0 * k, 9.0 * k, _HEAD)
    thick_line(img, head_x + 6 * k, body_cy - 0.2 * ry, head_x + 26 * k, body_cy - ry - 10 * k, 1.5 * k, _LEG)

    # Claw point: yellow when pinned in the meniscus, grey when airborne.
    fill_ellipse(img, claw_x, claw_y, 3.0 * k, 3.0 * k, _CLAW_PINNED if attached else _CLAW_FREE)

    # Wing from the body top, pointing backwards, elevation 0.8*sin(phase).
    angle = 0.8 * math.sin(stroke_phase)
    downstroke = math.sin(stroke_phase) >= 0.0
    px, py = cx - 6.0 * k, body_cy - 0.85 * ry
    ex = px - _WING_LEN * k * math.cos(angle)
    ey = py - _WING_LEN * k * math.sin(angle)
    thick_line(img, px, py, ex, ey, 4.0 * k, _WING_DOWN if downstroke else _WING_UP, 0.9)
    return cx, body_cy


def _draw_velocity_arrow(img: Image, lay: _Layout, body_cy: float, ydot: float) -> None:
    k = lay.k
    length = 40.0 * k * math.tanh(ydot / _VEL_SCALE)  # positive = upwards
    if abs(length) < 3.0 * k:
        return
    x = lay.claw_col + _BODY_RX * k + 34.0 * k
    arrow(img, x, body_cy, body_cy - length, 2.0 * k, 7.0 * k, _VEL_ARROW)


def _full_scale(value: Optional[float], default: float) -> float:
    v = _finite(value, default) if value is not None else default
    return v if 0.0 < v < 1e30 else default


def _line_step(k: float) -> float:
    """Rows from one text line to the next (the font's height and a gap, at least 13 k)."""
    return max(13.0 * k, text_size("H", k)[1] + 3.0)


def _draw_gauges(img: Image, lay: _Layout, q: float, p: float, q_full: float, p_full: float) -> None:
    """The q and p bars, full at ``q_full`` and ``p_full``; a tick at q = 1 (lift = weight)."""
    k = lay.k
    bar_w, bar_h, pad, gap = 12.0 * k, 70.0 * k, 8.0 * k, 8.0 * k
    frame = max(1.0, round(k))
    for i, (frac, color) in enumerate(((q / q_full, _GAUGE_Q), (p / p_full, _GAUGE_P))):
        x0 = pad + i * (bar_w + gap)
        y0, y1 = pad, pad + bar_h
        f = min(max(frac, 0.0), 1.0)
        fill_rect(img, x0, y0, x0 + bar_w, y1, _GAUGE_BG, 0.75)
        fill_rect(img, x0, y1 - f * bar_h, x0 + bar_w, y1, color)
        rect_outline(img, x0, y0, x0 + bar_w, y1, frame, _GAUGE_FRAME)
        if i == 0 and q_full >= 1.0:  # q = 1 (lift = weight) reference tick
            yq = y1 - bar_h / q_full
            fill_rect(img, x0 - 3 * k, yq - 0.5 * frame, x0 + bar_w, yq + 0.5 * frame, _GAUGE_FRAME)
        tw, _ = text_size("q", k)
        draw_text(img, x0 + 0.5 * bar_w - 0.5 * tw, y1 + 3.0 * k, "qp"[i], k, _TEXT, _TEXT_BACK)
    # What the bars are, and their full scales: under the bars' letters, in the frame's left
    # margin, where the beetle (centred, its wing pointing back) does not pass as it climbs.
    for j, line in enumerate((f"q=L/mg 0-{q_full:g}", f"p=T/L 0-{p_full:g}")):
        draw_text(img, pad, pad + bar_h + 3.0 * k + (j + 1) * _line_step(k), line, k, _TEXT, _TEXT_BACK)


def _draw_clock(img: Image, lay: _Layout, t: float, stroke_phase: float, y_over_h: float) -> None:
    """The stroke-phase clock in the top-right corner, a bar filling over each 100 ms, and the
    time (ms) and the claw height (y/H) written below them."""
    k = lay.k
    r = 10.0 * k
    cx, cy = lay.width - 8.0 * k - r, 8.0 * k + r
    fill_ellipse(img, cx, cy, r, r, _GAUGE_FRAME)
    fill_ellipse(img, cx, cy, r - 1.5 * k, r - 1.5 * k, _GAUGE_BG)
    # Hand at the stroke phase (0 = right, counter-clockwise), coloured by half-stroke.
    color = _WING_DOWN if math.sin(stroke_phase) >= 0.0 else _WING_UP
    hx = cx + (r - 3.0 * k) * math.cos(stroke_phase)
    hy = cy - (r - 3.0 * k) * math.sin(stroke_phase)
    thick_line(img, cx, cy, hx, hy, 2.0 * k, color)
    # Progress bar below it: fills over each simulated 100 ms.
    frac = (t % 0.1) / 0.1 if t >= 0.0 else 0.0
    bw = 2.0 * r + 16.0 * k
    x0 = lay.width - 8.0 * k - bw
    y0 = cy + r + 5.0 * k
    fill_rect(img, x0, y0, x0 + bw, y0 + 5.0 * k, _GAUGE_BG, 0.75)
    fill_rect(img, x0, y0, x0 + frac * bw, y0 + 5.0 * k, _GAUGE_FRAME)
    lines = (f"t={1e3 * min(max(t, 0.0), 1e6):.1f}ms", f"y={min(max(y_over_h, -1e4), 1e4):.1f}H")
    for j, line in enumerate(lines):
        tw, _ = text_size(line, k)
        draw_text(img, lay.width - 8.0 * k - tw, y0 + 9.0 * k + j * _line_step(k), line, k, _TEXT, _TEXT_BACK)


# --------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------


def blank_frame(width: int, height: int) -> NDArray[np.uint8]:
    """The empty scene (sky, flat undisturbed water, ±H band), ``(height, width, 3)`` uint8."""
    w, h = _check_size(width, height)
    lay = _layout(w, h, math.nan)  # H only sets the vertical scale, unused here
    surface = np.full(w, lay.water_row, dtype=np.float32)
    img = _water_scene(lay, surface, 0.0)
    _draw_band(img, lay)
    return img


def render_side_view(state: RenderState, width: int = 480, height: int = 320) -> NDArray[np.uint8]:
    """Render ``state`` as a ``(height, width, 3)`` uint8 RGB side view.

    Non-finite inputs are tolerated (NaN -> neutral default, ±inf -> clamped).
    When the claw is higher than the frame shows at the band's scale, the vertical
    scale shrinks so that the beetle stays in frame over the fixed water line; below
    the frame it is drawn at the bottom edge with a red arrow pointing off-screen.
    """
    w, h = _check_size(width, height)
    lay = _layout(w, h, state.H)
    lay_h = _BAND_FRAC * h / (2.0 * lay.v_px_per_m)  # the H the layout uses (a fallback for a bad one)
    k = lay.k

    y = _finite(state.y, 0.0)
    ydot = _finite(state.ydot, 0.0)
    x = _finite(state.x, 0.0)
    r_claw = _finite(state.r_claw, default_constants()["r_claw"])
    phase = _finite(state.stroke_phase, 0.0)
    phase = math.fmod(phase, 2.0 * math.pi)  # exact for any finite float
    q = _finite(state.q, 0.0)
    p = _finite(state.p, 0.0)
    t = _finite(state.t, 0.0)
    attached = bool(state.attached)

    # The camera: the water line stays at its row; while the claw is higher than the frame shows
    # at the band's scale, the vertical scale shrinks so the beetle stays in frame (the ±H lines
    # close in on the water line, the readout gives y/H). Below, the claw is clamped at the edge.
    top_row = 4.0 * k + 2.0 * _BODY_RY * k + _LEG_LEN * k
    bottom_row = h - 4.0 * k
    headroom = 0.9 * (lay.water_row - top_row)
    lift_px = y * lay.v_px_per_m
    if headroom > 0.0 and lift_px > headroom:
        lay = dataclasses.replace(lay, v_px_per_m=lay.v_px_per_m * headroom / min(lift_px, 1e300))
        lift_px = headroom
    raw_row = lay.water_row - max(min(lift_px, 1e9), -1e9)
    claw_row = min(max(raw_row, top_row), max(bottom_row, top_row))
    clamped_down = raw_row > bottom_row

    x_mod = math.fmod(x, _TEXTURE_PERIOD_M)  # exact; texture is periodic in x
    surface = _surface_row(lay, claw_row, r_claw, attached)
    img = _water_scene(lay, surface, x_mod)
    _draw_band(img, lay, lay_h)
    _, body_cy = _draw_beetle(img, lay, claw_row, attached, phase)
    _draw_velocity_arrow(img, lay, body_cy, ydot)

    if clamped_down:
        arrow_x = lay.claw_col - _BODY_RX * k - 22.0 * k
        arrow(img, arrow_x, h - 26.0 * k, h - 2.0 * k, 3.0 * k, 10.0 * k, _CLAMP_ARROW)

    _draw_gauges(img, lay, q, p, _full_scale(state.q_max, _GAUGE_Q_FULL), _full_scale(state.p_max, _GAUGE_P_FULL))
    _draw_clock(img, lay, t, phase, y / lay_h)
    return img
