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

**Rewards.** :func:`normalize_rewards` makes PPO's learner scale rewards as stable-baselines3's
``VecNormalize(norm_obs=False, norm_reward=True)`` does in the SB3 runs: divided by the running
standard deviation of the discounted return, clipped to ±10 (:class:`NormalizeRewards`, the first
piece of the learner connector pipeline). The env runners, their episode-return metrics and
the evaluation keep the env's own rewards.

``ray`` is imported only inside the functions that need it (``pip install "skimmer-gym[rllib]"``);
:class:`NormalizeRewards` and :class:`RewardNormalizingPPOLearner` (Ray subclasses) are made on
first access of the names.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any, Optional

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from .make import make_vec
from .registry import task_of

__all__ = [
    "EnvCreator",
    "WorkerSeeds",
    "configure",
    "registered_name",
    "on_environment_created",
    "ModulePolicy",
    "load_policy",
    "is_checkpoint",
    "module_of_checkpoint",
    "normalize_rewards",
    "RunningReturnStd",
]  # and, made on first access (they import Ray): NormalizeRewards, RewardNormalizingPPOLearner


class WorkerSeeds(gym.vector.VectorWrapper):
    """Shifts a seeded ``reset`` by ``worker_index·(num_envs − 1)``: env i of runner w gets
    ``seed₀ + w·num_envs + i`` when RLlib passes ``seed₀ + w`` (disjoint across runners)."""

    def __init__(self, env: Any, worker_index: int = 0) -> None:  # a gymnasium.vector.VectorEnv
        super().__init__(env)
        self.worker_index = int(worker_index)

    def reset(
        self, *, seed: "int | list[int] | None" = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[Any, dict[str, Any]]:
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
        task_of(env_id)  # a registered id, or ValueError
        self.env_id = env_id

    def __call__(self, env_config: Optional[dict[str, Any]] = None) -> Any:
        cfg = dict(env_config or {})
        num_envs = cfg.pop("num_envs", None)
        threads = cfg.pop("threads", None)
        if num_envs is None:
            return gym.make(self.env_id, **cfg)
        return WorkerSeeds(make_vec(self.env_id, int(num_envs), threads=threads, **cfg))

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
    """The Ray-registry name :func:`configure` gives ``env_id``'s creator (``skimmer-native/Takeoff-v1``)."""
    task_of(env_id)  # a registered id, or ValueError
    return "skimmer-native/" + env_id.split("/", 1)[1]


def configure(
    config: Any, env_id: str, *, num_envs_per_env_runner: int = 32, threads: Optional[int] = None, **env_config: Any
) -> Any:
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
    return (
        config.environment(env=name, env_config=cfg)
        .env_runners(num_envs_per_env_runner=int(num_envs_per_env_runner), gym_env_vectorize_mode="vector_entry_point")
        .callbacks(on_environment_created=on_environment_created)
    )


# --- reward normalisation (SB3's VecNormalize(norm_reward=True) on the learner) --------------
NORMALIZE_REWARDS = "normalize_rewards"  # the key of its settings in config.learner_config_dict


class RunningReturnStd:
    """SB3 ``VecNormalize``'s reward scaling, fed per episode chunk instead of per vector step.

    For every env step it keeps the discounted return so far, ``R ← γ·R + r`` (0 at an episode's
    start), in a running mean / variance (``RunningMeanStd``: mean 0, var 1, count 1e-4 at first;
    the parallel-variance update, so feeding a rollout at once gives the statistics SB3 has after
    stepping it); a reward becomes ``clip(r / sqrt(var + ε), ±clip_reward)``. An episode going on
    in the next rollout carries its ``R`` there (by episode id); one that ends drops it.

    SB3 scales each reward with the statistics of the steps up to it; :meth:`update` takes the
    whole rollout first, so every reward of a rollout is scaled by its end-of-rollout statistics.
    """

    def __init__(self, gamma: float = 0.99, clip_reward: float = 10.0, epsilon: float = 1e-8) -> None:
        self.gamma, self.clip_reward, self.epsilon = float(gamma), float(clip_reward), float(epsilon)
        self.mean, self.var, self.count = 0.0, 1.0, 1e-4
        self.returns: dict[str, float] = {}  # episode id -> R of the episodes that go on

    def discounted(self, chunks: list[tuple[str, bool, bool, NDArray[np.float64]]]) -> list[NDArray[np.float64]]:
        """``R`` after each step of each ``(episode id, continues an earlier chunk, is done, rewards)``;
        remembers the last ``R`` of the chunks not done (and forgets every other episode)."""
        out, carried = [], {}
        for eid, continued, done, r in chunks:
            ret = self.returns.get(eid, 0.0) if continued else 0.0
            disc = np.empty(len(r), dtype=np.float64)
            for k, x in enumerate(r):
                ret = ret * self.gamma + float(x)
                disc[k] = ret
            out.append(disc)
            if not done:
                carried[eid] = ret
        self.returns = carried
        return out

    def update(self, returns: NDArray[np.float64]) -> None:
        if returns.size == 0:
            return
        b_mean, b_var, b_count = float(returns.mean()), float(returns.var()), float(returns.size)
        delta, tot = b_mean - self.mean, self.count + b_count
        m2 = self.var * self.count + b_var * b_count + delta**2 * self.count * b_count / tot
        self.mean, self.var, self.count = self.mean + delta * b_count / tot, m2 / tot, tot

    def scale(self, rewards: NDArray[Any]) -> NDArray[np.float64]:
        r = np.asarray(rewards, dtype=np.float64) / math.sqrt(self.var + self.epsilon)
        return np.clip(r, -self.clip_reward, self.clip_reward)

    def get_state(self) -> dict[str, Any]:
        return {"mean": self.mean, "var": self.var, "count": self.count, "returns": dict(self.returns)}

    def set_state(self, state: dict[str, Any]) -> None:
        self.mean, self.var, self.count = float(state["mean"]), float(state["var"]), float(state["count"])
        self.returns = {str(k): float(v) for k, v in state.get("returns", {}).items()}


@functools.lru_cache(maxsize=None)
def _ray_classes() -> dict[str, type]:
    """:class:`NormalizeRewards` and :class:`RewardNormalizingPPOLearner` (they subclass Ray's)."""
    from ray.rllib.algorithms.ppo.torch.ppo_torch_learner import PPOTorchLearner
    from ray.rllib.connectors.connector_v2 import ConnectorV2
    from ray.rllib.core import ALL_MODULES

    class NormalizeRewards(ConnectorV2):  # type: ignore[misc, unused-ignore]
        """Learner connector piece: the episodes' rewards scaled by :class:`RunningReturnStd`.

        It must see the episodes as the env runners sampled them, before PPO's
        ``AddOneTsToEpisodesAndTruncate`` (which renames them and marks every chunk truncated):
        :class:`RewardNormalizingPPOLearner` puts it first. It changes the learner's copies only,
        so the GAE targets and the losses see scaled rewards and the env runners' metrics do not.
        """

        def __init__(
            self,
            input_observation_space: Any = None,
            input_action_space: Any = None,
            *,
            gamma: float = 0.99,
            clip_reward: float = 10.0,
            epsilon: float = 1e-8,
            **kwargs: Any,
        ) -> None:
            super().__init__(input_observation_space, input_action_space, **kwargs)
            self.stats = RunningReturnStd(gamma, clip_reward, epsilon)

        def __call__(
            self,
            *,
            rl_module: Any,
            batch: Any,
            episodes: Any,
            explore: Any = None,
            shared_data: Any = None,
            metrics: Any = None,
            **kwargs: Any,
        ) -> Any:
            chunks = list(self.single_agent_episode_iterator(episodes, agents_that_stepped_only=False))
            rewards = [ep.get_rewards() for ep in chunks]
            disc = self.stats.discounted(
                [
                    (str(ep.id_), ep.t_started > 0, bool(ep.is_done), np.asarray(r, dtype=np.float64))
                    for ep, r in zip(chunks, rewards)
                ]
            )
            self.stats.update(np.concatenate(disc) if disc else np.zeros(0))
            for ep, r in zip(chunks, rewards):
                if len(r):
                    new = self.stats.scale(r)
                    data = ep.rewards.data  # from a remote runner: a read-only view of Ray's object store
                    if isinstance(data, np.ndarray) and not data.flags.writeable:
                        ep.rewards.data = data.copy()
                    ep.set_rewards(
                        new_data=new.astype(r.dtype) if isinstance(r, np.ndarray) else new.tolist(),
                        at_indices=slice(0, len(r)),
                    )
            if metrics is not None:
                metrics.log_value((ALL_MODULES, "normalize_rewards_return_std"), math.sqrt(self.stats.var), window=1)
            return batch

        def get_state(self, components: Any = None, *, not_components: Any = None, **kwargs: Any) -> dict[str, Any]:
            return self.stats.get_state()

        def set_state(self, state: dict[str, Any]) -> None:
            if state:
                self.stats.set_state(state)

    class RewardNormalizingPPOLearner(PPOTorchLearner):  # type: ignore[misc, unused-ignore]
        """PPO's torch learner with :class:`NormalizeRewards` first in its connector pipeline
        (settings: ``config.learner_config_dict["normalize_rewards"]``, see
        :func:`normalize_rewards`); its statistics are part of the learner's state (checkpoints)."""

        def build(self) -> None:
            super().build()
            kw = dict(self.config.learner_config_dict.get(NORMALIZE_REWARDS) or {})
            if kw.get("gamma") is None:
                kw["gamma"] = self.config.gamma
            self.reward_normalizer = NormalizeRewards(**kw)
            if self._learner_connector is None:
                raise ValueError("RewardNormalizingPPOLearner needs a learner connector pipeline")
            self._learner_connector.prepend(self.reward_normalizer)

        def get_state(self, components: Any = None, *, not_components: Any = None, **kwargs: Any) -> Any:
            state = super().get_state(components, not_components=not_components, **kwargs)
            if self._check_component(NORMALIZE_REWARDS, components, not_components):
                state[NORMALIZE_REWARDS] = self.reward_normalizer.get_state()
            return state

        def set_state(self, state: Any) -> None:
            super().set_state(state)
            if NORMALIZE_REWARDS in state:
                self.reward_normalizer.set_state(state[NORMALIZE_REWARDS])

    classes: dict[str, type] = {
        "NormalizeRewards": NormalizeRewards,
        "RewardNormalizingPPOLearner": RewardNormalizingPPOLearner,
    }
    for name, cls in classes.items():  # picklable by reference: skimmer.rllib.<name>
        cls.__qualname__ = name
    return classes


def __getattr__(name: str) -> type:
    """:class:`NormalizeRewards`, :class:`RewardNormalizingPPOLearner`: made (importing Ray) on first use."""
    if name in ("NormalizeRewards", "RewardNormalizingPPOLearner"):
        return _ray_classes()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def normalize_rewards(
    config: Any, *, gamma: Optional[float] = None, clip_reward: float = 10.0, epsilon: float = 1e-8
) -> Any:
    """Makes a ``PPOConfig`` (torch) train on rewards scaled as SB3's ``VecNormalize(norm_reward=True)``
    scales them (returns it, for chaining): ``learners(learner_class=RewardNormalizingPPOLearner,
    learner_config_dict={"normalize_rewards": {...}})``. ``gamma`` (default: the config's) is the
    discount of the running return, as VecNormalize's is the algorithm's in the SB3 configs."""
    settings = {"gamma": gamma, "clip_reward": float(clip_reward), "epsilon": float(epsilon)}
    return config.learners(
        learner_class=_ray_classes()["RewardNormalizingPPOLearner"], learner_config_dict={NORMALIZE_REWARDS: settings}
    )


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
