"""The paper's Figs 6–7 and S2 from skimmer, and the README reproduction table.

    python -m skimmer.figures <name>|all [--out DIR] [--quick] [--threads N]

``name`` is one of ``drag``, ``lift_thrust``, ``takeoff_maps``, ``bifurcation``, ``phase``,
``lyapunov``, ``delay`` (each writes ``DIR/<name>.png`` and ``DIR/<name>.json``, the numbers
drawn) or ``table`` (``DIR/table.md`` and ``DIR/table.json``). ``all`` does every one, computing
each shared analysis once. ``DIR`` defaults to ``runs/figures``. ``--quick`` uses coarse grids
(seconds; for tests). The numbers come from :mod:`skimmer.analysis`; a figure and the table read
the same calls.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Optional

from .. import analysis as an
from ._common import REGIME_COLOURS, Context, jsonable
from .fig6 import fig_drag, fig_lift_thrust, fig_takeoff_maps
from .fig7 import fig_bifurcation, fig_delay, fig_lyapunov, fig_phase

FIGURES: tuple[str, ...] = ("drag", "lift_thrust", "takeoff_maps", "bifurcation", "phase", "lyapunov", "delay")
NAMES: tuple[str, ...] = FIGURES + ("table",)
DEFAULT_OUT = Path("runs") / "figures"
"""Where ``python -m skimmer.figures`` writes without ``--out`` (``runs/`` is not committed; the
reference copies are in ``results/figures``)."""

__all__ = [
    "DEFAULT_OUT",
    "FIGURES",
    "NAMES",
    "REGIME_COLOURS",
    "RUNNERS",
    "Context",
    "fig_bifurcation",
    "fig_delay",
    "fig_drag",
    "fig_lift_thrust",
    "fig_lyapunov",
    "fig_phase",
    "fig_takeoff_maps",
    "jsonable",
    "main",
    "write_table",
]


def write_table(ctx: Context, out: Path) -> None:
    """The reproduction table: ``out/table.md`` (markdown) and ``out/table.json`` (its rows)."""
    inputs = an.compute_table_inputs(ctx.quick, ctx.threads, have=ctx.cache)
    ctx.cache.update(inputs)
    rows = an.reproduction_table(results=inputs)
    out.mkdir(parents=True, exist_ok=True)
    head = "<!-- python -m skimmer.figures table" + (" --quick" if ctx.quick else "") + " -->\n"
    (out / "table.md").write_text(head + an.table_markdown(rows))
    (out / "table.json").write_text(
        json.dumps(jsonable({"quick": ctx.quick, "rows": rows}), indent=1, ensure_ascii=False) + "\n"
    )


RUNNERS: dict[str, Callable[[Context, Path], None]] = {
    "drag": fig_drag,
    "lift_thrust": fig_lift_thrust,
    "takeoff_maps": fig_takeoff_maps,
    "bifurcation": fig_bifurcation,
    "phase": fig_phase,
    "lyapunov": fig_lyapunov,
    "delay": fig_delay,
    "table": write_table,
}


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m skimmer.figures", description=__doc__.split("\n\n")[0] if __doc__ else None
    )
    ap.add_argument("name", choices=NAMES + ("all",))
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    ap.add_argument("--quick", action="store_true", help="coarse grids (for tests)")
    ap.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")
    a = ap.parse_args(argv)
    ctx = Context(a.quick, a.threads)
    for name in NAMES if a.name == "all" else (a.name,):
        t0 = time.perf_counter()
        RUNNERS[name](ctx, a.out)
        print(f"{name}: {time.perf_counter() - t0:.1f} s -> {a.out}", file=sys.stderr)
    return 0
