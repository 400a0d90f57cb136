"""Train an SB3 agent on a skimmer task, hyperparameters from an rl-zoo3 YAML config.

    python -m train.train --env skimmer/Takeoff-v1 --algo ppo      # train/configs/takeoff_ppo.yml -> runs/takeoff_ppo
    python -m train.train --env skimmer/Skim-v1 --algo sac --out runs/skim_sac_s1 --seed 1
    python -m train.train --env skimmer/Takeoff-v1 --algo ppo --lib sbx   # sbx-rl's JAX PPO -> runs/takeoff_ppo_sbx

``--lib`` picks the learner library (:mod:`skimmer.learners`): ``sb3`` (stable-baselines3, the default
and the reference) or ``sbx`` (sbx-rl, the same algorithms in JAX with the SB3 API;
``pip install "skimmer-gym[sbx]"``). Both read the same config files and run the same callbacks
(:class:`skimmer.sb3.ActionBiasInit` sets sbx's flax parameters too), envs and evaluations; a
``policy_kwargs`` string's ``nn`` is ``torch.nn`` for sb3 and ``flax.linen`` for sbx. With sbx,
``torch_threads: 1`` (the default) also puts XLA on one thread (:func:`skimmer.learners.xla_single_thread`).

The same files train with rl-zoo3 (``python -m rl_zoo3.train --algo ppo --env skimmer/Takeoff-v1
--gym-packages skimmer -conf train/configs/takeoff_ppo.yml``; README: "Training"), and give the
same policy for the same seed (``tests/test_zoo.py``).

Training envs: the native SB3 VecEnv ``skimmer.make_vec(env_id, n_envs, seed=env_seed,
backend="sb3", **env_kwargs)`` (env i seeded ``env_seed + i``; ``--env-seed``, by default
``--seed`` as in rl-zoo3), optionally under ``VecNormalize``.
Evaluation during training (``EvalCallback``): a separate native VecEnv of ``n_eval_episodes``
envs, re-seeded with ``train.EVAL_CALLBACK_SEED`` (1 000 000) before every evaluation, so every
evaluation runs the same held-out episodes (one per env), deterministic actions.

Config (one YAML file per task × algorithm), two sections:

- the env id's (``skimmer/Takeoff-v1:``), rl-zoo3's own hyperparameters, the only section
  rl-zoo3 reads: the algorithm's constructor arguments (``learning_rate`` may be ``lin_<x>``, a
  linear decay to 0; ``policy_kwargs`` a dict or a Python ``dict(...)`` string, with ``nn`` =
  ``torch.nn``), ``n_timesteps``, ``n_envs``, ``policy``, ``normalize`` (bool, dict or string of
  VecNormalize arguments; its ``gamma`` is the algorithm's, as in rl-zoo3), ``env_kwargs`` (task
  config overrides) and ``callback`` (rl-zoo3's format: a dotted class name, or a list of them or
  of ``{name: kwargs}``), e.g. :class:`ActionBiasInit`, the initial mean action (``[1.0, -1.0]``
  = start near full lift, no thrust: exploration from q ≈ 0–4 never takes off by chance);
- ``train.train:``, what only this script reads (rl-zoo3 takes them from its command line):
  ``eval_freq`` (timesteps between evaluations; rl-zoo3 ``--eval-freq``), ``n_eval_episodes``
  (``--eval-episodes``), ``checkpoint_freq`` (timesteps; ``--save-freq``), ``threads`` (native
  env worker threads) and ``torch_threads`` (``--num-threads``).

``--hp KEY=VALUE`` overrides a key of either section; ``--hp action_bias_init=[q, p]`` (the key of
older configs, still read in the env section) sets :class:`ActionBiasInit`'s bias.

Writes to ``--out`` (default ``runs/<task>_<algo>``; ``python -m train.promote runs/<task>_<algo>``
copies a run into the committed ``results/``): ``best_model.zip`` (+ ``best_model_vecnormalize.pkl``; the final model if
no evaluation ran), ``final_model.zip``
(+ ``vecnormalize.pkl``), ``evaluations.npz`` (EvalCallback: timesteps, results, ep_lengths,
successes), ``checkpoints/``, ``config.yml`` (the resolved hyperparameters, in the two-section
layout) and ``train_meta.json`` (command, learner library, seed, wall time, machine load, versions,
last and best evaluation; ``train.evaluate`` reads the library from it). With ``--lib sbx`` the default
``--out`` is ``runs/<task>_<algo>_sbx``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np
import yaml

import skimmer
from skimmer import learners
from skimmer.cli import call
from skimmer.learners import DEFAULT_LIB
from train import EVAL_CALLBACK_SEED, RUNS, lazy_attributes, task_of
from train.flags import add_hp, add_lib, add_run_arguments, hp_overrides
from train.hyperparameters import (
    TRAIN_DEFAULTS,
    TRAIN_KEYS,
    TRAIN_SECTION,
    callback_entries,
    default_config_path,
    load_config,
    normalize_kwargs,
    object_by_name,
    parse_value,
    policy_kwargs,
    split_config,
    with_action_bias,
)


def algo_classes(lib: str = DEFAULT_LIB) -> dict[str, Any]:
    """``lib``'s algorithms: sb3 ``{"ppo": PPO, "sac": SAC, "td3": TD3, "a2c": A2C}``, sbx ``{"ppo",
    "sac", "td3", "tqc", "crossq"}`` (imported on call; :class:`skimmer.learners.LibraryMissing` when
    ``lib`` is not installed)."""
    return learners.algo_classes(lib)


# --- env wrappers and callbacks ---------------------------------------------------------------
def _vec_wrappers() -> Any:
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class SuccessInfo(VecEnvWrapper):  # type: ignore[misc, unused-ignore]
        """Copies ``info["success"]`` to ``info["is_success"]`` (what EvalCallback logs)."""

        def reset(self) -> Any:
            return self.venv.reset()

        def step_wait(self) -> Any:
            obs, rew, done, infos = self.venv.step_wait()
            for i in np.flatnonzero(done):
                infos[i]["is_success"] = bool(infos[i].get("success", False))
            return obs, rew, done, infos

    class SeededEvalCallback(EvalCallback):  # type: ignore[misc, unused-ignore]
        """EvalCallback whose eval env is re-seeded before each evaluation (same episodes)."""

        def __init__(self, eval_env: Any, eval_seed: int, **kw: Any) -> None:
            super().__init__(eval_env, **kw)
            self.eval_seed = eval_seed

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(self.eval_seed)
            return bool(super()._on_step())

    class SaveVecNormalizeOnBest(BaseCallback):  # type: ignore[misc, unused-ignore]
        def __init__(self, path: Path) -> None:
            super().__init__()
            self.path = path

        def _on_step(self) -> bool:
            vn = self.model.get_vec_normalize_env()
            if vn is not None:
                vn.save(str(self.path))
            return True

    return SuccessInfo, SeededEvalCallback, SaveVecNormalizeOnBest


def make_env(
    env_id: str,
    n_envs: int,
    seed: int,
    *,
    threads: Optional[int],
    env_kwargs: dict[str, Any],
    normalize: Optional[dict[str, Any]],
    training: bool,
) -> Any:
    """The native SB3 VecEnv (with ``is_success`` infos), under VecNormalize if asked."""
    from stable_baselines3.common.vec_env import VecNormalize

    SuccessInfo, _, _ = _vec_wrappers()
    venv = SuccessInfo(skimmer.make_vec(env_id, n_envs, seed=seed, backend="sb3", threads=threads, **env_kwargs))
    if normalize is not None:
        kw = dict(normalize)
        if not training:
            kw.update(training=False, norm_reward=False)
        kw.setdefault("gamma", 0.99)
        venv = VecNormalize(venv, **kw)
    return venv


#: training envs where a config names no ``n_envs``
DEFAULT_N_ENVS = 16


def _action_bias_init_class() -> type:
    from skimmer.sb3 import ActionBiasInit

    return ActionBiasInit


__getattr__ = lazy_attributes(__name__, ActionBiasInit=_action_bias_init_class)  # importing this module needs no SB3


def evaluation_summary(path: Path) -> dict[str, Any]:
    """``{"last": …, "best": …}`` (timesteps, mean return and length, success rate) of an
    ``evaluations.npz`` (EvalCallback's layout); ``{}`` if there is none or it is empty."""
    if not path.exists():
        return {}
    ev = np.load(path)
    evals: dict[str, Any] = {}
    if len(ev["timesteps"]):
        means = ev["results"].mean(axis=1)
        for name, i in (("last", -1), ("best", int(np.argmax(means)))):
            evals[name] = {
                "timesteps": int(ev["timesteps"][i]),
                "mean_return": float(means[i]),
                "mean_length": float(ev["ep_lengths"][i].mean()),
            }
            if "successes" in ev:
                evals[name]["success_rate"] = float(np.mean(ev["successes"][i]))
    return evals


def load_avg() -> Optional[list[float]]:
    """The machine's 1, 5 and 15 minute load averages (None where the OS has none): a run's
    ``train_meta.json`` records them at its start and end, as ``train.rllib_train``'s does."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover
        return None


def run_times(t_start: float, learn_s: float, steps: int, load_start: Optional[list[float]]) -> dict[str, Any]:
    """A training run's times, steps per second and machine load, for its ``train_meta.json``
    (``t_start``: its ``time.perf_counter()`` at the start)."""
    return {
        "wall_s": time.perf_counter() - t_start,
        "learn_s": learn_s,
        "fps": steps / learn_s if learn_s > 0 else None,
        "loadavg_start": load_start,
        "loadavg_end": load_avg(),
        "cpu_count": os.cpu_count(),
    }


def versions(**libraries: Optional[str]) -> dict[str, Optional[str]]:
    """The versions of Python, torch, ``libraries`` (the RL library's), skimmer and numpy."""
    import torch

    return {
        "python": platform.python_version(),
        "torch": torch.__version__,
        **libraries,
        "skimmer": skimmer.__version__,
        "numpy": np.__version__,
    }


# --- training ---------------------------------------------------------------------------------
def train(
    env_id: str,
    algo: str,
    *,
    config: Optional[Path] = None,
    out: Optional[Path] = None,
    seed: int = 0,
    env_seed: Optional[int] = None,
    timesteps: Optional[int] = None,
    tensorboard: Optional[str] = None,
    progress: bool = True,
    overrides: Optional[dict[str, Any]] = None,
    device: str = "cpu",
    verbose: int = 1,
    lib: str = DEFAULT_LIB,
) -> dict[str, Any]:
    """Trains and saves; returns the ``train_meta.json`` contents. ``seed`` seeds the learner
    (torch, numpy, the algorithm) and, unless ``env_seed`` is given, the training envs (env i:
    ``env_seed + i``, as rl-zoo3 seeds them). ``lib``: the learner library (``sb3`` or ``sbx``,
    :mod:`skimmer.learners`)."""
    learners.check_lib(lib)
    t_start = time.perf_counter()
    load_start = load_avg()
    config = Path(config) if config is not None else default_config_path(env_id, algo)
    hp = load_config(config, env_id)
    hp.update(overrides or {})
    if timesteps is not None:
        hp["n_timesteps"] = int(timesteps)
    if "action_bias_init" in hp:  # the key of older configs and of --hp: ActionBiasInit's bias
        hp["callback"] = with_action_bias(hp.get("callback"), hp.pop("action_bias_init"))
    resolved = dict(hp)
    extras = {**TRAIN_DEFAULTS, **{k: hp.pop(k) for k in TRAIN_KEYS if k in hp}}
    n_timesteps = int(float(hp.pop("n_timesteps")))
    n_envs = int(hp.pop("n_envs", DEFAULT_N_ENVS))
    policy = hp.pop("policy", "MlpPolicy")
    normalize = normalize_kwargs(hp.pop("normalize", None))
    if normalize is not None and "gamma" in hp:  # VecNormalize's discount is the algorithm's (as in rl-zoo3)
        normalize["gamma"] = hp["gamma"]
    env_kwargs = dict(hp.pop("env_kwargs", None) or {})
    eval_freq = int(float(extras["eval_freq"]))
    n_eval = int(extras["n_eval_episodes"])
    ckpt_freq = int(float(extras["checkpoint_freq"]))
    threads = extras["threads"]
    torch_threads = int(extras["torch_threads"])
    xla_flags = None
    if lib == "sbx":  # before jax makes its backend (sbx imports jax)
        if torch_threads == 1:
            xla_flags = learners.xla_single_thread()
        if device == "cpu":
            os.environ.setdefault("JAX_PLATFORMS", "cpu")
    algos = algo_classes(lib)  # the library is missing: fail here, before anything is written
    if algo not in algos:
        raise ValueError(f"unknown algo {algo!r} for --lib {lib}; known: {', '.join(algos)}")
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.utils import set_random_seed

    config_callbacks = [object_by_name(name)(**kw) for name, kw in callback_entries(hp.pop("callback", None))]
    if "policy_kwargs" in hp:
        hp["policy_kwargs"] = policy_kwargs(hp["policy_kwargs"], lib)
    for k in list(hp):
        hp[k] = parse_value(hp[k])
    suffix = "" if lib == DEFAULT_LIB else f"_{lib}"
    out = Path(out) if out is not None else RUNS / f"{task_of(env_id)}_{algo}{suffix}"
    out.mkdir(parents=True, exist_ok=True)

    torch.set_num_threads(torch_threads)
    set_random_seed(seed)
    env_seed = seed if env_seed is None else int(env_seed)
    env = make_env(env_id, n_envs, env_seed, threads=threads, env_kwargs=env_kwargs, normalize=normalize, training=True)
    eval_env = make_env(
        env_id, n_eval, EVAL_CALLBACK_SEED, threads=threads, env_kwargs=env_kwargs, normalize=normalize, training=False
    )
    model = algos[algo](policy, env, seed=seed, device=device, verbose=0, tensorboard_log=tensorboard, **hp)

    _, SeededEvalCallback, SaveVecNormalizeOnBest = _vec_wrappers()
    on_best = SaveVecNormalizeOnBest(out / "best_model_vecnormalize.pkl") if normalize is not None else None
    eval_cb = SeededEvalCallback(
        eval_env,
        EVAL_CALLBACK_SEED,
        n_eval_episodes=n_eval,
        eval_freq=max(eval_freq // n_envs, 1),
        best_model_save_path=str(out),
        log_path=str(out),
        deterministic=True,
        warn=False,
        verbose=verbose,
        callback_on_new_best=on_best,
    )
    callbacks = [*config_callbacks, eval_cb]  # config ones first, as rl-zoo3 orders them
    if ckpt_freq > 0:
        callbacks.append(
            CheckpointCallback(
                save_freq=max(ckpt_freq // n_envs, 1),
                save_path=str(out / "checkpoints"),
                name_prefix=f"{algo}",
                save_vecnormalize=normalize is not None,
            )
        )
    if progress:
        import importlib.util

        if importlib.util.find_spec("rich") is None or importlib.util.find_spec("tqdm") is None:
            print("progress bar needs tqdm and rich (pip install tqdm rich); training without it", file=sys.stderr)
            progress = False
    zoo_hp, train_hp = split_config(resolved)
    (out / "config.yml").write_text(yaml.safe_dump({env_id: zoo_hp, TRAIN_SECTION: train_hp}, sort_keys=False))
    t_learn = time.perf_counter()
    model.learn(
        total_timesteps=n_timesteps,
        callback=CallbackList(callbacks),
        progress_bar=progress,
        tb_log_name=f"{task_of(env_id)}_{algo}{suffix}_s{seed}",
    )
    learn_s = time.perf_counter() - t_learn
    model.save(str(out / "final_model"))
    if normalize is not None:
        env.save(str(out / "vecnormalize.pkl"))
    if not (out / "best_model.zip").exists():  # no evaluation ran (n_timesteps < eval_freq): best = final
        model.save(str(out / "best_model"))
        if normalize is not None:
            env.save(str(out / "best_model_vecnormalize.pkl"))
    evals = evaluation_summary(out / "evaluations.npz")
    meta = {
        "env_id": env_id,
        "algo": algo,
        "lib": lib,
        "seed": seed,
        "env_seed": env_seed,
        "config": str(config),
        "hyperparameters": resolved,
        "n_timesteps": n_timesteps,
        "num_timesteps": int(model.num_timesteps),
        "command": "python -m train.train " + " ".join(sys.argv[1:]),
        **run_times(t_start, learn_s, model.num_timesteps, load_start),
        "torch_threads": torch_threads,
        "xla_flags": xla_flags,
        "env_threads": threads,
        "device": device,
        "eval_seed": EVAL_CALLBACK_SEED,
        "n_eval_episodes": n_eval,
        "evaluations": evals,
        "versions": versions(**{k.replace("-", "_"): v for k, v in learners.lib_versions(lib).items()}),
        "files": sorted(p.name for p in out.iterdir() if p.is_file()),
    }
    (out / "train_meta.json").write_text(json.dumps(meta, indent=2))
    env.close()
    eval_env.close()
    if verbose:
        best = evals.get("best", {})
        print(
            f"trained {algo} ({lib}) on {env_id} for {model.num_timesteps} steps in {meta['wall_s']:.0f} s "
            f"({meta['fps']:.0f} steps/s); best eval: {best}; wrote {out}"
        )
    return meta


def main(argv: Optional[list[str]] = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="skimmer/Takeoff-v1")
    ap.add_argument("--algo", default="ppo", choices=sorted({a for algos in learners.ALGOS.values() for a in algos}))
    add_lib(ap)
    add_run_arguments(ap, "train/configs/<task>_<algo>.yml", "runs/<task>_<algo>[_sbx]")
    ap.add_argument(
        "--env-seed", type=int, default=None, help="the training envs' first seed (env i: + i; default: --seed)"
    )
    ap.add_argument("--tensorboard", default=None, help="tensorboard log folder")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_hp(ap)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    try:
        return call(
            train,
            args,
            env_id=args.env,
            progress=not args.no_progress,
            overrides=hp_overrides(args.hp),
            verbose=0 if args.quiet else 1,
        )
    except (learners.LibraryMissing, FileNotFoundError) as e:
        raise SystemExit(f"train.train: {e}") from None


if __name__ == "__main__":
    main()
