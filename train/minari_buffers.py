"""Minari's episode buffers without its ``DataCollector`` (which needs ``jax``): one episode recorded
as the collector records it, and a dataset written from buffers a chunk at a time, as the
collector writes it. For :mod:`train.datasets`."""

from __future__ import annotations

import warnings
from itertools import islice
from typing import Any, Callable, Iterable

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from skimmer.rollout import check_step_cap, step_cap

__all__ = ["CHUNK", "Policy", "minari_module", "record_episode", "write_dataset"]

CHUNK = 100  # episodes held in memory before they are written

Policy = Callable[[NDArray[np.float32]], Any]


def minari_module() -> Any:
    """``import minari``, or an exit naming the extra that brings it."""
    try:
        import minari
    except ImportError as e:
        raise SystemExit('train.datasets needs Minari: pip install "skimmer-gym[minari]" (minari[hdf5])') from e
    return minari


def record_episode(env: gym.Env[Any, Any], policy: Policy, seed: int, episode_id: int) -> Any:
    """One episode of ``policy`` from ``env.reset(seed=seed)`` as a Minari ``EpisodeBuffer``: what
    ``minari.DataCollector(env, record_infos=True)`` records (observations and infos from the
    reset on, then every step's action, reward, termination and truncation; actions as float32),
    without the ``jax`` that the collector needs."""
    from minari.data_collector import EpisodeBuffer

    obs, info = env.reset(seed=seed)
    observations: list[NDArray[np.float32]] = [obs]
    actions: list[NDArray[np.float32]] = []
    rewards: list[float] = []
    terms: list[bool] = []
    truncs: list[bool] = []
    infos: dict[str, list[Any]] = {k: [v] for k, v in info.items()}
    env_id = env.spec.id if env.spec is not None else type(env.unwrapped).__name__
    cap = step_cap(env.unwrapped.config)  # type: ignore[attr-defined]
    while True:
        check_step_cap(env_id, len(actions) + 1, cap)
        action = np.asarray(policy(obs[None, :]), dtype=np.float32).reshape(2)
        obs, reward, terminated, truncated, info = env.step(action)
        if info.keys() != infos.keys():  # Minari needs the same keys at every step
            raise ValueError(f"info keys changed at step {len(actions)}: {sorted(info)} != {sorted(infos)}")
        observations.append(obs)
        actions.append(action)
        rewards.append(float(reward))
        terms.append(bool(terminated))
        truncs.append(bool(truncated))
        for k, v in info.items():
            infos[k].append(v)
        if terminated or truncated:
            break
    return EpisodeBuffer(
        id=episode_id,
        seed=seed,
        observations=observations,
        actions=actions,
        rewards=rewards,
        terminations=terms,
        truncations=truncs,
        infos=infos,
    )


def write_dataset(
    did: str, buffers: Iterable[Any], env: gym.Env[Any, Any], *, chunk: int = CHUNK, **metadata: Any
) -> Any:
    """The Minari dataset ``did`` of ``buffers`` (:func:`record_episode`; a generator is consumed
    ``chunk`` episodes at a time, so memory stays bounded) recorded on ``env``, written as
    ``minari.DataCollector.create_dataset`` writes it (the env's spec, also as the evaluation env,
    and per-episode reward statistics); ``metadata``: ``create_dataset_from_buffers``'s keywords."""
    minari = minari_module()
    from minari.data_collector.callbacks import EpisodeMetadataCallback

    it = iter(buffers)
    with warnings.catch_warnings():
        # no e-mail to give; no code URL while pyproject.toml names none (metadata())
        warnings.filterwarnings("ignore", message=r"`(code_permalink|author_email)` is set to None")
        ds = minari.create_dataset_from_buffers(
            dataset_id=did, buffer=list(islice(it, chunk)), env=env, eval_env=env.spec, **metadata
        )
    while more := list(islice(it, chunk)):
        ds.update_dataset_from_buffer(more)
    ds.storage.update_episode_metadata(ds.storage.apply(EpisodeMetadataCallback()))
    return ds
