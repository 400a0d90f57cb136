"""The window of ``render_mode="human"``: the side-view frames shown live with pygame.

pygame is an optional extra (``pip install "skimmer-gym[human]"``), imported when a window first
opens, as in gymnasium's classic-control envs. A :class:`Window` opens on its first
:meth:`Window.show`, shows each frame (the same ``(H, W, 3)`` uint8 array as ``rgb_array``) and
waits so that frames come at ``fps``; :meth:`Window.close` closes it. Closing the window by hand
(or Esc) sets :attr:`Window.quit_requested`; later frames are then dropped (no window, no wait).
Key presses are kept (the last :data:`MAX_EVENTS`) for :meth:`Window.pop_events`
(``python -m skimmer.tools.play --policy keyboard``). Headless (tests, CI): ``SDL_VIDEODRIVER=dummy``.
"""

from __future__ import annotations

import os
from typing import Any, Optional

import numpy as np
from gymnasium.error import DependencyNotInstalled
from numpy.typing import NDArray

__all__ = ["Window", "import_pygame", "MAX_EVENTS"]

MAX_EVENTS = 256  # key events kept until popped


def import_pygame() -> Any:
    """The pygame module (``DependencyNotInstalled`` naming the extra when it is missing)."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as e:
        raise DependencyNotInstalled('pygame is not installed, run `pip install "skimmer-gym[human]"`') from e
    return pygame


class Window:
    """A pygame window showing RGB frames at a given rate (see the module doc)."""

    def __init__(self, title: str = "skimmer") -> None:
        self.title = title
        self.quit_requested = False
        self._screen: Any = None
        self._clock: Any = None
        self._events: list[Any] = []

    @property
    def is_open(self) -> bool:
        return self._screen is not None

    def show(self, frame: NDArray[np.uint8], fps: float) -> None:
        """Shows ``frame`` (``(H, W, 3)`` uint8), then waits so that frames come at ``fps``
        (no wait for ``fps <= 0``). Opens the window (frame-sized) if needed."""
        if self.quit_requested:
            return
        pg = import_pygame()
        h, w = int(frame.shape[0]), int(frame.shape[1])
        if self._screen is None or self._screen.get_size() != (w, h):
            pg.display.init()
            self._screen = pg.display.set_mode((w, h))
            pg.display.set_caption(self.title)
            self._clock = pg.time.Clock()
        pg.surfarray.blit_array(self._screen, np.ascontiguousarray(frame.swapaxes(0, 1)))
        for ev in pg.event.get():
            if ev.type == pg.QUIT or (ev.type == pg.KEYDOWN and ev.key == pg.K_ESCAPE):
                self.quit_requested = True
            elif ev.type in (pg.KEYDOWN, pg.KEYUP):
                self._events.append(ev)
        del self._events[:-MAX_EVENTS]
        if self.quit_requested:
            self.close()
            return
        pg.display.flip()
        if fps > 0:
            self._clock.tick(fps)

    def set_caption(self, text: str) -> None:
        """The window's title (kept for the next window if none is open)."""
        self.title = text
        if self._screen is not None:
            import_pygame().display.set_caption(text)

    def pop_events(self) -> list[Any]:
        """The key events (``KEYDOWN`` / ``KEYUP``) since the last call."""
        out, self._events = self._events, []
        return out

    def screen_pixels(self) -> Optional[NDArray[np.uint8]]:
        """What the window shows now, as an ``(H, W, 3)`` uint8 array (``None`` if closed)."""
        if self._screen is None:
            return None
        pg = import_pygame()
        return np.ascontiguousarray(pg.surfarray.array3d(self._screen).swapaxes(0, 1), dtype=np.uint8)

    def close(self) -> None:
        """Closes the window (nothing if none is open; may be called again)."""
        if self._screen is not None:
            pg = import_pygame()
            pg.display.quit()
            pg.quit()
        self._screen = None
        self._clock = None

    def __getstate__(self) -> dict[str, Any]:
        # pickling / deepcopy of an env: the copy gets a window of its own, not open yet
        return {"title": self.title, "quit_requested": False, "_screen": None, "_clock": None, "_events": []}
