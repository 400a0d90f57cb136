"""pytest set-up shared by every test file."""

import os

# gymnasium's env checker renders every declared mode, "human" included: on any machine (a
# desktop too) the tests draw into SDL's dummy video driver instead of opening windows.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
