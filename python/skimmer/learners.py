"""The learner libraries that train and load models: the ``--lib`` of ``train.train``,
``train.evaluate`` and ``train.benchmark``, and what :class:`skimmer.policy.ModelPolicy` loads.

- ``sb3``: stable-baselines3 (torch), the default and the reference implementation: every committed
  model and the benchmark's leaderboard are SB3's;
- ``sbx``: sbx-rl (``pip install "skimmer-gym[sbx]"``), the SB3 team's JAX (flax, optax)
  implementations of PPO, SAC, TD3, TQC, CrossQ with the SB3 API: the same constructor arguments,
  callbacks, VecEnv, VecNormalize, ``save`` / ``load`` and ``predict``, so the same rl-zoo3 YAML
  files train with either.

Threads. SB3 runs torch on ``torch_threads`` (a config key of the ``train.train`` section, default 1).
For sbx the same key decides XLA's: at 1, :func:`xla_single_thread` adds
``--xla_cpu_multi_thread_eigen=false`` to ``XLA_FLAGS`` (before jax makes its CPU client, which reads
them once): XLA's switch that runs its Eigen kernels (dots, convolutions) on the calling thread
instead of splitting them over its intra-op pool, so that a benchmark job pinned to one core
(``taskset -c 0``), or one of ``--jobs`` parallel runs, does not split its updates over threads that
only compete for that core. (XLA sizes its thread pools by the CPUs the process may run on: on
this 2-core machine a jax process has 17 threads, under ``taskset -c 0`` 13.) The recipe often quoted,
``XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"``, has one flag: its
second word is not an XLA flag (jaxlib 0.10.2 ignores any word after a ``--`` flag, and aborts on
``XLA_FLAGS=intra_op_parallelism_threads=1`` alone, which it takes for the name of a flags file), so it
is left out. A ``--xla_cpu_multi_thread_eigen`` the user already set in ``XLA_FLAGS`` is kept.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import json
import os
import sys
import warnings
import zipfile
from pathlib import Path
from typing import Any, Optional

__all__ = [
    "LIBS",
    "DEFAULT_LIB",
    "ALGOS",
    "XLA_ONE_THREAD",
    "LibraryMissing",
    "check_lib",
    "unavailable",
    "algo_classes",
    "xla_single_thread",
    "lib_of_model",
    "lib_versions",
]

LIBS = ("sb3", "sbx")
DEFAULT_LIB = "sb3"
# what each library offers train.train (sb3-contrib's recurrent_ppo: train.benchmark.run.register_recurrent)
ALGOS: dict[str, tuple[str, ...]] = {
    "sb3": ("ppo", "sac", "td3", "a2c"),
    "sbx": ("ppo", "sac", "td3", "tqc", "crossq"),
}
XLA_ONE_THREAD = ("--xla_cpu_multi_thread_eigen=false",)
# the distributions whose versions a run of each library records (importlib.metadata: nothing is imported)
_DISTRIBUTIONS = {
    "sb3": ("stable-baselines3",),
    "sbx": ("sbx-rl", "stable-baselines3", "jax", "jaxlib", "flax", "optax"),
}


class LibraryMissing(ImportError):
    """The learner library asked for (``--lib sbx``) is not installed."""


def check_lib(lib: str) -> str:
    """``lib`` if it is one of :data:`LIBS` (``ValueError`` otherwise)."""
    if lib not in LIBS:
        raise ValueError(f"unknown learner library {lib!r}; known: {', '.join(LIBS)}")
    return lib


_MISSING_SBX = (
    '--lib sbx needs sbx-rl, which is not installed here ({why}): pip install "skimmer-gym[sbx]" '
    "(in a checkout, `make build` installs every extra of uv.lock into .venv)"
)


def unavailable(lib: str) -> Optional[str]:
    """Why ``lib`` cannot be used here (its package is not found), or None; imports nothing."""
    if check_lib(lib) != "sbx":
        return None
    try:
        found = importlib.util.find_spec("sbx") is not None
    except (ImportError, ValueError) as e:  # sys.modules["sbx"] is None, or a broken module
        return _MISSING_SBX.format(why=e)
    return None if found else _MISSING_SBX.format(why="no module named 'sbx'")


def _import_sbx() -> Any:
    try:
        return importlib.import_module("sbx")
    except ImportError as e:
        raise LibraryMissing(_MISSING_SBX.format(why=e)) from e


def algo_classes(lib: str = DEFAULT_LIB) -> dict[str, Any]:
    """``{"ppo": PPO, …}`` of ``lib`` (imported on call; :class:`LibraryMissing` when it is not installed)."""
    check_lib(lib)
    if lib == "sbx":
        sbx = _import_sbx()
        return {name: getattr(sbx, cls) for name, cls in zip(ALGOS["sbx"], ("PPO", "SAC", "TD3", "TQC", "CrossQ"))}
    from stable_baselines3 import A2C, PPO, SAC, TD3

    return {"ppo": PPO, "sac": SAC, "td3": TD3, "a2c": A2C}


def _backend_started() -> bool:
    """Whether jax has made its backends already (then XLA_FLAGS are read and a change comes too late)."""
    bridge = sys.modules.get("jax._src.xla_bridge")
    return bool(getattr(bridge, "_backends", None))


def xla_single_thread() -> str:
    """Puts :data:`XLA_ONE_THREAD` into ``XLA_FLAGS`` (a flag already there is kept as it is) and
    returns the value; warns when jax's backend already exists (it read its flags when it was made)."""
    flags = os.environ.get("XLA_FLAGS", "").split()
    names = {f.split("=", 1)[0] for f in flags}
    added = [f for f in XLA_ONE_THREAD if f.split("=", 1)[0] not in names]
    if added:
        if _backend_started():
            warnings.warn(
                "jax's CPU backend was made before XLA_FLAGS asked for one thread: XLA keeps its threads",
                RuntimeWarning,
                stacklevel=2,
            )
        os.environ["XLA_FLAGS"] = " ".join(flags + added)
    return os.environ["XLA_FLAGS"]


def lib_of_model(path: "str | Path") -> Optional[str]:
    """The library that saved the SB3-format ``.zip`` at ``path``: ``sbx`` when its policy class is
    sbx's, ``sb3`` for any other; None when it is not such a file."""
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None
    policy = data.get("policy_class") if isinstance(data, dict) else None
    module = str(policy.get("__module__", "")) if isinstance(policy, dict) else ""
    return "sbx" if module.split(".", 1)[0] == "sbx" else "sb3"


def lib_versions(lib: str) -> dict[str, Optional[str]]:
    """``{distribution: version or None}`` of what ``lib`` runs on (from the installed metadata)."""
    out: dict[str, Optional[str]] = {}
    for dist in _DISTRIBUTIONS[check_lib(lib)]:
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = None
    return out
