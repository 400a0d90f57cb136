"""What produced a benchmark record: the level it ran on, the code, the suite, and its own seeds.

A record is reused on resume only while the level behaves as it did when the record was made.
:func:`level_fingerprint` hashes the level's resolved config *and* a short seeded rollout of it,
so a change of either the spec (a default, a level's noise) or the code behind it (a force term,
the integrator) gives another fingerprint, and the run is re-run; a refactor that moves nothing
keeps the records. The commit is recorded beside it (for the reader, not compared: records of
an unchanged level stay valid across commits).

:func:`run_seeds` gives every training run random streams of its own, drawn with numpy's
``SeedSequence`` from (run seed, algorithm, level): the training envs of run s used to be seeded
s … s + n_envs − 1, so runs s and s + 1 shared all but one env stream.
"""

from __future__ import annotations

import functools
import hashlib
import json
import subprocess
import zlib
from typing import Any, Optional

import numpy as np

from train import ROOT

__all__ = ["ENV_SEED_BASE", "FINGERPRINT_STEPS", "run_seeds", "level_fingerprint", "commit", "digest"]

#: Training env seeds lie in [2**62, 2**63): above every seed block the project reserves for
#: evaluation (``train.EVAL_SEED`` and the others lie below 2**32), and far from wrapping at 2**64.
ENV_SEED_BASE = 1 << 62
#: The wingbeats of each of the fingerprint's seeded episodes.
FINGERPRINT_STEPS = 24


def run_seeds(algo: str, env_id: str, seed: int) -> dict[str, int]:
    """A training run's seeds: ``model_seed`` (the learner's: torch, numpy, the action noise;
    below 2**32, as ``set_random_seed`` needs) and ``env_seed`` (training env i is seeded
    ``env_seed + i``), from ``SeedSequence(seed, spawn_key=(algorithm, level))``. The level is
    named without its version, so a re-versioned level keeps its runs' seeds."""
    from train.benchmark.run import slug

    key = (zlib.crc32(algo.encode()), zlib.crc32(slug(env_id).encode()))
    words = [int(w) for w in np.random.SeedSequence(int(seed), spawn_key=key).generate_state(3, np.uint32)]
    return {"model_seed": words[0], "env_seed": ENV_SEED_BASE | ((words[1] << 32 | words[2]) & (ENV_SEED_BASE - 1))}


def digest(value: Any) -> str:
    """sha256 of a JSON-ready value, keys sorted (the same value, the same digest)."""
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=str).encode()).hexdigest()


@functools.lru_cache(maxsize=None)
def level_fingerprint(env_id: str) -> str:
    """sha256 of ``env_id``'s resolved config and of three seeded episodes' first
    :data:`FINGERPRINT_STEPS` wingbeats (observations, rewards, ends; fixed actions spread over the
    box), exact to the bit."""
    import gymnasium as gym

    import skimmer  # noqa: F401  (registers the ids)

    env = gym.make(env_id)
    h = hashlib.sha256(json.dumps(env.unwrapped.config, sort_keys=True, default=str).encode())  # type: ignore[attr-defined]
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(FINGERPRINT_STEPS, 2)).astype(np.float32)
    for seed in (0, 1, 2):
        obs, _ = env.reset(seed=seed)
        h.update(np.asarray(obs).tobytes())
        for a in actions:
            obs, r, term, trunc, _ = env.step(a)
            h.update(np.asarray(obs).tobytes() + np.float64(r).tobytes() + bytes([term, trunc]))
            if term or trunc:
                break
    env.close()
    return h.hexdigest()


@functools.lru_cache(maxsize=None)
def commit() -> dict[str, Optional[Any]]:
    """The checkout's commit and whether its tracked files differ from it (``None``s outside a git
    checkout, e.g. an installed wheel)."""

    def git(*args: str) -> Optional[str]:
        try:
            r = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired):
            return None
        return r.stdout.strip() if r.returncode == 0 else None

    sha = git("rev-parse", "HEAD")
    if sha is None:
        return {"commit": None, "dirty": None}
    status = git("status", "--porcelain", "--untracked-files=no")
    return {"commit": sha, "dirty": None if status is None else bool(status)}
