"""The command-line flags that ``train.train`` and ``train.rllib_train`` share."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Optional

import yaml

from skimmer.learners import DEFAULT_LIB, LIBS


def add_run_arguments(ap: argparse.ArgumentParser, config: str, out: str) -> None:
    """``--config``, ``--out``, ``--seed`` and ``--timesteps`` (``config``, ``out``: their defaults, for the help)."""
    ap.add_argument("--config", type=Path, default=None, help=f"YAML (default {config})")
    ap.add_argument("--out", type=Path, default=None, help=f"output folder (default {out})")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timesteps", type=int, default=None, help="override n_timesteps")


def add_lib(ap: argparse.ArgumentParser, default: Optional[str] = DEFAULT_LIB, help: Optional[str] = None) -> None:
    """``--lib sb3|sbx``: the learner library (:mod:`skimmer.learners`)."""
    ap.add_argument(
        "--lib",
        choices=LIBS,
        default=default,
        help=help or "learner library: sb3 (stable-baselines3, the reference; default) or sbx (sbx-rl, JAX)",
    )


def add_hp(ap: argparse.ArgumentParser) -> None:
    """``--hp KEY=VALUE …``: config overrides (read with :func:`hp_overrides`)."""
    ap.add_argument("--hp", nargs="*", default=[], metavar="KEY=VALUE", help="override config keys (YAML values)")


def hp_overrides(items: list[str]) -> dict[str, Any]:
    """``--hp``'s ``KEY=VALUE`` items as a dict of YAML values."""
    hp: dict[str, Any] = {}
    for kv in items:
        if "=" not in kv:
            raise ValueError(f"--hp expects KEY=VALUE, got {kv!r}")
        k, v = kv.split("=", 1)
        hp[k] = yaml.safe_load(v)
    return hp
