"""The main job (for now): a hand-written controller flies ``skimmer/Takeoff-v0``.

``python -m skimmer.demo --out results/demo`` evaluates resonance pumping and the best
constant action on the same held-out seeds, prints a table, writes ``summary.json`` and plots
one take-off trajectory (``takeoff_trajectory.png``): y(t) with the ±H band and the contact
state, and q per wingbeat. The in-wingbeat trajectory is re-integrated with
``skimmer.simulate`` from the env's own start state and q schedule (the env starts each
wingbeat at stroke phase 0, so ``phi=0``).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np

import skimmer  # noqa: F401  (registers the environments)
from skimmer.controllers import Constant, resonance_pumping
from skimmer.simulate import simulate

Policy = Callable[[np.ndarray], np.ndarray]


def run_episode(env: gym.Env, policy: Policy, seed: int) -> dict[str, Any]:
    obs, info = env.reset(seed=seed)
    start = dict(info)
    qs: list[float] = []
    effort = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        qs.append(info["q"])
        effort += info["effort"]
        if terminated or truncated:
            break
    return {
        "success": bool(info["success"]),
        "beats": len(qs),
        "takeoff_time": info["last_break_time"] if info["success"] else None,
        "effort": effort,
        "speed": info["x"] / info["t"],
        "start": start,
        "q": qs,
        "p": [0.0] * len(qs),
    }


def evaluate(policy: Policy, episodes: int, seed0: int, env_id: str = "skimmer/Takeoff-v0") -> dict[str, Any]:
    env = gym.make(env_id)
    eps = [run_episode(env, policy, seed0 + i) for i in range(episodes)]
    ok = [e for e in eps if e["success"]]
    times = [e["takeoff_time"] for e in ok if e["takeoff_time"] is not None]
    return {
        "episodes": episodes,
        "success_rate": len(ok) / episodes,
        "mean_speed": float(np.mean([e["speed"] for e in eps])),
        "median_takeoff_ms": 1e3 * float(np.median(times)) if times else None,
        "median_takeoff_beats": float(np.median([t * 116.0 for t in times])) if times else None,
        "mean_effort_per_episode": float(np.mean([e["effort"] for e in eps])),
        "example": eps[0],
    }


def plot(example: dict[str, Any], out: Path, rtol: float) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = skimmer.constants()
    H, f = c["H"], c["frequency"]
    s = example["start"]
    n = len(example["q"])
    tr = simulate(
        np.array(example["q"]), 0.0, n, phi=0.0, y0=s["y"], ydot0=s["ydot"], xdot0=s["xdot"],
        rtol=rtol, dense=True, dense_per_beat=64,
    )
    d = tr["dense"]
    fig, (ax, axq) = plt.subplots(2, 1, figsize=(9, 6), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    t_ms = 1e3 * d["t"]
    ax.axhspan(-1, 1, color="tab:blue", alpha=0.08, label="meniscus band ±H")
    ax.axhline(0, color="tab:blue", lw=0.8)
    y = d["y"] / H
    att = d["attached"].astype(bool)
    ax.plot(t_ms, np.where(att, y, np.nan), color="tab:blue", lw=1.2, label="attached")
    ax.plot(t_ms, np.where(~att, y, np.nan), color="tab:red", lw=1.2, label="airborne")
    for tb in tr["takeoff_times"]:
        ax.axvline(1e3 * tb, color="tab:red", ls=":", lw=0.8)
    ax.set_ylim(-1.5, 8)
    ax.set_ylabel("claw height y / H")
    ax.set_title("Takeoff-v0, resonance pumping (4 legs, 116 Hz): meniscus breaks (dotted)")
    ax.legend(loc="upper left", fontsize=8)
    tq = 1e3 * np.arange(n + 1) / f
    axq.step(tq, np.r_[example["q"], example["q"][-1]], where="post", color="k")
    axq.set_ylabel("q = L / mg")
    axq.set_xlabel("t (ms)")
    fig.tight_layout()
    path = out / "takeoff_trajectory.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/demo", type=Path)
    ap.add_argument("--episodes", default=200, type=int)
    ap.add_argument("--seed", default=10_000, type=int, help="first evaluation seed")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    results = {
        "resonance_pumping": evaluate(resonance_pumping, args.episodes, args.seed),
        "constant_max_lift": evaluate(Constant(1.0, -1.0), args.episodes, args.seed),
    }
    print(f"Takeoff-v0, {args.episodes} episodes each (seeds {args.seed}..{args.seed + args.episodes - 1}):")
    print(f"{'policy':22} {'success':>8} {'median T_to (ms)':>17} {'(wingbeats)':>12} {'effort/episode':>15}")
    for name, r in results.items():
        med = r["median_takeoff_ms"]
        medb = r["median_takeoff_beats"]
        print(
            f"{name:22} {r['success_rate']:8.1%} {med if med is not None else math.nan:17.1f} "
            f"{medb if medb is not None else math.nan:12.1f} {r['mean_effort_per_episode']:15.1f}"
        )
    # Constant actions, Takeoff-v0: p = 0 (thrust only costs), a grid of q.
    print("\nconstant actions on Takeoff-v0 (p = 0):")
    print(f"{'q':>6} {'success':>8} {'median T_to (ms)':>17}")
    grid: dict[float, dict[str, Any]] = {}
    for q in (3.0, 3.5, 3.7, 3.8, 3.9, 4.0):
        r = evaluate(Constant(q / 2.0 - 1.0, -1.0), args.episodes, args.seed)
        grid[q] = {k: v for k, v in r.items() if k != "example"}
        med = r["median_takeoff_ms"]
        print(f"{q:6.2f} {r['success_rate']:8.1%} {med if med is not None else math.nan:17.1f}")
    # Constant actions, Skim-v0: p = p_max = 2, a grid of q.
    print("\nconstant actions on Skim-v0 (p = 2), 200 wingbeats:")
    print(f"{'q':>6} {'no break':>8} {'mean speed (m/s)':>17}")
    skim: dict[float, dict[str, Any]] = {}
    for q in (2.0, 2.25, 2.5, 2.75, 3.0):
        r = evaluate(Constant(q / 2.0 - 1.0, 1.0), args.episodes // 2, args.seed, "skimmer/Skim-v0")
        skim[q] = {k: v for k, v in r.items() if k not in ("example", "median_takeoff_ms", "median_takeoff_beats")}
        print(f"{q:6.2f} {r['success_rate']:8.1%} {r['mean_speed']:17.3f}")
    rtol = float(skimmer.TakeoffEnv().config["solver"]["rtol"])
    path = plot(results["resonance_pumping"]["example"], args.out, rtol)
    summary: dict[str, Any] = {k: {kk: vv for kk, vv in v.items() if kk != "example"} for k, v in results.items()}
    summary["takeoff_constant_grid"] = grid
    summary["skim_constant_grid"] = skim
    summary["wall_seconds"] = time.perf_counter() - t0
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"wrote {path} and {args.out / 'summary.json'} ({summary['wall_seconds']:.1f} s)")


if __name__ == "__main__":
    main()
