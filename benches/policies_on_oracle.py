"""The committed policies closed-loop on the core's env and on the independent scipy oracle.

Run: ``.venv/bin/python benches/policies_on_oracle.py [--episodes N] [--out FILE]`` (a script,
not a test; the oracle is slow: about a second a wingbeat).

Each episode starts from the core env's seeded start state (seeds 0, 1, …); the same policy then
drives two simulations of it, each seeing only its own observations: the core's env (the v1 step
sequence at the task's rtol) and ``tests/oracle.py``'s ``OracleEnv`` (scipy DOP853, restarted at
every event, at rtol 1e-9). The action → (q, p) map is the core's (``skimmer.action_map``). In
the chaotic belt the two drift apart within tens of wingbeats, so the episodes are not compared
state by state: what must agree is what the policy achieves: Takeoff's success (airborne for
``success_beats`` wingbeats after the last break) and its wingbeat; Skim's breaks and distance.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

import skimmer  # noqa: E402
from oracle import OracleEnv  # noqa: E402
from skimmer import _core  # noqa: E402
from train.evaluate import ModelPolicy  # noqa: E402

POLICIES = {
    "skimmer/Takeoff-v1": ["results/takeoff_ppo/best_model.zip"],
    "skimmer/Skim-v1": ["results/skim_ppo/best_model.zip", "results/skim_sac/best_model.zip"],
}
ORACLE_RTOL = 1e-9


def _obs(o: np.ndarray, c: dict[str, float]) -> np.ndarray:
    """The env's observation of an oracle state [y, ẏ, ẋ, attached] (src/env/obs.rs)."""
    raw = [o[0] / c["H"], o[1] / c["ydot_scale"], o[2] / c["c_min"]]
    return np.array([*np.clip(raw, -100.0, 100.0), o[3]], dtype=np.float32)


def episode(env_id: str, policy: ModelPolicy, seed: int) -> dict[str, Any]:
    name = skimmer.env_name(env_id)
    core = _core.Env(name, {})
    cfg = core.config
    task = cfg[skimmer.task_of(env_id)]
    horizon = int(task["horizon"])
    amap = skimmer.action_map(env_id)
    c = skimmer.constants()
    obs, _ = core.reset(seed)
    s0 = core.state()
    oracle = OracleEnv(legs=int(cfg["physics"]["n_legs"]), rtol=ORACLE_RTOL)
    oracle.reset(s0["y"], s0["ydot"], s0["xdot"])
    o_obs = _obs(oracle.state(), c)
    out: dict[str, Any] = {"seed": seed}
    core_done = oracle_done = False
    period = c["period"]
    for k in range(horizon):
        if not core_done:
            obs, _, term, trunc, info = core.step(policy(obs[None])[0])
            if term or trunc:
                core_done = True
                broke = env_id.startswith("skimmer/Skim") and bool(term)  # Skim ends at a break
                out["core"] = {"beats": k + 1, "success": bool(info["success"]), "broke": broke, "x": float(info["x"])}
        if not oracle_done:
            q, p = amap.to_qp(np.asarray(policy(o_obs[None]), dtype=np.float64))
            o = oracle.step(float(q[0]), float(p[0]))
            o_obs = _obs(o, c)
            sim = oracle.sim
            assert sim is not None
            t = (k + 1) * period
            airborne = t - sim.takeoff_times[-1] if (not sim.attached and sim.takeoff_times) else 0.0
            breaks = len(sim.takeoff_times)
            if env_id.startswith("skimmer/Takeoff"):
                success = bool(airborne >= (int(task["success_beats"]) - 1e-9) * period)
                end, broke = success or k + 1 == horizon, False
            else:  # Skim: surviving the horizon on the water is its success
                broke = breaks > 0
                end = broke or k + 1 == horizon
                success = not broke
            if end:
                oracle_done = True
                out["oracle"] = {"beats": k + 1, "success": success, "broke": broke, "x": float(sim.s[0])}
        if core_done and oracle_done:
            break
    return out


def summary(eps: list[dict[str, Any]], side: str) -> dict[str, Any]:
    rows = [e[side] for e in eps]
    ok = [r for r in rows if r["success"]]
    return {
        "episodes": len(rows),
        "successes": len(ok),
        "beats_median": float(np.median([r["beats"] for r in ok])) if ok else None,
        "broke": sum(r["broke"] for r in rows),
        "x_mean_m": float(np.mean([r["x"] for r in rows])),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=40, help="Takeoff episodes per policy (Skim: a quarter)")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "bench" / "policies_on_oracle.json")
    args = ap.parse_args()
    report: list[dict[str, Any]] = []
    for env_id, paths in POLICIES.items():
        n = args.episodes if env_id.startswith("skimmer/Takeoff") else max(1, args.episodes // 4)
        for path in paths:
            policy = ModelPolicy(ROOT / path, env_id)
            eps = [episode(env_id, policy, seed) for seed in range(n)]
            row = {
                "env_id": env_id,
                "policy": path,
                "oracle_rtol": ORACLE_RTOL,
                "core": summary(eps, "core"),
                "oracle": summary(eps, "oracle"),
                "per_episode": eps,
            }
            print(json.dumps({k: v for k, v in row.items() if k != "per_episode"}), flush=True)
            report.append(row)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text(json.dumps(report, indent=1) + "\n")
    tmp.replace(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
