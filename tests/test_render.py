"""Tests for the pure-numpy side-view renderer (skimmer.render)."""

from __future__ import annotations

import dataclasses
import math
import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from skimmer.render import RenderState, blank_frame, render_side_view, state_of

H = 259.6e-6
R_CLAW = 57e-6


def make_state(**overrides: Any) -> RenderState:
    base = RenderState(
        y=0.3 * H,
        ydot=0.05,
        x=1.23e-3,
        attached=True,
        H=H,
        r_claw=R_CLAW,
        stroke_phase=1.0,
        q=3.0,
        p=1.2,
        t=0.0123,
    )
    return dataclasses.replace(base, **overrides)


def write_png(path: Path, img: NDArray[np.uint8]) -> None:
    """Minimal RGB8 PNG writer (zlib + struct), for visual inspection of frames."""
    h, w, _ = img.shape
    raw = b"".join(b"\x00" + img[r].tobytes() for r in range(h))

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw, 6))
    path.write_bytes(png + chunk(b"IEND", b""))


def check_frame(img: np.ndarray, width: int = 480, height: int = 320) -> None:
    assert isinstance(img, np.ndarray)
    assert img.shape == (height, width, 3)
    assert img.dtype == np.uint8


def test_shape_and_dtype() -> None:
    check_frame(render_side_view(make_state()))
    check_frame(render_side_view(make_state(), width=200, height=150), 200, 150)
    check_frame(render_side_view(make_state(), width=1, height=1), 1, 1)
    check_frame(blank_frame(480, 320))
    check_frame(blank_frame(64, 48), 64, 48)


def test_invalid_size_raises() -> None:
    with pytest.raises(ValueError):
        render_side_view(make_state(), width=0, height=10)


def test_deterministic() -> None:
    s = make_state()
    a = render_side_view(s)
    b = render_side_view(s)
    assert np.array_equal(a, b)
    render_side_view(make_state(y=-H, stroke_phase=4.0))  # no state carried between calls
    assert np.array_equal(a, render_side_view(s))


def test_attached_up_differs_from_down() -> None:
    up = render_side_view(make_state(y=0.9 * H, attached=True))
    down = render_side_view(make_state(y=-0.9 * H, attached=True))
    assert not np.array_equal(up, down)
    # Pulled-up meniscus: more water above the undisturbed water line next to the claw.
    col = 240 + 15  # inside the meniscus, clear of the leg
    water_row = int(0.55 * 320)

    def water_px(img: NDArray[np.uint8]) -> int:
        c = img[:water_row, col].astype(int)
        return int(((c[:, 0] < 100) & (c[:, 2] > 120)).sum())

    assert water_px(up) > 20
    assert water_px(down) == 0


def test_forward_motion_scrolls_texture() -> None:
    a = render_side_view(make_state(x=0.0))
    b = render_side_view(make_state(x=1.0e-3))
    assert not np.array_equal(a, b)


def test_stroke_phase_changes_wing() -> None:
    down = render_side_view(make_state(stroke_phase=math.pi / 2))
    up = render_side_view(make_state(stroke_phase=3 * math.pi / 2))
    assert not np.array_equal(down, up)


def _beetle_rows(img: NDArray[np.uint8]) -> NDArray[np.intp]:
    """Rows holding the beetle's dark-brown body colour."""
    px = img.astype(int)
    body = (abs(px[..., 0] - 58) < 6) & (abs(px[..., 1] - 40) < 6) & (abs(px[..., 2] - 24) < 6)
    return np.flatnonzero(body.sum(axis=1) > 20)


def test_the_camera_keeps_a_high_beetle_in_frame_over_a_fixed_water_line() -> None:
    low = render_side_view(make_state(y=1.2 * H, ydot=0.5, attached=False))
    for y in (5e-3, 5e-2, 1.0):
        high = render_side_view(make_state(y=y, ydot=0.5, attached=False))
        check_frame(high)
        rows = _beetle_rows(high)
        assert rows.size and rows.min() > 0  # the whole body is in the frame, below its top edge
        # the water line stays at its row (the undisturbed surface, 55 % of the height)
        assert np.array_equal(high[200:], low[200:]) or np.abs(high[200:].astype(int) - low[200:]).mean() < 10
    # the readout differs: the height is written, not hidden by a clamp
    assert not np.array_equal(
        render_side_view(make_state(y=5e-3, attached=False)), render_side_view(make_state(y=5e-2, attached=False))
    )


def test_the_gauges_and_readouts_are_labelled() -> None:
    from skimmer.render.text import _GLYPHS, draw_text

    img = np.zeros((20, 60, 3), dtype=np.uint8)
    draw_text(img, 1, 1, "q=L/mg 0-4", 1.0, (255, 255, 255))
    assert img.any() and set("q=L/mg 0-4t.sHpyT") <= set(_GLYPHS)
    a = render_side_view(make_state(t=0.0123))
    b = render_side_view(make_state(t=0.0456))
    assert not np.array_equal(a[38:54, 380:], b[38:54, 380:])  # "t=12.3ms" vs "t=45.6ms"


