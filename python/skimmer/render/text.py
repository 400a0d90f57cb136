"""A 5×9 bitmap font for the renderer's labels (pure numpy, no font files): the characters of
the gauges' and the readouts' labels only. Capitals and digits fill rows 0–6, descenders reach
rows 7–8."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from .draw import Color, Image

__all__ = ["draw_text", "text_size"]

_ROWS = 9

_GLYPHS: dict[str, tuple[str, ...]] = {
    "0": ("01110", "10001", "10011", "10101", "11001", "10001", "01110"),
    "1": ("00100", "01100", "00100", "00100", "00100", "00100", "01110"),
    "2": ("01110", "10001", "00001", "00010", "00100", "01000", "11111"),
    "3": ("11110", "00001", "00001", "01110", "00001", "00001", "11110"),
    "4": ("00010", "00110", "01010", "10010", "11111", "00010", "00010"),
    "5": ("11111", "10000", "11110", "00001", "00001", "10001", "01110"),
    "6": ("00110", "01000", "10000", "11110", "10001", "10001", "01110"),
    "7": ("11111", "00001", "00010", "00100", "01000", "01000", "01000"),
    "8": ("01110", "10001", "10001", "01110", "10001", "10001", "01110"),
    "9": ("01110", "10001", "10001", "01111", "00001", "00010", "01100"),
    ".": ("00000", "00000", "00000", "00000", "00000", "01100", "01100"),
    "-": ("00000", "00000", "00000", "11111", "00000", "00000", "00000"),
    "+": ("00000", "00100", "00100", "11111", "00100", "00100", "00000"),
    "=": ("00000", "00000", "11111", "00000", "11111", "00000", "00000"),
    "/": ("00001", "00001", "00010", "00100", "01000", "10000", "10000"),
    " ": ("00000",) * 7,
    "q": ("00000", "00000", "01111", "10001", "10001", "10001", "01111", "00001", "00001"),
    "p": ("00000", "00000", "11110", "10001", "10001", "10001", "11110", "10000", "10000"),
    "y": ("00000", "00000", "10001", "10001", "10001", "10001", "01111", "00001", "01110"),
    "t": ("01000", "01000", "11100", "01000", "01000", "01001", "00110"),
    "m": ("00000", "00000", "11010", "10101", "10101", "10101", "10101"),
    "s": ("00000", "00000", "01111", "10000", "01110", "00001", "11110"),
    "g": ("00000", "00000", "01111", "10001", "10001", "10001", "01111", "00001", "01110"),
    "x": ("00000", "00000", "10001", "01010", "00100", "01010", "10001"),
    "H": ("10001", "10001", "10001", "11111", "10001", "10001", "10001"),
    "L": ("10000", "10000", "10000", "10000", "10000", "10000", "11111"),
    "T": ("11111", "00100", "00100", "00100", "00100", "00100", "00100"),
}


@lru_cache(maxsize=256)
def _mask(text: str) -> NDArray[np.bool_]:
    """The 9-row bitmap of ``text`` (1 blank column between characters); unknown characters are
    drawn as blanks."""
    cols = []
    for ch in text:
        g = _GLYPHS.get(ch, _GLYPHS[" "])
        g = g + ("00000",) * (_ROWS - len(g))
        cols.append(np.array([[c == "1" for c in row] for row in g], dtype=bool))
        cols.append(np.zeros((_ROWS, 1), dtype=bool))
    m = np.concatenate(cols, axis=1) if cols else np.zeros((_ROWS, 0), dtype=bool)
    m.setflags(write=False)
    return m


def _scale(k: float) -> int:
    return max(1, int(round(k)))


def text_size(text: str, k: float = 1.0) -> tuple[int, int]:
    """(width, height) in pixels of ``text`` drawn at scale ``k``."""
    s = _scale(k)
    return _mask(text).shape[1] * s, _ROWS * s


def draw_text(img: Image, x: float, y: float, text: str, k: float, color: Color, back: Color | None = None) -> None:
    """``text`` with its top-left corner at (``x``, ``y``), pixels ``round(k)`` wide; on a
    ``back`` box when given. Clipped at the image edges."""
    s = _scale(k)
    m = np.kron(_mask(text), np.ones((s, s), dtype=bool))
    x0, y0 = int(round(x)), int(round(y))
    if back is not None:
        b0, b1 = max(y0 - s, 0), min(y0 + m.shape[0] + s, img.shape[0])
        a0, a1 = max(x0 - s, 0), min(x0 + m.shape[1] + s, img.shape[1])
        if b0 < b1 and a0 < a1:
            img[b0:b1, a0:a1] = (0.3 * img[b0:b1, a0:a1] + 0.7 * np.asarray(back, dtype=np.float32)).astype(np.uint8)
    r0, c0 = max(y0, 0), max(x0, 0)
    r1, c1 = min(y0 + m.shape[0], img.shape[0]), min(x0 + m.shape[1], img.shape[1])
    if r0 >= r1 or c0 >= c1:
        return
    sub = m[r0 - y0 : r1 - y0, c0 - x0 : c1 - x0]
    img[r0:r1, c0:c1][sub] = np.asarray(color, dtype=np.uint8)
