"""One benchmark run (training + held-out evaluation) and the reference policies, for ``train.benchmark``.

A *training run* trains one algorithm on one level with one seed through :func:`train.train.train`
(hyperparameters from the suite: the task's config file plus the suite's overrides, the same on
every level of a task), then evaluates its ``final_model.zip`` (the score) and its
``best_model.zip`` (the EvalCallback's pick, reported beside it) with
:func:`train.evaluate.evaluate` (``episodes`` held-out episodes seeded ``train.EVAL_SEED + k``). A *reference* is a policy that is
not trained: ``random``, ``constant`` (the nominal task's best constant, ``results/baselines.json``,
applied to each of its levels), ``feedback`` and ``planner`` (:mod:`skimmer.tools.planner`, on the first
``episodes`` of the same held-out seeds). Each returns one JSON-ready record.

A training run's learner library (``spec["lib"]``: ``sb3``, the default, or ``sbx``;
:mod:`skimmer.learners`) is named in its record (``lib``, and its versions), and is part of what decides
whether a record is still current (``train.benchmark.stale_reason``).
"""

from __future__ import annotations

import functools
import inspect
import json
import os
import platform
import re
import shutil
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np
import yaml

import skimmer
from train import EVAL_SEED, ROOT, lazy_attributes
from train.provenance import commit, level_fingerprint, run_seeds
from train.train import DEFAULT_N_ENVS

__all__ = [
    "SCHEMA",
    "slug",
    "run_id",
    "resolve_hyperparameters",
    "train_run",
    "versions",
    "machine",
    "register_recurrent",
]

SCHEMA = "skimmer-benchmark/1"
EVAL_KEYS_DROPPED = ("per_episode",)


def slug(env_id: str) -> str:
    """``skimmer/Takeoff-Noisy-v1`` → ``takeoff-noisy``."""
    name = env_id.split("/", 1)[-1]
    return re.sub(r"-v[0-9]+$", "", name).lower()


def run_id(algo: str, env_id: str, seed: int) -> str:
    return f"{algo}__{slug(env_id)}__s{seed}"


def versions(lib: str = "sb3") -> dict[str, Optional[str]]:
    """The versions that matter for a run (None: not installed); an sbx run's add sbx-rl's, jax's,
    jaxlib's, flax's and optax's (read from the installed metadata, nothing imported)."""
    out: dict[str, Optional[str]] = {
        "python": platform.python_version(),
        "skimmer": skimmer.__version__,
        "numpy": np.__version__,
    }
    for mod in ("gymnasium", "torch", "stable_baselines3", "sb3_contrib"):
        try:
            out[mod] = str(__import__(mod).__version__)
        except ImportError:  # pragma: no cover - optional
            out[mod] = None
    if lib != "sb3":
        from skimmer.learners import lib_versions

        out.update({k.replace("-", "_"): v for k, v in lib_versions(lib).items() if k != "stable-baselines3"})
    return out


def machine() -> dict[str, Any]:
    try:
        load: Optional[list[float]] = [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover
        load = None
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "loadavg": load,
    }


def register_recurrent() -> None:
    """Adds sb3-contrib's ``RecurrentPPO`` to :func:`train.train.algo_classes` as ``recurrent_ppo``
    (in this process; train.train knows PPO, SAC, TD3, A2C)."""
    import train.train as tt

    if "recurrent_ppo" in tt.algo_classes():
        return
    base = tt.algo_classes

    def with_recurrent(lib: str = "sb3") -> dict[str, Any]:
        if lib != "sb3":  # sb3-contrib builds on SB3's torch classes only
            return base(lib)
        from sb3_contrib import RecurrentPPO

        return {**base(lib), "recurrent_ppo": RecurrentPPO}

    tt.algo_classes = with_recurrent


