"""The hyperparameters of a training run: rl-zoo3's YAML configs (``train/configs/<task>_<algo>.yml``,
the env id's section plus the ``train.train`` section), and their values as SB3 / sbx-rl take them
(linear schedules, ``policy_kwargs``, VecNormalize settings, callbacks by dotted name)."""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any, Callable, Optional

import yaml

from skimmer.learners import DEFAULT_LIB
from train import task_of

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
# rl-zoo3's callback name for the initial mean action; the class lives in the package, so the
# configs train with only the wheel installed. Older configs name it train.train.ActionBiasInit.
ACTION_BIAS_INIT = "skimmer.sb3.ActionBiasInit"
ACTION_BIAS_INIT_NAMES = (ACTION_BIAS_INIT, "train.train.ActionBiasInit")


def default_config_path(env_id: str, algo: str) -> Path:
    return CONFIG_DIR / f"{task_of(env_id)}_{algo}.yml"


# The section of a config file that only train.train reads (rl-zoo3 reads the env id's section).
TRAIN_SECTION = "train.train"
TRAIN_KEYS = ("eval_freq", "n_eval_episodes", "checkpoint_freq", "threads", "torch_threads")
# train.train's defaults for them (rl-zoo3's are its command-line defaults)
TRAIN_DEFAULTS: dict[str, Any] = {
    "eval_freq": 20_000,
    "n_eval_episodes": 200,
    "checkpoint_freq": 100_000,
    "threads": None,
    "torch_threads": 1,
}


def load_config(path: Path, env_id: str) -> dict[str, Any]:
    """The hyperparameters for ``env_id`` in an rl-zoo3 YAML file: its section, plus the
    ``train.train`` section's keys (:data:`TRAIN_KEYS`), in one flat dict."""
    if not Path(path).is_file():
        others = ", ".join(sorted(p.name for p in CONFIG_DIR.glob("*.yml"))) if CONFIG_DIR.is_dir() else "none"
        raise FileNotFoundError(
            f"no hyperparameter file {path} for {env_id!r}: write one (an rl-zoo3 YAML with a section "
            f"{env_id!r}; train/configs/ has {others}) or pass --config"
        )
    data = yaml.safe_load(Path(path).read_text())
    if env_id not in data:
        raise ValueError(f"{path} has no section {env_id!r} (has: {', '.join(data)})")
    hp = dict(data[env_id])
    extras = dict(data.get(TRAIN_SECTION) or {})
    unknown = sorted(set(extras) - set(TRAIN_KEYS))
    if unknown:
        raise ValueError(
            f"{path}, section {TRAIN_SECTION!r}: unknown key(s) {unknown} (known: {', '.join(TRAIN_KEYS)})"
        )
    hp.update(extras)
    return hp


def split_config(hp: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(rl-zoo3 section, train.train section)`` of a flat config (the inverse of :func:`load_config`)."""
    return ({k: v for k, v in hp.items() if k not in TRAIN_KEYS}, {k: v for k, v in hp.items() if k in TRAIN_KEYS})


def linear_schedule(initial: float) -> Callable[[float], float]:
    def f(progress_remaining: float) -> float:
        return progress_remaining * initial

    return f


def parse_value(v: Any) -> Any:
    if isinstance(v, str) and v.startswith("lin_"):
        return linear_schedule(float(v[4:]))
    return v


def policy_kwargs(v: Any, lib: str = DEFAULT_LIB) -> dict[str, Any]:
    """A config's ``policy_kwargs`` (a dict, or rl-zoo3's ``dict(...)`` string, ``nn`` = ``torch.nn``
    for sb3, ``flax.linen`` for sbx)."""
    if v is None:
        return {}
    if isinstance(v, str):
        nn = importlib.import_module("flax.linen" if lib == "sbx" else "torch.nn")
        return dict(eval(v, {"__builtins__": {}}, {"dict": dict, "nn": nn, "list": list}))  # rl-zoo3 convention
    return dict(v)


def normalize_kwargs(v: Any) -> Optional[dict[str, Any]]:
    if v in (None, False):
        return None
    if v is True:
        return {}
    if isinstance(v, str):
        return dict(eval(v, {"__builtins__": {}}, {"dict": dict}))
    return dict(v)


def callback_entries(v: Any) -> list[tuple[str, dict[str, Any]]]:
    """rl-zoo3's ``callback`` value as ``[(dotted name, kwargs), …]``."""
    if v is None:
        return []
    out: list[tuple[str, dict[str, Any]]] = []
    for item in v if isinstance(v, list) else [v]:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            name, kw = next(iter(item.items()))
            out.append((str(name), dict(kw or {})))
        else:
            raise ValueError(f"callback entries are 'module.Class' or {{'module.Class': {{kwargs}}}}, got {item!r}")
    return out


def object_by_name(name: str) -> Any:
    """``module.attr`` (rl-zoo3's ``get_class_by_name``)."""
    module, _, attr = name.rpartition(".")
    if not module:
        raise ValueError(f"callback {name!r} is not a dotted name (module.Class)")
    return getattr(importlib.import_module(module), attr)


def with_action_bias(callbacks: Any, bias: Any) -> list[Any]:
    """The ``callback`` entries with :class:`ActionBiasInit`'s bias set to ``bias`` (added if absent)."""
    entries = [(n, kw) for n, kw in callback_entries(callbacks) if n not in ACTION_BIAS_INIT_NAMES]
    return [{name: kw} for name, kw in [(ACTION_BIAS_INIT, {"bias": list(bias)}), *entries]]
