"""The hand-written controllers fly ``skimmer/Takeoff-v1`` and ``skimmer/Skim-v1`` (no learning).

``python -m skimmer.tools.demo --out runs/demo`` evaluates resonance pumping and constant maximal
lift on the same held-out seeds, prints a table, runs a grid of constant actions on both tasks,
writes ``summary.json`` and plots one take-off trajectory (``takeoff_trajectory.png`` and
``.pdf``): y(t) on a broken axis (the pumping in the ±H band below, the whole climb above) with
the contact state, and q per wingbeat. The episode shown is the median one: of the evaluated
resonance-pumping episodes, the one whose take-off time is the median (the lower middle one for
an even count; a failure ranks last), so the picture shows the usual take-off. Every episode runs through
``skimmer.rollout`` (episode k seeded ``seed + k``); the in-wingbeat trajectory is
re-integrated with ``skimmer.simulate`` from the env's own start state, q schedule and config
(``skimmer.rollout.reintegrate``; the env starts each wingbeat at stroke phase 0, so ``phi=0``).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..controllers import ActionMap, Constant, Controller, make
from ..make import action_map
from ..rollout import Trajectory, reintegrate, rollout

TAKEOFF, SKIM = "skimmer/Takeoff-v1", "skimmer/Skim-v1"


def evaluate(policy: Controller, episodes: int, seed0: int, env_id: str = TAKEOFF) -> dict[str, Any]:
    """Success rate, mean speed, median take-off time and mean effort of ``episodes`` episodes."""
    ep = rollout(env_id, policy, episodes, seed0)
    times = ep.last_break_time[ep.success]
    return {
        "episodes": episodes,
        "success_rate": float(ep.success.mean()),
        "mean_speed": float(np.mean(ep.x / ep.t)),
        "median_takeoff_ms": 1e3 * float(np.median(times)) if times.size else None,
        "median_takeoff_beats": float(np.median(times * ep.frequency)) if times.size else None,
        "mean_effort_per_episode": float(ep.effort.mean()),
    }


def plot(example: Trajectory, out: Path, rule: str) -> list[Path]:
    """``takeoff_trajectory.png`` and ``.pdf``: the example's y/H on a broken axis (the pumping in
    the meniscus band below, the whole climb above) and q per wingbeat; ``rule`` (how the example
    was chosen) goes in the title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..figures.episode import draw_height, save

    H, f = example.constants["H"], example.constants["frequency"]
    n = example.length
    tr = reintegrate(example, dense_per_beat=64)
    d = tr["dense"]
    fig, (ax_hi, ax_lo, axq) = plt.subplots(
        3, 1, figsize=(8, 6), sharex=True, gridspec_kw={"height_ratios": [1.6, 2, 1], "hspace": 0.08}
    )
    t_ms = 1e3 * d["t"]
    draw_height(ax_hi, ax_lo, t_ms, d["y"] / H, d["attached"], 1e3 * np.asarray(tr["takeoff_times"]))
    ax_lo.set_ylabel("claw height y / H\n(H = %.0f µm)" % (1e6 * H))
    ax_hi.set_ylabel("y / H (climb)")
    legs = int(example.config["physics"]["n_legs"])
    t_to = float(example.info["last_break_time"][-1])
    ax_hi.set_title(
        f"Takeoff-v1, resonance pumping ({legs} legs, {f:g} Hz): take-off at {1e3 * t_to:.1f} ms "
        f"(dotted: meniscus breaks)\nseed {example.seed}: {rule}",
        fontsize=9,
    )
    tq = 1e3 * np.arange(n + 1) / f
    axq.step(tq, np.r_[example.q, example.q[-1]], where="post", color="k")
    axq.set_ylabel("lift q = L / mg")
    axq.set_xlabel("t (ms)")
    axq.set_xlim(0, tq[-1])
    fig.subplots_adjust(left=0.11, right=0.98, top=0.9, bottom=0.09)
    return save(fig, out / "takeoff_trajectory.png")