@functools.lru_cache(maxsize=None)
def _noise_class() -> type:
    from stable_baselines3.common.callbacks import BaseCallback

    class GaussianActionNoise(BaseCallback):  # type: ignore[misc, unused-ignore]
        """Gaussian exploration noise of standard deviation ``sigma`` (action units) for TD3 / DDPG,
        as an rl-zoo3 ``callback`` entry (rl-zoo3's ``noise_type: normal`` is read by its command
        line, not by the algorithm): ``- train.benchmark.run.GaussianActionNoise: {sigma: 0.1}``."""

        def __init__(self, sigma: float = 0.1, verbose: int = 0) -> None:
            super().__init__(verbose)
            self.sigma = float(sigma)

        def _on_training_start(self) -> None:
            from stable_baselines3.common.noise import NormalActionNoise, VectorizedActionNoise

            dim = int(np.prod(self.model.action_space.shape or (1,)))
            noise = NormalActionNoise(np.zeros(dim), self.sigma * np.ones(dim))
            n = int(self.model.n_envs)
            self.model.action_noise = VectorizedActionNoise(noise, n) if n > 1 else noise

        def _on_step(self) -> bool:
            return True

    GaussianActionNoise.__qualname__ = "GaussianActionNoise"
    return GaussianActionNoise


__getattr__ = lazy_attributes(__name__, GaussianActionNoise=_noise_class)


