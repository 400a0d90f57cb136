"""The golden file: seeded episodes, batch steps and open-loop arrays, bit for bit.

``python tests/golden.py`` records ``tests/data/golden.json`` from the build it runs on;
``tests/test_golden.py`` replays the same calls and requires every recorded value to come back
exactly. A refactor must reproduce it; a change that is meant to move trajectories regenerates
it in a commit of its own that says why.

Floats are stored as ``float.hex`` strings (exact, NaN and inf included); None stays None.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import skimmer

PATH = Path(__file__).parent / "data" / "golden.json"
IDS = ("skimmer/Takeoff-v1", "skimmer/Skim-v1")
#: every registered level (an id of its own beyond the two plain tasks)
LEVELS = tuple(sorted(k for k in gym.registry if k.startswith("skimmer/") and k not in IDS))


def enc(v: Any) -> Any:
    """A JSON-safe, exact encoding of scalars, arrays, lists and dicts."""
    if isinstance(v, dict):
        return {str(k): enc(x) for k, x in sorted(v.items())}
    if isinstance(v, np.ndarray):
        return [enc(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [enc(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v).hex()
    if v is None:
        return None
    raise TypeError(f"cannot encode {type(v)}")


def _actions(seed: int, n: int) -> np.ndarray:
    """Actions spread over the whole box (the chaotic interior included)."""
    return np.random.default_rng(seed).uniform(-1.0, 1.0, size=(n, 2)).astype(np.float32)


def episodes() -> dict[str, Any]:
    out: dict[str, Any] = {}
    for env_id in IDS:
        for seed in (0, 1, 2):
            env = gym.make(env_id)
            obs, info = env.reset(seed=seed)
            rec: dict[str, Any] = {"reset_obs": enc(obs), "reset_info": enc(info), "steps": []}
            for a in _actions(100 + seed, 60):
                obs, r, term, trunc, info = env.step(a)
                rec["steps"].append(
                    enc({"obs": obs, "reward": r, "terminated": term, "truncated": trunc, "info": info})
                )
                if term or trunc:
                    break
            # the second episode continues the env's own random stream
            obs, info = env.reset()
            rec["second_reset_obs"] = enc(obs)
            out[f"{env_id}/seed{seed}"] = rec
    return out


def batches() -> dict[str, Any]:
    out: dict[str, Any] = {}
    for env_id in IDS:
        for threads in (1, 2):
            vec = skimmer.make_vec(env_id, 8, seed=3, threads=threads)
            obs, info = vec.reset()
            rec: dict[str, Any] = {
                "reset_obs": enc(obs),
                "reset_info": enc({k: v for k, v in info.items() if not k.startswith("_")}),
                "steps": [],
            }
            acts = np.random.default_rng(7).uniform(-1.0, 1.0, size=(40, 8, 2)).astype(np.float32)
            for a in acts:
                obs, r, term, trunc, info = vec.step(a)
                keys = {k: v for k, v in info.items() if not k.startswith("_")}
                rec["steps"].append(
                    enc({"obs": obs, "reward": r, "terminated": term, "truncated": trunc, "info": keys})
                )
            out[f"{env_id}/threads{threads}"] = rec
    return out


def levels() -> dict[str, Any]:
    """One seeded episode of every level (cut at 40 wingbeats), and the next, unseeded, start."""
    out: dict[str, Any] = {}
    for env_id in LEVELS:
        env = gym.make(env_id)
        obs, info = env.reset(seed=5)
        rec: dict[str, Any] = {"reset_obs": enc(obs), "reset_info": enc(info), "steps": []}
        for a in _actions(200, 40):
            obs, r, term, trunc, info = env.step(a)
            rec["steps"].append(enc({"obs": obs, "reward": r, "terminated": term, "truncated": trunc, "info": info}))
            if term or trunc:
                break
        obs, info = env.reset()
        rec["second_reset_obs"] = enc(obs)
        out[env_id] = rec
    return out


def sb3() -> dict[str, Any]:
    """The SB3 VecEnv over a short horizon, so that its autoreset, terminal observations and
    episode statistics are in it (but the statistics' wall-clock time ``t``)."""
    out: dict[str, Any] = {}
    for env_id in IDS:
        vec = skimmer.make_vec(env_id, 4, seed=3, backend="sb3", horizon=12)
        rec: dict[str, Any] = {"reset_obs": enc(vec.reset()), "steps": []}
        for a in np.random.default_rng(11).uniform(-1.0, 1.0, size=(30, 4, 2)).astype(np.float32):
            obs, r, done, infos = vec.step(a)
            for info in infos:
                if "episode" in info:
                    info["episode"] = {k: v for k, v in info["episode"].items() if k != "t"}
            rec["steps"].append(enc({"obs": obs, "reward": r, "done": done, "infos": infos}))
        out[env_id] = rec
    return out


def open_loop() -> dict[str, Any]:
    cases: dict[str, Any] = {
        "chaotic_q1.5": skimmer.simulate(1.5, 1.0, 40),
        "chaotic_q2.5_2legs_dense": skimmer.simulate(2.5, 0.5, 30, legs=2, dense=True, dense_per_beat=8),
        "takeoff_q6.5": skimmer.simulate(6.5, 1.0, 12, rtol=1e-8),
        "symmetric_sigma": skimmer.simulate(1.2, 0.3, 20, meniscus="symmetric", params={"sigma": 0.06}),
        "schedule": skimmer.simulate(
            np.linspace(0.5, 3.0, 25), np.linspace(0.0, 2.0, 25), 25, y0=-1e-4, ydot0=0.01, xdot0=0.2
        ),
        "wetted": skimmer.simulate(7.0, 0.0, 10, wetted=True),
    }
    out = {k: enc({kk: vv for kk, vv in v.items()}) for k, v in cases.items()}
    sb = skimmer.simulate_batch(np.array([0.8, 1.5, 2.2, 3.0]), 1.0, 15, f=np.array([116.0, 100.0, 80.0, 60.0]))
    out["batch"] = enc(sb)
    ly = skimmer.lyapunov(np.array([0.9, 1.5, 2.0]), transient=20, beats=40, rtol=1e-8)
    out["lyapunov"] = enc(ly)
    return out


#: the golden file's parts, each recorded by its function
PARTS = {"episodes": episodes, "batches": batches, "simulate": open_loop, "levels": levels, "sb3": sb3}


def record() -> dict[str, Any]:
    return {part: make() for part, make in PARTS.items()}


def main() -> None:
    data = record()
    PATH.parent.mkdir(parents=True, exist_ok=True)
    PATH.write_text(json.dumps(data, sort_keys=True, separators=(",", ":")) + "\n")
    print(f"wrote {PATH} ({PATH.stat().st_size / 1e6:.2f} MB)", file=sys.stderr)


if __name__ == "__main__":
    main()
