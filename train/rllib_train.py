"""Train PPO with Ray RLlib on a skimmer task, each env runner stepping one native skimmer batch.

    python -m train.rllib_train --env skimmer/Takeoff-v1              # local: ray.init(num_cpus=2)
    python -m train.rllib_train --env skimmer/Skim-v1 --address auto  # an existing Ray cluster
    ray job submit --address http://HEAD:8265 --working-dir . -- \\
        python -m train.rllib_train --env skimmer/Takeoff-v1 --num-env-runners 16

Ray: ``--address`` (or ``RAY_ADDRESS``, which ``ray job submit`` sets) connects to a running
cluster; without either a local Ray is started with ``--num-cpus`` CPUs (default: the machine's).
Nothing else changes between the two.

Envs: :func:`skimmer.rllib.configure` — every env runner builds ``num_envs_per_env_runner`` envs
as one native batch (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``) stepped
in Rust on ``threads`` worker threads; env i of runner w is seeded ``seed + w·N + i``.

Config (``train/configs/<task>_rllib_ppo.yml``, one section per env id as for the SB3 configs):
the ``PPOConfig.training`` arguments (``lr``, ``gamma``, ``lambda_``, ``clip_param``,
``vf_clip_param``, ``entropy_coeff``, ``use_kl_loss``, ``grad_clip``, ``num_epochs``,
``minibatch_size``, ``train_batch_size_per_learner``), ``model`` (``rl_module(model_config=...)``),
the env-runner settings ``num_env_runners``, ``num_envs_per_env_runner``,
``rollout_fragment_length``, ``threads`` and the learner ones ``num_learners``,
``torch_threads``; plus ``n_timesteps``, ``env_kwargs`` (task config overrides), ``eval_freq``
(timesteps between evaluations), ``n_eval_episodes``, ``action_bias_init`` /
``log_std_init`` (the initial Gaussian mean and log-std, as in the SB3 configs) and
``normalize_reward`` (true: the learner trains on rewards scaled as the SB3 runs' ``VecNormalize(
norm_reward=True)`` scales them, :func:`skimmer.rllib.normalize_rewards`; a dict sets ``gamma``,
``clip_reward``, ``epsilon``; default false).

Evaluation during training: the SB3 runs' protocol (``train.evaluate.rollout``, deterministic
actions, the same held-out episodes seeded ``train.EVAL_CALLBACK_SEED`` + k every time) on the
current module (the driver's copy, synced after every iteration), in this process.

Writes to ``--out`` (default ``results/<task>_rllib_ppo``): ``best_checkpoint/`` and
``final_checkpoint/`` (RLlib algorithm checkpoints; ``python -m train.evaluate --policy
results/takeoff_rllib_ppo/best_checkpoint`` evaluates one), ``evaluations.npz`` (timesteps,
results, ep_lengths, successes: the SB3 EvalCallback layout, so ``train.plots`` draws it),
``progress.csv`` (one row per iteration; episode returns are the env's, unscaled, and
``reward_return_std`` is the scale of the rewards the learner saw), ``config.yml`` and ``train_meta.json``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np
import yaml

import skimmer.rllib as srl
from skimmer.cli import call
from train import EVAL_CALLBACK_SEED, flags, hyperparameters, task_of
from train import train as sft
from train.train import load_avg

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
TRAINING_KEYS = (
    "lr",
    "gamma",
    "lambda_",
    "clip_param",
    "vf_clip_param",
    "entropy_coeff",
    "use_kl_loss",
    "kl_coeff",
    "kl_target",
    "grad_clip",
    "num_epochs",
    "minibatch_size",
    "train_batch_size_per_learner",
    "vf_loss_coeff",
    "use_gae",
    "use_critic",
)
RUNNER_KEYS = (
    "num_env_runners",
    "num_envs_per_env_runner",
    "rollout_fragment_length",
    "threads",
    "num_cpus_per_env_runner",
)
EXTRA_KEYS = (
    "n_timesteps",
    "env_kwargs",
    "eval_freq",
    "n_eval_episodes",
    "action_bias_init",
    "log_std_init",
    "model",
    "num_learners",
    "torch_threads",
    "normalize_reward",
)


def default_config_path(env_id: str) -> Path:
    return CONFIG_DIR / f"{task_of(env_id)}_rllib_ppo.yml"


def _check_keys(hp: dict[str, Any], where: str) -> None:
    unknown = sorted(set(hp) - set(TRAINING_KEYS) - set(RUNNER_KEYS) - set(EXTRA_KEYS))
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}")


def load_config(path: Path, env_id: str) -> dict[str, Any]:
    """The hyperparameters for ``env_id`` (unknown keys are an error, naming the key)."""
    hp = hyperparameters.load_config(path, env_id)
    _check_keys(hp, f"{path}, section {env_id!r}")
    return hp


def build_config(env_id: str, hp: dict[str, Any], seed: int) -> Any:
    """The ``PPOConfig`` for ``hp`` (see the module doc), env runners on native batches."""
    from ray.rllib.algorithms.ppo import PPOConfig

    cfg = PPOConfig()  # type: ignore[no-untyped-call, unused-ignore]
    cfg = srl.configure(
        cfg,
        env_id,
        num_envs_per_env_runner=int(hp.get("num_envs_per_env_runner", 32)),
        threads=hp.get("threads"),
        **dict(hp.get("env_kwargs") or {}),
    )
    runner_kw: dict[str, Any] = {"num_env_runners": int(hp.get("num_env_runners", 1))}
    if "rollout_fragment_length" in hp:
        runner_kw["rollout_fragment_length"] = hp["rollout_fragment_length"]
    if "num_cpus_per_env_runner" in hp:
        runner_kw["num_cpus_per_env_runner"] = hp["num_cpus_per_env_runner"]
    torch_threads = int(hp.get("torch_threads", 1))
    env_vars = {"OMP_NUM_THREADS": str(torch_threads)}  # RLlib's env-runner inference: one small MLP
    cfg = (
        cfg.env_runners(**runner_kw)
        .learners(num_learners=int(hp.get("num_learners", 0)))
        .training(**{k: (float(hp[k]) if isinstance(hp[k], str) else hp[k]) for k in TRAINING_KEYS if k in hp})
        .rl_module(model_config=dict(hp.get("model") or {}))
        .python_environment(extra_python_environs_for_worker=env_vars)
        .debugging(seed=seed)
    )
    norm = _normalize_reward_kwargs(hp.get("normalize_reward", False))
    if norm is not None:
        cfg = srl.normalize_rewards(cfg, **norm)
    return cfg


def _normalize_reward_kwargs(v: Any) -> Optional[dict[str, Any]]:
    """``normalize_reward``: false, true (SB3's VecNormalize defaults) or a dict of
    ``gamma``, ``clip_reward``, ``epsilon`` (:func:`skimmer.rllib.normalize_rewards`)."""
    if v is None or v is False:
        return None
    if v is True:
        return {}
    if isinstance(v, dict) and set(v) <= {"gamma", "clip_reward", "epsilon"}:
        return {k: float(x) for k, x in v.items()}
    raise ValueError(f"normalize_reward: true, false or a dict of gamma, clip_reward, epsilon; got {v!r}")


def _bias_pi_head(module: Any, mean: Optional[list[float]], log_std: Optional[float]) -> None:
    import torch

    layer = [m for m in module.pi.modules() if isinstance(m, torch.nn.Linear)][-1]
    n = layer.out_features // 2
    with torch.no_grad():
        if mean is not None:
            if len(mean) != n:
                raise ValueError(f"action_bias_init needs {n} values, got {mean}")
            layer.bias[:n] = torch.as_tensor(mean, dtype=layer.bias.dtype)
            layer.weight[:n] *= 0.01
        if log_std is not None:
            layer.bias[n:] = float(log_std)
            layer.weight[n:] *= 0.01


def set_action_bias(algo: Any, mean: Optional[list[float]], log_std: Optional[float]) -> None:
    """Starts the Gaussian policy at ``mean`` (pre-clip action) with ``log_std`` everywhere.

    The PPO module's pi head outputs ``[mean, log_std]``; its last layer's bias is set to them
    and its weights scaled by 0.01 (as ``train.train`` does for SB3) on every learner (local or
    remote), then the new weights are pushed to the env runners.
    """
    if mean is None and log_std is None:
        return
    from ray.rllib.core import COMPONENT_LEARNER, COMPONENT_RL_MODULE

    algo.learner_group.foreach_learner(lambda learner: _bias_pi_head(learner.module["default_policy"], mean, log_std))
    # A blocking push: EnvRunnerGroup.sync_weights is asynchronous and drops the request for a
    # runner that has one in flight, so a runner could start sampling with the unbiased weights.
    # Without a weights sequence number set_state always applies the weights.
    state = algo.learner_group.get_state(
        components=[f"{COMPONENT_LEARNER}/{COMPONENT_RL_MODULE}"], inference_only=True
    )[COMPONENT_LEARNER][COMPONENT_RL_MODULE]
    algo.env_runner_group.foreach_env_runner(lambda r: r.set_state({COMPONENT_RL_MODULE: state}), local_env_runner=True)


def current_policy(algo: Any) -> srl.ModulePolicy:
    """The current policy as a batch policy: the local env runner's module (synced after every
    iteration; works with local and remote learners)."""
    return srl.ModulePolicy(algo.get_module("default_policy"), name="current")


def _describe_runner(r: Any) -> dict[str, Any]:
    """Runs on each env runner: its index, Ray node, env class and batch size."""
    import ray

    env = getattr(r, "env", None)
    return {
        "worker_index": int(r.worker_index or 0),
        "node_id": ray.get_runtime_context().get_node_id()[:12],
        "env": type(env.unwrapped).__name__ if env is not None else None,
        "num_envs": int(env.num_envs) if env is not None else 0,
    }


def _sampled(result: dict[str, Any]) -> int:
    for path in (("env_runners", "num_env_steps_sampled_lifetime"), ("num_env_steps_sampled_lifetime",)):
        d: Any = result
        for k in path:
            d = d.get(k) if isinstance(d, dict) else None
        if d is not None:
            return int(d)
    raise KeyError("no num_env_steps_sampled_lifetime in the RLlib result")


def init_ray(address: Optional[str], num_cpus: Optional[int]) -> str:
    """Connects to ``address`` / ``RAY_ADDRESS`` or starts a local Ray; returns a description."""
    import ray

    if ray.is_initialized():
        return "already initialised"
    if address or os.environ.get("RAY_ADDRESS"):
        ray.init(address=address, log_to_driver=False)
        return f"cluster {address or os.environ['RAY_ADDRESS']}"
    ray.init(num_cpus=num_cpus or os.cpu_count(), include_dashboard=False, log_to_driver=False)
    return f"local, num_cpus={num_cpus or os.cpu_count()}"


def train(
    env_id: str,
    *,
    config: Optional[Path] = None,
    out: Optional[Path] = None,
    seed: int = 0,
    timesteps: Optional[int] = None,
    iterations: Optional[int] = None,
    overrides: Optional[dict[str, Any]] = None,
    address: Optional[str] = None,
    num_cpus: Optional[int] = None,
    verbose: int = 1,
) -> dict[str, Any]:
    """Trains, evaluates, checkpoints; returns the ``train_meta.json`` contents."""
    import ray
    import torch

    from train.evaluate import rollout

    t_start = time.perf_counter()
    load_start = load_avg()
    config = Path(config) if config is not None else default_config_path(env_id)
    out = Path(out) if out is not None else Path("results") / f"{task_of(env_id)}_rllib_ppo"
    out.mkdir(parents=True, exist_ok=True)
    hp = load_config(config, env_id)
    _check_keys(dict(overrides or {}), "overrides")
    hp.update(overrides or {})
    if timesteps is not None:
        hp["n_timesteps"] = int(timesteps)
    n_timesteps = int(float(hp.get("n_timesteps", 300_000)))
    eval_freq = int(float(hp.get("eval_freq", 20_000)))
    n_eval = int(hp.get("n_eval_episodes", 200))
    env_kwargs = dict(hp.get("env_kwargs") or {})
    torch.set_num_threads(int(hp.get("torch_threads", 1)))

    ray_desc = init_ray(address, num_cpus)
    algo_cfg = build_config(env_id, hp, seed)
    algo = algo_cfg.build_algo()
    set_action_bias(algo, hp.get("action_bias_init"), hp.get("log_std_init"))
    runners = algo.env_runner_group.foreach_env_runner(_describe_runner)
    runner_envs = [r["env"] for r in runners]
    (out / "config.yml").write_text(yaml.safe_dump({env_id: hp}, sort_keys=False))

    ev_ts: list[int] = []
    ev_res: list[np.ndarray] = []
    ev_len: list[np.ndarray] = []
    ev_succ: list[np.ndarray] = []
    best = -np.inf
    rows: list[dict[str, Any]] = []

    def evaluate_now(steps: int) -> None:
        nonlocal best
        policy = current_policy(algo)
        ep = rollout(
            env_id, policy, n_eval, EVAL_CALLBACK_SEED, n_envs=n_eval, threads=hp.get("threads"), env_kwargs=env_kwargs
        )
        ev_ts.append(steps)
        ev_res.append(ep["ret"])
        ev_len.append(ep["length"])
        ev_succ.append(ep["success"])
        np.savez(
            out / "evaluations.npz",
            timesteps=np.array(ev_ts),
            results=np.array(ev_res),
            ep_lengths=np.array(ev_len),
            successes=np.array(ev_succ),
        )
        mean = float(ep["ret"].mean())
        if verbose:
            print(f"  eval @ {steps}: return {mean:.2f}, success {100 * ep['success'].mean():.1f} %", flush=True)
        if mean > best:
            best = mean
            _save(algo, out / "best_checkpoint")

    t_learn = time.perf_counter()
    steps, it, next_eval = 0, 0, eval_freq
    while (iterations is None and steps < n_timesteps) or (iterations is not None and it < iterations):
        result = algo.train()
        it += 1
        steps = _sampled(result)
        er = result.get("env_runners", {})
        rows.append(
            {
                "iteration": it,
                "timesteps": steps,
                "wall_s": round(time.perf_counter() - t_learn, 3),
                "episode_return_mean": er.get("episode_return_mean"),
                "episode_len_mean": er.get("episode_len_mean"),
                "num_episodes": er.get("num_episodes"),
                # where the time goes: one vector env.step (all envs of a runner, in Rust),
                # one sample() call, and the learner update, all in seconds
                "env_step_s": er.get("env_step_timer"),
                "sample_s": er.get("sample"),
                "learner_update_s": result.get("timers", {}).get("learner_update_timer"),
                # the running std of the discounted return the rewards are divided by (normalize_reward)
                "reward_return_std": result.get("learners", {})
                .get("__all_modules__", {})
                .get("normalize_rewards_return_std"),
            }
        )
        if verbose > 1:
            print(rows[-1], flush=True)
        if eval_freq > 0 and steps >= next_eval:
            evaluate_now(steps)
            next_eval += eval_freq
    learn_s = time.perf_counter() - t_learn
    if not ev_ts or ev_ts[-1] != steps:
        evaluate_now(steps)
    _save(algo, out / "final_checkpoint")
    with open(out / "progress.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else ["iteration"])
        w.writeheader()
        w.writerows(rows)

    evals = sft.evaluation_summary(out / "evaluations.npz")
    meta = {
        "env_id": env_id,
        "algo": "rllib_ppo",
        "seed": seed,
        "config": str(config),
        "hyperparameters": hp,
        "n_timesteps": n_timesteps,
        "num_timesteps": steps,
        "iterations": it,
        "command": "python -m train.rllib_train " + " ".join(sys.argv[1:]),
        "ray": ray_desc,
        "ray_resources": {k: float(v) for k, v in ray.cluster_resources().items() if k in ("CPU", "GPU", "memory")},
        "env_runner_envs": runner_envs,
        "env_runners": runners,
        **sft.run_times(t_start, learn_s, steps, load_start),
        "eval_seed": EVAL_CALLBACK_SEED,
        "n_eval_episodes": n_eval,
        "evaluations": evals,
        "versions": sft.versions(ray=ray.__version__),
    }
    (out / "train_meta.json").write_text(json.dumps(meta, indent=2, default=str))
    algo.stop()
    if verbose:
        print(
            f"trained RLlib PPO on {env_id} for {steps} steps ({it} iterations) in {meta['wall_s']:.0f} s "
            f"({meta['fps']:.0f} steps/s, Ray {ray_desc}); best eval: {evals['best']}; wrote {out}"
        )
    return meta


def _save(algo: Any, path: Path) -> None:
    if path.exists():
        shutil.rmtree(path)
    algo.save(str(path.resolve()))


def main(argv: Optional[list[str]] = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="skimmer/Takeoff-v1")
    flags.add_run_arguments(ap, "train/configs/<task>_rllib_ppo.yml", "results/<task>_rllib_ppo")
    ap.add_argument("--iterations", type=int, default=None, help="stop after this many training iterations")
    ap.add_argument("--num-env-runners", type=int, default=None, help="override num_env_runners")
    ap.add_argument("--address", default=None, help="Ray cluster address ('auto', 'HOST:6379'); default: local")
    ap.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local Ray (default: all)")
    flags.add_hp(ap)
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--verbose", action="store_true", help="print every iteration")
    args = ap.parse_args(argv)
    overrides = flags.hp_overrides(args.hp)
    if args.num_env_runners is not None:
        overrides["num_env_runners"] = args.num_env_runners
    return call(
        train, args, env_id=args.env, overrides=overrides, verbose=0 if args.quiet else (2 if args.verbose else 1)
    )


if __name__ == "__main__":
    main()
