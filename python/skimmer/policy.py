"""Policies by name or path: a controller, a saved SB3 / sbx-rl model, an RLlib checkpoint.

:func:`load` is what ``python -m skimmer.tools.play`` and ``train.evaluate`` resolve ``--policy``
with; every policy is a batch callable ``obs (N, 4) -> actions (N, 2)`` with a ``description``.
The *best* constant action is the benchmark's (a grid search, ``train.baselines``); here
``constant`` needs its action spelled out, ``constant:q,p``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np
from numpy.typing import NDArray

from . import controllers, learners

__all__ = ["ModelPolicy", "BatchPolicy", "load"]

BatchPolicy = Callable[[NDArray[np.float32]], NDArray[np.floating[Any]]]


class ModelPolicy:
    """A saved SB3 or sbx-rl model as a batch policy (deterministic), with its VecNormalize obs stats.

    ``lib``: the library that saved it (``sb3``, ``sbx``); None: the ``lib`` of the
    ``train_meta.json`` beside it, else the zip's policy class (:func:`skimmer.learners.lib_of_model`)."""

    def __init__(self, path: "str | Path", env_id: str, device: str = "cpu", lib: Optional[str] = None) -> None:
        path = Path(path)
        if not path.exists() and path.with_suffix(".zip").exists():
            path = path.with_suffix(".zip")
        self.name = str(path)
        meta = path.parent / "train_meta.json"
        saved: dict[str, Any] = json.loads(meta.read_text()) if meta.exists() else {}
        algo = saved.get("algo")
        self.lib = learners.check_lib(lib or saved.get("lib") or learners.lib_of_model(path) or learners.DEFAULT_LIB)
        algos = learners.algo_classes(self.lib)
        classes = [algos[algo]] if algo in algos else list(algos.values())
        err: Optional[Exception] = None
        self.model: Any = None
        for cls in classes:
            try:
                self.model = cls.load(str(path), device=device)
                break
            except Exception as e:  # wrong algorithm class: try the next
                err = e
        if self.model is None:
            raise ValueError(f"cannot load {path} as any of {[c.__name__ for c in classes]}: {err}")
        self.obs_rms = None
        self.clip_obs = 10.0
        self.epsilon = 1e-8
        for cand in (path.with_name(path.stem + "_vecnormalize.pkl"), path.parent / "vecnormalize.pkl"):
            if cand.exists():
                import pickle

                with open(cand, "rb") as fh:
                    vn = pickle.load(fh)
                if getattr(vn, "norm_obs", False):
                    self.obs_rms, self.clip_obs, self.epsilon = vn.obs_rms, vn.clip_obs, vn.epsilon
                self.vecnormalize = str(cand)
                break
        self.description = f"{type(self.model).__name__} ({self.lib}) model {path}" + (
            f" (obs normalized by {self.vecnormalize})" if self.obs_rms is not None else ""
        )

    def normalize(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        if self.obs_rms is None:
            return obs
        o = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon)
        clipped: NDArray[np.float32] = np.clip(o, -self.clip_obs, self.clip_obs).astype(np.float32)
        return clipped

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.floating[Any]]:
        act, _ = self.model.predict(self.normalize(obs), deterministic=True)
        out: NDArray[np.floating[Any]] = np.asarray(act)
        return out


def _constant(policy: str, env_id: str, env_kwargs: Optional[dict[str, Any]]) -> controllers.Controller:
    try:
        q, p = (float(v) for v in policy.partition(":")[2].split(","))
    except ValueError:
        raise ValueError(f"a constant policy is constant:q,p (e.g. constant:3.4,0), got {policy!r}") from None
    return controllers.make("constant", env_id, env_kwargs=env_kwargs, q=q, p=p)


def load(
    policy: str,
    env_id: str,
    seed: int = 0,
    env_kwargs: Optional[dict[str, Any]] = None,
    lib: Optional[str] = None,
) -> BatchPolicy:
    """The policy ``policy`` for the env ``env_id`` under ``env_kwargs``: a controller name
    (:data:`skimmer.controllers.NAMES` but ``constant``), ``constant:q,p``, the path of a saved
    model (``lib``: its learner library, None: detected, see :class:`ModelPolicy`) or an RLlib
    checkpoint folder (needs ``ray[rllib]``). ``ValueError`` for anything else."""
    if policy.startswith("constant:"):
        return _constant(policy, env_id, env_kwargs)
    if policy == "constant":
        raise ValueError(
            "the constant policy needs its action: constant:q,p (the benchmark's best constant is "
            "train.baselines', through python -m train.evaluate --policy constant)"
        )
    if policy in controllers.NAMES:
        made: BatchPolicy = controllers.make(policy, env_id, seed=seed, env_kwargs=env_kwargs)
        return made
    if Path(policy).is_dir():  # an RLlib checkpoint (python -m train.rllib_train), needs ray[rllib]
        from . import rllib

        if not rllib.is_checkpoint(policy):
            raise ValueError(f"{policy} is a folder but not an RLlib checkpoint (no rllib_checkpoint.json)")
        return rllib.load_policy(policy)
    if Path(policy).exists() or Path(policy + ".zip").exists():
        return ModelPolicy(policy, env_id, lib=lib)
    raise ValueError(
        f"policy must be one of {', '.join(controllers.NAMES)} (constant as constant:q,p), a model path "
        f"or an RLlib checkpoint folder, got {policy!r}"
    )
