"""Pure-numpy side-view renderer for the skimmer environment.

Draws the water-lily beetle skimming on the water surface, seen from the side,
into an ``(height, width, 3)`` ``uint8`` RGB array (gymnasium ``rgb_array``).

The vertical axis is exaggerated: the band ``[-H, +H]`` (``H`` = maximum
meniscus height before it breaks, from the env's constants) spans 40 % of the
image height around the undisturbed water line. The camera follows the beetle:
horizontally the beetle stays centred while the water texture scrolls with
``x`` (at true-ish scale: the 6 mm body is 90 px wide at 480x320); vertically
the water line stays at its row, and once the claw climbs above what the frame
shows at the band's scale the vertical scale shrinks so that the beetle stays
in frame (the ±H lines close in on the water line). Labels (a built-in bitmap
font, :mod:`.text`): the gauges (``q = L/mg`` and ``p = T/L`` with their full
scales, the env's action limits), ``+H``/``-H`` on the band, and under the
stroke-phase clock the time (ms) and the claw height (y/H). Everything is vectorised
numpy; drawing primitives work on the bounding box of the shape only. The
output depends only on the state and the image size (deterministic, no global
state).

Fixed pixel sizes (body 90x30 px, gauges, ...) are those of a 480x320 frame and
are scaled by ``min(width / 480, height / 320)`` for other frame sizes.

- :mod:`.state`: :class:`RenderState` and :func:`state_of` (from an env's state and constants);
- :mod:`.draw`: the anti-aliased drawing primitives; :mod:`.text`: the labels' bitmap font;
- :mod:`.scene`: the scene and the frame functions :func:`render_side_view`, :func:`blank_frame`;
- :mod:`.window`: :class:`Window`, the pygame window of ``render_mode="human"`` (optional extra
  ``skimmer-gym[human]``; pygame is imported when a window first opens).
"""

from __future__ import annotations

from .scene import blank_frame, render_side_view
from .state import RenderState, state_of
from .window import Window

__all__ = ["RenderState", "state_of", "render_side_view", "blank_frame", "Window"]
