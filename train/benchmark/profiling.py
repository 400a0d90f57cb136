"""Where an SB3 PPO run's time goes: cProfile of a short :func:`train.train.train` run.

    python -m train.benchmark.profiling --env skimmer/Takeoff-v1 --timesteps 61440 --json runs/profile_ppo.json

The run is the task's PPO config (train/configs/<task>_ppo.yml) cut to ``--timesteps``, evaluations
(EvalCallback) included as in a real run. The profile's time is split into:

- ``env_rust``: the native batch's ``step`` and ``reset`` (Rust, GIL released; training and
  evaluation envs);
- ``env_python``: the SB3 VecEnv adapter around it (``skimmer.sb3.SkimmerVecEnv.step_wait``: per-env
  info dicts) and SB3's VecEnv wrappers (VecNormalize, the success-info wrapper), minus the Rust time;
- ``torch_rollout``: the policy's forward passes while collecting (``policy.forward`` / ``predict``
  in ``collect_rollouts``, without the env);
- ``torch_update``: ``PPO.train`` (minibatch forward, backward, Adam);
- ``evaluation``: the EvalCallback's evaluations without their env time (``evaluate_policy``'s
  Python and forward passes);
- ``python_loop``: the rest of ``learn`` (SB3's rollout loop, buffer, callbacks, logging, saving);
- ``setup``: model and env construction, saving after ``learn``.

cProfile adds its own overhead to every Python call, so the Python shares are upper bounds; the
unprofiled wall time of the same run is reported too (``wall_unprofiled_s``, with ``--compare``).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import tempfile
import time
from pathlib import Path
from typing import Any, Optional

from train import files

__all__ = ["profile_run", "split", "main"]


Key = tuple[str, int, str]


def _find(st: pstats.Stats, file_part: str, func: str) -> list[Key]:
    return [k for k in st.stats if k[2] == func and file_part in k[0]]  # type: ignore[attr-defined]


def _cum(st: pstats.Stats, file_part: str, func: str) -> float:
    """Cumulative time of the functions ``func`` of files containing ``file_part`` (cProfile counts a
    recursive call once)."""
    return float(sum(st.stats[k][3] for k in _find(st, file_part, func)))  # type: ignore[attr-defined]


def _cum_from(st: pstats.Stats, file_part: str, func: str, caller: str) -> float:
    """Cumulative time of ``func`` in calls made by functions named ``caller``."""
    tot = 0.0
    for k in _find(st, file_part, func):
        for ck, v in st.stats[k][4].items():  # type: ignore[attr-defined]
            if ck[2] == caller:
                tot += float(v[3])
    return tot


def _builtin(st: pstats.Stats, method: str, owner: str) -> float:
    return float(
        sum(
            v[2]
            for k, v in st.stats.items()  # type: ignore[attr-defined]
            if k[0] == "~" and f"'{method}'" in k[2] and owner in k[2]
        )
    )


def split(st: pstats.Stats, total: float) -> dict[str, float]:
    """The categories of the module doc, in seconds of profiled time (they add up to ``total``)."""
    rust = _builtin(st, "step", "BatchEnv") + _builtin(st, "reset", "BatchEnv")
    env_train = _cum_from(st, "base_vec_env.py", "step", "collect_rollouts")
    env_eval = _cum_from(st, "base_vec_env.py", "step", "evaluate_policy")
    env = env_train + env_eval
    learn = _cum(st, "on_policy_algorithm.py", "learn")
    parts = {
        "env_rust": rust,
        "env_python": max(env - rust, 0.0),
        "torch_rollout": _cum(st, "common/policies.py", "forward"),  # ActorCriticPolicy.forward: rollouts only
        "torch_update": _cum(st, "ppo.py", "train"),
        "evaluation": max(_cum(st, "evaluation.py", "evaluate_policy") - env_eval, 0.0),
    }
    parts["python_loop"] = max(learn - sum(parts.values()), 0.0)
    parts["setup"] = max(total - learn, 0.0)
    parts["total"] = total
    return parts


def profile_run(env_id: str, timesteps: int, out: Path, compare: bool = False) -> dict[str, Any]:
    from train.benchmark.run import machine, versions
    from train.train import train

    kw: dict[str, Any] = {"timesteps": timesteps, "progress": False, "verbose": 0, "overrides": {"checkpoint_freq": 0}}
    res: dict[str, Any] = {"env_id": env_id, "algo": "ppo", "timesteps": timesteps, "machine": machine()}
    if compare:
        t0 = time.perf_counter()
        train(env_id, "ppo", out=out / "plain", **kw)
        res["wall_unprofiled_s"] = time.perf_counter() - t0
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    meta = train(env_id, "ppo", out=out / "profiled", **kw)
    prof.disable()
    wall = time.perf_counter() - t0
    st = pstats.Stats(prof)
    total = float(st.total_tt)  # type: ignore[attr-defined]
    parts = split(st, total)
    res.update(
        {
            "wall_profiled_s": wall,
            "profiled_total_s": total,
            "num_timesteps": meta.get("num_timesteps"),
            "seconds": parts,
            "share": {k: v / total for k, v in parts.items() if k != "total"},
        }
    )
    top = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:15]  # type: ignore[attr-defined]
    res["versions"] = versions()
    res["loadavg_end"] = machine()["loadavg"]
    res["top_tottime"] = [{"function": f"{k[0]}:{k[1]}({k[2]})", "tottime_s": v[2], "calls": v[1]} for k, v in top]
    return res


def main(argv: Optional[list[str]] = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description="cProfile of a short SB3 PPO run")
    ap.add_argument("--env", default="skimmer/Takeoff-v1")
    ap.add_argument("--timesteps", type=int, default=61440)
    ap.add_argument("--compare", action="store_true", help="also time the same run without the profiler")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        res = profile_run(args.env, args.timesteps, Path(tmp), args.compare)
    for k, v in res["seconds"].items():
        print(f"{k:18s} {v:8.2f} s" + (f"  {100 * res['share'][k]:5.1f} %" if k in res["share"] else ""))
    if args.json:
        files.write_json(args.json, res, indent=1)
    return res


if __name__ == "__main__":
    main()
