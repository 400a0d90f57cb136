"""Ray RLlib integration: env runners that each step one native skimmer batch.

RLlib's ``SingleAgentEnvRunner`` builds its envs with ``gymnasium.make_vec(env,
num_envs_per_env_runner, vectorization_mode=...)``. :func:`configure` points it at
:class:`EnvCreator`, whose vector entry point returns :func:`skimmer.make_vec`'s native
``gymnasium.vector.VectorEnv`` (NEXT_STEP autoreset, which RLlib expects), so one env-runner
process steps all its envs in Rust on ``threads`` worker threads instead of N Python envs.

**Seeds.** RLlib resets env runner ``w`` with seed ``config.seed + w`` and a skimmer batch
seeds its env ``i`` with ``seed + i``, so runner 1's env 1 would replay runner 2's env 0. The
:class:`WorkerSeeds` wrapper (its worker index set by :func:`on_environment_created`) moves
runner ``w``'s block to ``config.seed + w·N … + w·N + N − 1`` (N = envs per runner): disjoint
streams for any number of runners, the same ones whatever the thread count.

``ray`` is imported only inside the functions that need it (``pip install "skimmer[rllib]"``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import skimmer

__all__ = ["EnvCreator", "WorkerSeeds", "configure", "registered_name", "on_environment_created", "ModulePolicy", "load_policy",
           "is_checkpoint", "module_of_checkpoint"]

class WorkerSeeds(gym.vector.VectorWrapper):
    """Shifts a seeded ``reset`` by ``worker_index·(num_envs − 1)``: env i of runner w gets
    ``seed₀ + w·num_envs + i`` when RLlib passes ``seed₀ + w`` (disjoint across runners)."""

    def __init__(self, env: Any, worker_index: int = 0) -> None:  # a gymnasium.vector.VectorEnv
        super().__init__(env)
        self.worker_index = int(worker_index)

    def reset(self, *, seed: "int | list[int] | None" = None,
              options: Optional[dict[str, Any]] = None) -> tuple[Any, dict[str, Any]]:
        if isinstance(seed, (int, np.integer)):
            seed = int(seed) + self.worker_index * (self.num_envs - 1)
        return self.env.reset(seed=seed, options=options)  # type: ignore[arg-type, unused-ignore]


class EnvCreator:
    """RLlib env creator (picklable): ``creator(env_config)`` gives one ``gymnasium.Env``, or,
    when RLlib adds ``num_envs`` (vector entry point), one native batch under :class:`WorkerSeeds`.

    ``env_config`` holds task-config overrides (as for ``gymnasium.make``) and optionally
    ``threads`` (native worker threads per env runner; default: all cores the process sees).
    """

    def __init__(self, env_id: str) -> None:
        skimmer.task_of(env_id)  # a registered id, or ValueError
        self.env_id = env_id

    def __call__(self, env_config: Optional[dict[str, Any]] = None) -> Any:
        cfg = dict(env_config or {})
        num_envs = cfg.pop("num_envs", None)
        threads = cfg.pop("threads", None)
        if num_envs is None:
            return gym.make(self.env_id, **cfg)
        return WorkerSeeds(skimmer.make_vec(self.env_id, int(num_envs), threads=threads, **cfg))

    def __repr__(self) -> str:
        return f"EnvCreator({self.env_id!r})"


def on_environment_created(*, env_runner: Any, **kwargs: Any) -> None:
    """RLlib ``on_environment_created`` callback: tells :class:`WorkerSeeds` its runner index."""
    env = getattr(env_runner, "env", None)
    while env is not None:
        if isinstance(env, WorkerSeeds):
            env.worker_index = int(env_runner.worker_index or 0)
            return
        env = getattr(env, "env", None)


def registered_name(env_id: str) -> str:
    """The Ray-registry name :func:`configure` gives ``env_id``'s creator (``skimmer-native/Takeoff-v0``)."""
    skimmer.task_of(env_id)  # a registered id, or ValueError
    return "skimmer-native/" + env_id.split("/", 1)[1]


def configure(config: Any, env_id: str, *, num_envs_per_env_runner: int = 32, threads: Optional[int] = None,
              **env_config: Any) -> Any:
    """Points an RLlib ``AlgorithmConfig`` at native skimmer batches (returns it, for chaining).

    Registers :class:`EnvCreator` with Ray (:func:`registered_name`) and sets
    ``environment(env=<that name>, env_config=...)``, ``env_runners(
    num_envs_per_env_runner=..., gym_env_vectorize_mode="vector_entry_point")`` and the
    :func:`on_environment_created` callback; everything else (runners, learners, training
    hyperparameters) stays the caller's.
    """
    from ray.tune.registry import register_env

    cfg = dict(env_config)
    if threads is not None:
        cfg["threads"] = int(threads)
    name = registered_name(env_id)
    register_env(name, EnvCreator(env_id))  # Ray's registry reaches every worker of the cluster
    return (config.environment(env=name, env_config=cfg)
            .env_runners(num_envs_per_env_runner=int(num_envs_per_env_runner),
                         gym_env_vectorize_mode="vector_entry_point")
            .callbacks(on_environment_created=on_environment_created))


# --- inference (no Ray runtime needed) ---------------------------------------------------------
def is_checkpoint(path: "str | Path") -> bool:
    """Whether ``path`` is an RLlib algorithm checkpoint or an RLModule folder."""
    p = Path(path)
    return p.is_dir() and ((p / "rllib_checkpoint.json").exists() or any(p.glob("module_state*")))


def module_of_checkpoint(path: "str | Path", module_id: str = "default_policy") -> Path:
    """The RLModule folder inside an algorithm checkpoint (or ``path`` itself if it is one)."""
    p = Path(path)
    inner = p / "learner_group" / "learner" / "rl_module" / module_id
    return inner if inner.is_dir() else p


class ModulePolicy:
    """An RLlib RLModule as a deterministic batch policy ``obs (N, 4) → actions (N, 2)``.

    The action is the inference distribution's deterministic value (the Gaussian mean for PPO),
    clipped to the action box ``[-1, 1]`` as RLlib's ``normalize_actions`` connector does.
    """

    def __init__(self, module: Any, name: str = "rllib") -> None:
        self.module = module
        self.name = name
        self.dist_cls = module.get_inference_action_dist_cls()
        self.description = f"RLlib {type(module).__name__} {name}"

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        import torch

        with torch.no_grad():
            out = self.module.forward_inference({"obs": torch.as_tensor(np.asarray(obs, dtype=np.float32))})
            dist = self.dist_cls.from_logits(out["action_dist_inputs"]).to_deterministic()
            act = dist.sample().cpu().numpy()
        clipped: NDArray[np.float32] = np.clip(act, -1.0, 1.0).astype(np.float32)
        return clipped


def load_policy(path: "str | Path", module_id: str = "default_policy") -> ModulePolicy:
    """A :class:`ModulePolicy` from an algorithm checkpoint or an RLModule folder."""
    from ray.rllib.core.rl_module.rl_module import RLModule

    folder = module_of_checkpoint(path, module_id)
    module: Any = RLModule.from_checkpoint(str(folder.resolve()))
    module.eval()  # a torch module: inference mode
    return ModulePolicy(module, name=str(path))