def _merge(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    return {**a, **b}


def eval_seed(spec: dict[str, Any]) -> int:
    """The first seed of a job's scored episodes: the suite's ``eval_seed``, by default the held-out
    test block ``train.EVAL_SEED`` (a tuning suite scores on a block of its own)."""
    return int(spec.get("eval_seed", EVAL_SEED))


def resolve_hyperparameters(entry: dict[str, Any], env_id: str, budget: dict[str, Any]) -> dict[str, Any]:
    """The flat hyperparameters of an algorithm entry of a suite for ``env_id``: the task's config
    file (``config``, ``{task}`` replaced; its section is the nominal task's), then the entry's
    ``hyperparameters`` (keys ``takeoff:`` / ``skim:`` apply to that task only), then the budget
    (``n_timesteps``: the entry's ``budget``, else the suite's, per task)."""
    from train.hyperparameters import load_config

    task = skimmer.task_of(env_id)
    hp: dict[str, Any] = {}
    if entry.get("config"):
        hp = load_config(ROOT / str(entry["config"]).format(task=task), skimmer.nominal()[task])
    extra = dict(entry.get("hyperparameters") or {})
    common = {k: v for k, v in extra.items() if k not in skimmer.nominal()}
    hp = _merge(_merge(hp, common), dict(extra.get(task) or {}))
    steps = dict(entry.get("budget") or {}).get(task, budget.get(task))
    if steps is not None:
        hp["n_timesteps"] = int(float(steps))
    if "n_timesteps" not in hp:
        raise ValueError(f"no budget (n_timesteps) for {entry.get('algo')} on {env_id}")
    return hp


def _train_keyword_args(fn: Any, kw: dict[str, Any]) -> dict[str, Any]:
    """The keyword arguments ``fn`` takes (train.train's API may grow or shrink)."""
    params = inspect.signature(fn).parameters
    if any(p.kind == p.VAR_KEYWORD for p in params.values()):
        return kw
    return {k: v for k, v in kw.items() if k in params}


class _RecurrentPolicy:
    """A saved RecurrentPPO as a batch policy: the LSTM state is carried from call to call (one
    batch of episodes that start together: evaluate with ``n_envs = episodes``)."""

    def __init__(self, path: Path, env_id: str) -> None:
        from train.evaluate import ModelPolicy

        self.inner = ModelPolicy(path, env_id)
        self.name, self.description = self.inner.name, self.inner.description + " (LSTM state carried)"
        self.state: Any = None
        self.start: Optional[np.ndarray] = None

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self.start is None:
            self.start = np.ones(len(obs), dtype=bool)
        act, self.state = self.inner.model.predict(
            self.inner.normalize(obs), state=self.state, episode_start=self.start, deterministic=True
        )
        self.start = np.zeros(len(obs), dtype=bool)
        return np.asarray(act)


def _validation_steps(path: Path) -> int:
    """The env steps the EvalCallback spent on its validation episodes (``evaluations.npz``'s
    episode lengths), which the training budget does not count."""
    if not path.exists():
        return 0
    return int(np.load(path)["ep_lengths"].sum())


def _learning_curve(path: Path) -> Optional[dict[str, list[Any]]]:
    """The EvalCallback's evaluations (validation seeds 1 000 000+, the same episodes each time):
    env steps, mean return and success rate at each; ``None`` when none ran."""
    if not path.exists():
        return None
    ev = np.load(path)
    if not len(ev["timesteps"]):
        return None
    curve: dict[str, list[Any]] = {
        "timesteps": [int(t) for t in ev["timesteps"]],
        "return_mean": [float(x) for x in ev["results"].mean(axis=1)],
    }
    if "successes" in ev:
        curve["success_rate"] = [float(x) for x in np.mean(ev["successes"], axis=1)]
    return curve


def metrics_of(res: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in res.items() if k not in EVAL_KEYS_DROPPED}


def record_seeds(seeds: dict[str, int], hp: dict[str, Any]) -> dict[str, Any]:
    """A record's ``seeds``: the learner's, and the first and last training env's (``hp``'s
    ``n_envs``, by default train.train's)."""
    n_envs = int(hp.get("n_envs", DEFAULT_N_ENVS))
    return {"model": seeds["model_seed"], "envs": [seeds["env_seed"], seeds["env_seed"] + n_envs - 1]}


def provenance(env_id: str, spec: dict[str, Any]) -> dict[str, Any]:
    """A record's ``provenance``: the level's fingerprint (compared on resume), the suite's digest
    and the commit (for the reader)."""
    return {
        "level_fingerprint": level_fingerprint(env_id),
        "suite_sha256": spec.get("suite_sha256"),
        **commit(),
    }


def run_settings(spec: dict[str, Any]) -> dict[str, Any]:
    """What a benchmark run sets for itself over the suite's hyperparameters: its threads, torch
    on 1 thread, no checkpoints (resuming compares records without these keys)."""
    return {"threads": spec.get("threads"), "torch_threads": 1, "checkpoint_freq": 0}


def train_run(spec: dict[str, Any]) -> dict[str, Any]:
    """Trains and evaluates one run. ``spec``: ``algo_name``, ``algo`` (train.train's name),
    ``lib`` (``sb3`` where missing), ``env_id``, ``seed`` (the run's: its streams are
    :func:`train.provenance.run_seeds`'), ``hyperparameters`` (flat), ``work`` (folder),
    ``eval_episodes``, ``threads``, ``keep_models``, ``suite``, ``suite_sha256``. Returns the run's
    record."""
    import torch

    from train import train as tt
    from train.evaluate import evaluate

    t0, c0 = time.perf_counter(), time.process_time()
    algo, env_id, seed = str(spec["algo"]), str(spec["env_id"]), int(spec["seed"])
    seeds = run_seeds(str(spec["algo_name"]), env_id, seed)
    if algo == "agent":
        return _agent_record(spec, dict(spec["hyperparameters"]), seeds, t0, c0)
    lib = str(spec.get("lib") or "sb3")
    if lib != "sb3":
        tt.algo_classes(lib)  # a missing library fails the run here, before its work folder is made
    if algo == "recurrent_ppo":
        register_recurrent()
    work = Path(spec["work"])
    if work.exists():
        shutil.rmtree(work)  # an unfinished earlier attempt
    work.mkdir(parents=True)
    hp = {**dict(spec["hyperparameters"]), **run_settings(spec)}
    split = getattr(tt, "split_config", None)
    train_keys = tuple(
        getattr(tt, "TRAIN_KEYS", ("eval_freq", "n_eval_episodes", "checkpoint_freq", "threads", "torch_threads"))
    )
    zoo, extra = (
        split(hp)
        if split
        else ({k: v for k, v in hp.items() if k not in train_keys}, {k: v for k, v in hp.items() if k in train_keys})
    )
    section = getattr(tt, "TRAIN_SECTION", "train.train")
    config = work / "config.yml"
    config.write_text(yaml.safe_dump({env_id: zoo, section: extra}, sort_keys=False))
    torch.set_num_threads(1)
    kw = _train_keyword_args(
        tt.train,
        {
            "config": config,
            "out": work / "model",
            "seed": seeds["model_seed"],
            "env_seed": seeds["env_seed"],
            "progress": False,
            "verbose": 0,
            "lib": lib,
        },
    )
    meta = tt.train(env_id, algo, **kw)
    t_train = time.perf_counter() - t0
    episodes = int(spec["eval_episodes"])
    first = eval_seed(spec)

    def held_out(model: Path) -> dict[str, Any]:
        if algo == "recurrent_ppo":
            return evaluate(env_id, _RecurrentPolicy(model, env_id), episodes, first, n_envs=episodes, threads=1)
        return evaluate(env_id, str(model), episodes, first, threads=1, lib=lib)

    # The score is the policy the budget produced; the EvalCallback's pick (chosen on validation
    # episodes whose steps the budget does not count) is reported beside it.
    res = held_out(work / "model" / "final_model.zip")
    best = held_out(work / "model" / "best_model.zip")
    validation_steps = _validation_steps(work / "model" / "evaluations.npz")
    t_eval = time.perf_counter() - t0 - t_train
    if not spec.get("keep_models", True):
        shutil.rmtree(work / "model", ignore_errors=True)
    return {
        "schema": SCHEMA,
        "kind": "train",
        "run_id": run_id(str(spec["algo_name"]), env_id, seed),
        "algo": str(spec["algo_name"]),
        "sb3_algo": algo,  # train.train's algorithm name (in the library below)
        "lib": lib,
        "level": env_id,
        "task": skimmer.task_of(env_id),
        "seed": seed,
        "seeds": record_seeds(seeds, hp),
        "suite": spec.get("suite"),
        "provenance": provenance(env_id, spec),
        "config": json.loads(json.dumps(meta.get("hyperparameters", hp), default=str)),
        "budget_steps": int(float(hp["n_timesteps"])),
        "training_steps": int(meta.get("num_timesteps", 0)),
        "validation_steps": validation_steps,
        "wall_s": time.perf_counter() - t0,
        "cpu_s": time.process_time() - c0,  # this process's CPU time, all its threads (Rust and torch)
        "train_wall_s": t_train,
        "eval_wall_s": t_eval,
        "fps": meta.get("fps"),
        "evaluations_during_training": meta.get("evaluations"),
        "learning_curve": _learning_curve(work / "model" / "evaluations.npz"),
        "eval_protocol": {
            "episodes": episodes,
            "seeds": [eval_seed(spec), eval_seed(spec) + episodes - 1],
            "model": "final_model.zip (the policy at the end of the budget)",
            "best_checkpoint": "best_model.zip (EvalCallback on seeds 1000000+): best_checkpoint_metrics",
        },
        "versions": versions(lib),
        "machine": machine(),
        "metrics": metrics_of(res),
        "best_checkpoint_metrics": metrics_of(best),
    }


def _agent_record(
    spec: dict[str, Any], hp: dict[str, Any], seeds: dict[str, int], t0: float, c0: float
) -> dict[str, Any]:
    """A submitted agent's run (:mod:`train.benchmark.submission`): its factory trains within the budget on
    envs of the run's own streams, and the policy it returns is scored as every run's is."""
    from train.benchmark.submission import agent_run
    from train.evaluate import evaluate

    env_id, seed = str(spec["env_id"]), int(spec["seed"])
    budget = int(float(hp["n_timesteps"]))
    policy, used = agent_run(str(hp["agent"]), env_id, budget, seeds)
    t_train = time.perf_counter() - t0
    episodes = int(spec["eval_episodes"])
    res = evaluate(env_id, policy, episodes, eval_seed(spec), threads=1)
    return {
        "schema": SCHEMA,
        "kind": "train",
        "run_id": run_id(str(spec["algo_name"]), env_id, seed),
        "algo": str(spec["algo_name"]),
        "sb3_algo": "agent",
        "lib": "agent",
        "agent": str(hp["agent"]),
        "level": env_id,
        "task": skimmer.task_of(env_id),
        "seed": seed,
        "seeds": record_seeds(seeds, {"n_envs": max(int(used["envs_made"]), 1)}),
        "suite": spec.get("suite"),
        "provenance": provenance(env_id, spec),
        "config": json.loads(json.dumps(hp, default=str)),
        "budget_steps": budget,
        "training_steps": int(used["env_steps"]),
        "validation_steps": 0,  # an agent's own validation is inside its training steps
        "wall_s": time.perf_counter() - t0,
        "cpu_s": time.process_time() - c0,
        "train_wall_s": t_train,
        "eval_wall_s": time.perf_counter() - t0 - t_train,
        "eval_protocol": {
            "episodes": episodes,
            "seeds": [eval_seed(spec), eval_seed(spec) + episodes - 1],
            "model": "the policy the agent's factory returned",
        },
        "versions": versions(),
        "machine": machine(),
        "metrics": metrics_of(res),
        "best_checkpoint_metrics": None,
    }