@pytest.mark.parametrize(
    "overrides",
    [
        {"y": 1.0},
        {"y": -1.0},
        {"y": 1.0, "attached": False},
        {"y": -1.0, "attached": False},
        {"x": 1e12},
        {"x": -1e300},
        {"x": math.inf, "y": math.nan, "ydot": math.inf},
        {"q": 1e9, "p": -1e9, "t": 1e12, "stroke_phase": 1e20},
        {"H": 0.0},
        {"H": math.nan, "r_claw": math.inf},
        {"r_claw": 0.0, "stroke_phase": -7.0, "t": -1.0},
    ],
)
def test_extreme_inputs_are_finite(overrides: dict[str, Any]) -> None:
    img = render_side_view(make_state(**overrides))
    check_frame(img)
    # uint8 has no NaN; check the picture is not degenerate (sky and water both present).
    assert img.std() > 5.0


def test_speed_smoke() -> None:
    """Not a timing assertion: just render 50 frames of a wingbeat cycle."""
    for i in range(50):
        phase = 2 * math.pi * i / 50
        s = make_state(
            y=H * math.sin(phase),
            ydot=0.2 * math.cos(phase),
            x=i * 1e-4,
            stroke_phase=phase,
            attached=i % 7 != 0,
            t=i / 5000,
        )
        check_frame(render_side_view(s))


def test_png_writer_roundtrip(tmp_path: Path) -> None:
    img = render_side_view(make_state())
    out = tmp_path / "frame.png"
    write_png(out, img)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    # Decode our own (filter-0) IDAT back and compare.
    length = struct.unpack(">I", data[33:37])[0]
    assert data[37:41] == b"IDAT"
    raw = zlib.decompress(data[41 : 41 + length])
    rows = np.frombuffer(raw, dtype=np.uint8).reshape(320, 1 + 480 * 3)
    assert np.array_equal(rows[:, 1:].reshape(320, 480, 3), img)


def test_state_of_an_env_matches_its_render() -> None:
    import gymnasium as gym

    import skimmer  # noqa: F401  (registers the environments)

    env = gym.make("skimmer/Takeoff-v1", render_mode="rgb_array")
    env.reset(seed=3)
    env.step(np.array([0.5, -1.0], dtype=np.float32))
    core: Any = env.unwrapped
    info = dict(core._core.state())
    q, p = core._last_qp
    frame: Any = env.render()
    s = state_of(info, core.constants, q, p, core.config["action"])
    assert np.array_equal(render_side_view(s), frame)
    assert (s.q_max, s.p_max) == (core.config["action"]["q_max"], core.config["action"]["p_max"])
    assert s.H == core.constants["H"] and s.r_claw == core.constants["r_claw"]


def test_gauges_scale_to_the_action_limits() -> None:
    fixed = render_side_view(make_state(q=4.0, p=1.0))
    full = render_side_view(make_state(q=4.0, p=1.0, q_max=4.0, p_max=1.0))
    assert not np.array_equal(fixed, full)
    bars = full[10:75, 8:40].astype(int)  # both bars full: no gauge background left inside them
    assert not ((bars[..., 0] > 240) & (bars[..., 1] > 240) & (bars[..., 2] > 240)).any()
    assert np.array_equal(render_side_view(make_state(q_max=None, p_max=None)), render_side_view(make_state()))


@pytest.mark.parametrize("size", [(240, 160), (480, 320)])
def test_the_beetle_never_passes_under_the_gauges_or_readouts(
    size: tuple[int, int], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 26: climbing, the beetle passed under the gauges' label box. The beetle's pixels (a
    frame with it less one without it) and the overlays' (gauges, labels, clock, readouts: a frame
    with them less one without) are apart at every height, stroke phase and frame size drawn."""
    from skimmer.render import scene

    real_beetle, real_gauges, real_clock = scene._draw_beetle, scene._draw_gauges, scene._draw_clock

    def frame(state: RenderState, beetle: bool, overlays: bool) -> NDArray[np.uint8]:
        with monkeypatch.context() as m:
            if not beetle:
                m.setattr(scene, "_draw_beetle", lambda img, lay, claw_row, *a: (lay.claw_col, claw_row))
            if not overlays:
                m.setattr(scene, "_draw_gauges", lambda *a: None)
                m.setattr(scene, "_draw_clock", lambda *a: None)
            return render_side_view(state, *size)

    assert (scene._draw_beetle, scene._draw_gauges, scene._draw_clock) == (real_beetle, real_gauges, real_clock)
    for y in (-0.9 * H, 0.3 * H, 5.0 * H, 30.0 * H, 130.0 * H, 1.0):
        for phase in (0.0, 0.5 * math.pi, 1.5 * math.pi):
            st = make_state(y=y, stroke_phase=phase, attached=y < 0.5 * H, ydot=0.0)
            bare = frame(st, beetle=False, overlays=False)
            beetle = np.any(frame(st, beetle=True, overlays=False) != bare, axis=-1)
            overlays = np.any(frame(st, beetle=False, overlays=True) != bare, axis=-1)
            assert beetle.any() and overlays.any()
            assert not np.any(beetle & overlays), f"y = {y / H:.1f} H, phase {phase:.2f}: the beetle under an overlay"