def _q_max(am: ActionMap) -> float:
    """The largest lift the env allows at p = p_min (its action [1, -1])."""
    q, _ = am.to_qp(np.array([1.0, -1.0]))
    return float(q)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/demo", type=Path)
    ap.add_argument("--episodes", default=200, type=int)
    ap.add_argument("--seed", default=10_000, type=int, help="first evaluation seed")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    am_takeoff, am_skim = action_map(TAKEOFF), action_map(SKIM)
    p0 = float(am_takeoff.to_qp(np.array([-1.0, -1.0]))[1])  # p_min: thrust only costs on Takeoff-v1
    p_skim = float(am_skim.to_qp(np.array([-1.0, 1.0]))[1])  # p_max: the most thrust per lift
    pumping = make("resonance_pumping", TAKEOFF)
    results = {
        "resonance_pumping": evaluate(pumping, args.episodes, args.seed),
        "constant_max_lift": evaluate(Constant(_q_max(am_takeoff), p0, am_takeoff), args.episodes, args.seed),
    }
    print(f"Takeoff-v1, {args.episodes} episodes each (seeds {args.seed}..{args.seed + args.episodes - 1}):")
    print(f"{'policy':22} {'success':>8} {'median T_to (ms)':>17} {'(wingbeats)':>12} {'effort/episode':>15}")
    for name, r in results.items():
        med = r["median_takeoff_ms"]
        medb = r["median_takeoff_beats"]
        print(
            f"{name:22} {r['success_rate']:8.1%} {med if med is not None else math.nan:17.1f} "
            f"{medb if medb is not None else math.nan:12.1f} {r['mean_effort_per_episode']:15.1f}"
        )
    print(f"\nconstant actions on Takeoff-v1 (p = {p0:g}):")
    print(f"{'q':>6} {'success':>8} {'median T_to (ms)':>17}")
    grid: dict[float, dict[str, Any]] = {}
    for q in (3.0, 3.5, 3.7, 3.8, 3.9, 4.0):
        r = evaluate(Constant(q, p0, am_takeoff), args.episodes, args.seed)
        grid[q] = r
        med = r["median_takeoff_ms"]
        print(f"{q:6.2f} {r['success_rate']:8.1%} {med if med is not None else math.nan:17.1f}")
    print(f"\nconstant actions on Skim-v1 (p = {p_skim:g}), 200 wingbeats:")
    print(f"{'q':>6} {'no break':>8} {'mean speed (m/s)':>17}")
    skim: dict[float, dict[str, Any]] = {}
    for q in (2.0, 2.25, 2.5, 2.75, 3.0):
        r = evaluate(Constant(q, p_skim, am_skim), args.episodes // 2, args.seed, SKIM)
        skim[q] = {k: v for k, v in r.items() if k not in ("median_takeoff_ms", "median_takeoff_beats")}
        print(f"{q:6.2f} {r['success_rate']:8.1%} {r['mean_speed']:17.3f}")
    from ..figures.episode import median_seed, takeoff_score

    eps = rollout(TAKEOFF, pumping, args.episodes, args.seed)
    seed = median_seed(takeoff_score(eps.success, eps.last_break_time), args.seed)
    rule = f"the median take-off time of the {args.episodes} episodes above"
    example = rollout(TAKEOFF, pumping, 1, seed, record=True).trajectories
    assert example is not None
    path = plot(example[0], args.out, rule)[0]
    summary: dict[str, Any] = dict(results)
    summary["takeoff_constant_grid"] = grid
    summary["skim_constant_grid"] = skim
    summary["example"] = {"seed": seed, "rule": rule}
    summary["wall_seconds"] = time.perf_counter() - t0
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"wrote {path} and {args.out / 'summary.json'} ({summary['wall_seconds']:.1f} s)")


if __name__ == "__main__":
    main()
