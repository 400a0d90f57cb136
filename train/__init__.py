"""Training and evaluation of policies for ``skimmer/Takeoff-v1`` and ``skimmer/Skim-v1``.

- ``python -m train.train``      SB3 PPO / SAC on the native SB3 VecEnv, configs in ``train/configs/``
  (``--lib sbx``: sbx-rl's JAX implementations, ``skimmer.learners``)
- ``python -m train.evaluate``   batched evaluation of a saved model or a controller, JSON out
- ``python -m train.baselines``  grid search of the best constant action (``runs/baselines.json``)
- ``python -m train.sensitivity`` the same metrics under perturbed starts and parameters
- ``python -m train.plots``      learning curves, trajectories, skim speed profile, a short MP4
- ``python -m train.promote``    copy a run from ``runs/`` into the committed ``results/``

Runs write into ``runs/`` (ignored by git); the committed reference results in ``results/`` are
only read, and change only through ``python -m train.promote``.

Seed ranges (disjoint; env i of a batch reset with seed s is seeded s + i):

=====================  ===========================================================
training envs          ``seed`` … ``seed + n_envs − 1`` (``--seed``, default 0)
EvalCallback           ``EVAL_CALLBACK_SEED`` = 1 000 000 + k (same episodes at every evaluation)
final evaluation       ``EVAL_SEED`` = 2 000 000 + k (``python -m train.evaluate`` default)
constant grid search   ``GRID_SEED`` = 3 000 000 + k
sensitivity            ``SENSITIVITY_SEED`` = 4 000 000 + k
normalization consts.  ``NORMALIZATION_SEED`` = 5 000 000 + k (``train.benchmark.normalization``)
=====================  ===========================================================
"""

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, Callable

from skimmer import nominal as _nominal
from skimmer import task_of as task_of  # re-exported: the train modules import it from here

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"  # committed reference results: read only (python -m train.promote updates them)
RUNS = ROOT / "runs"  # where every run writes (ignored by git)

EVAL_CALLBACK_SEED = 1_000_000
EVAL_SEED = 2_000_000
GRID_SEED = 3_000_000
SENSITIVITY_SEED = 4_000_000
NORMALIZATION_SEED = 5_000_000

ENV_IDS = tuple(_nominal().values())  # the two tasks' own ids, from the core's registry
BODY_LENGTH = 6e-3  # m, G. nymphaeae (the paper: "body length of 6 mm")


def lazy_attributes(module: str, **makers: Callable[[], Any]) -> Callable[[str], Any]:
    """A module ``__getattr__`` that makes the attributes named in ``makers`` on first use: the SB3
    callbacks that configs name (``train.train.ActionBiasInit``, an alias of ``skimmer.sb3.ActionBiasInit``), in modules that import without SB3."""

    def module_getattr(name: str) -> Any:
        if name in makers:
            return makers[name]()
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return module_getattr


def markdown_table(head: Sequence[str], rows: Iterable[Sequence[Any]], right_from: int = 1) -> list[str]:
    """A markdown table's lines: the header, the alignment (the columns from ``right_from`` on
    right-aligned), a line per row (cells as ``str``)."""
    align = ["---"] * right_from + ["---:"] * (len(head) - right_from)
    return [_row(head), "|" + "|".join(align) + "|", *(_row(r) for r in rows)]


def _row(cells: Sequence[Any]) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (files only: no display is needed or opened)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
