"""``python -m skimmer.figures``: see :mod:`skimmer.figures`."""

from . import main

raise SystemExit(main())
