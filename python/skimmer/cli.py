"""What the ``python -m`` commands share (``skimmer.tools.play``, ``skimmer.tools.planner``, ``train.*``): the
``--env-kwargs`` flag, and calling the function a command wraps with its parsed options."""

from __future__ import annotations

import argparse
import inspect
import json
from typing import Any, Callable, TypeVar

__all__ = ["add_env_kwargs", "call"]

T = TypeVar("T")


def add_env_kwargs(ap: argparse.ArgumentParser) -> None:
    """``--env-kwargs``: config overrides of the env, as JSON."""
    ap.add_argument("--env-kwargs", type=json.loads, default={}, help="config overrides, JSON, e.g. '{\"n_legs\": 2}'")


def call(func: Callable[..., T], args: argparse.Namespace, **given: Any) -> T:
    """``func`` called with every parsed option that is named as one of its parameters (the flag
    ``--max-steps`` is ``max_steps``), and ``given``, which wins: the options the command names
    otherwise (``--env`` is ``env_id``) or converts (``--quiet``)."""
    params = inspect.signature(func).parameters
    return func(**{**{k: v for k, v in vars(args).items() if k in params}, **given})
