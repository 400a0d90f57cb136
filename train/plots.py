"""Pictures of trained policies: learning curves, a take-off, the skim speed profile, short MP4s.

    python -m train.plots            # writes runs/*.png, runs/videos/ (python -m train.promote to commit them)

Runs and models: each run folder of ``results/`` with an ``evaluations.npz`` (and the models
``<task>_ppo/best_model.zip``), where a folder of the same name in ``--out`` (``runs/``), a fresh
run, takes the committed one's place; ``--runs``, ``--takeoff-model``, ``--skim-model`` choose
others. Every episode runs through ``skimmer.rollout`` (recorded), with the env's constants and
config (legs, frequency, c_min, action limits) read from the env.

- ``learning_curves.png``: EvalCallback's ``evaluations.npz`` of each run (mean return ± std and
  success rate on the 1 000 000+ seeds against timesteps), with the baselines' mean return on
  the same seeds as horizontal lines.
- ``takeoff_trajectory.png``: one Takeoff-v1 episode (seed 2 000 000) of the trained policy, the
  feedback baseline (resonance pumping) and the best constant action: y(t)/H with the ±H band
  and the contact state (blue attached, red airborne, dotted lines at meniscus breaks), q and p
  per wingbeat. The in-wingbeat trajectory is re-integrated with ``skimmer.simulate`` from the
  env's start state and applied (q, p) schedule (``phi=0``: each env step starts a downstroke;
  the env's rtol), as ``skimmer.demo`` does; the largest deviation from the env's own states at
  the wingbeat boundaries is printed.
- ``skim_speed_profile.png``: one Skim-v1 episode of the trained policy, the feedback baseline
  and the best constant: ẋ(t) (dense) and the mean speed of each wingbeat against c_min, y/H,
  and q, p per wingbeat.
- ``videos/<run>-episode-0.mp4``: the env's side view (``skimmer.render``, what
  ``render_mode="rgb_array"`` draws) of the recorded episode, one frame at the reset and one per
  wingbeat (the stroke phase is 0 at every step), the gauges scaled to the env's action limits;
  written with moviepy as ``gymnasium.wrappers.RecordVideo`` does.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np

from skimmer.render import render_side_view, state_of
from skimmer.rollout import Trajectory, reintegrate, rollout
from train import BODY_LENGTH, EVAL_CALLBACK_SEED, EVAL_SEED, RESULTS, RUNS, task_of
from train.baselines import make as make_baseline
from train.evaluate import ModelPolicy

COLORS = {"attached": "tab:blue", "airborne": "tab:red"}


def _mpl() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def run_episode(env_id: str, policy: Callable[[np.ndarray], Any], seed: int) -> Trajectory:
    """One recorded episode (seeded ``seed``) through the shared rollout."""
    ep = rollout(env_id, policy, 1, seed, record=True)
    assert ep.trajectories is not None
    return ep.trajectories[0]


def _policies(task: str, model: Optional[Path]) -> list[tuple[str, Any]]:
    env_id = "skimmer/Takeoff-v1" if task == "takeoff" else "skimmer/Skim-v1"
    pols: list[tuple[str, Any]] = []
    if model is not None and Path(model).exists():
        pols.append((f"trained ({Path(model).parent.name})", ModelPolicy(model, env_id)))
    fb = "resonance pumping" if task == "takeoff" else "damped skimming"
    pols.append((f"feedback: {fb}", make_baseline("feedback", env_id)))
    c = make_baseline("constant", env_id)
    pols.append((f"best constant q={getattr(c, 'q', 0.0):g}, p={getattr(c, 'p', 0.0):g}", c))
    return pols


def _report(task: str, name: str, ep: Trajectory, tr: dict[str, Any]) -> None:
    print(
        f"{task} {name}: {ep.length} wingbeats, re-integration vs env max |dy| = {tr['max_dev_H']:.1e} H"
        + (" (per wingbeat)" if tr["piecewise"] else "")
    )


def _env_line(ep: Trajectory) -> str:
    ph = ep.config["physics"]
    return f"{int(ph['n_legs'])} legs, {float(ph['frequency']):g} Hz"


def plot_takeoff(model: Optional[Path], out: Path, seed: int = EVAL_SEED) -> Path:
    plt = _mpl()
    env_id = "skimmer/Takeoff-v1"
    pols = _policies("takeoff", model)
    fig, axes = plt.subplots(
        3,
        len(pols),
        figsize=(4.6 * len(pols), 6.5),
        sharey="row",
        gridspec_kw={"height_ratios": [3, 1, 1]},
        squeeze=False,
    )
    ep = None
    for j, (name, pol) in enumerate(pols):
        ep = run_episode(env_id, pol, seed)
        tr = reintegrate(ep)
        _report("takeoff", name, ep, tr)
        H, f = ep.constants["H"], ep.constants["frequency"]
        d = tr["dense"]
        t_ms, y, att = 1e3 * d["t"], d["y"] / H, d["attached"].astype(bool)
        ax = axes[0, j]
        ax.axhspan(-1, 1, color="tab:blue", alpha=0.08, label="meniscus band ±H")
        ax.axhline(0, color="tab:blue", lw=0.6)
        ax.plot(t_ms, np.where(att, y, np.nan), color=COLORS["attached"], lw=1.1, label="attached")
        ax.plot(t_ms, np.where(~att, y, np.nan), color=COLORS["airborne"], lw=1.1, label="airborne")
        for tb in tr["takeoff_times"]:
            ax.axvline(1e3 * tb, color="tab:red", ls=":", lw=0.8)
        t_to = float(ep.info["last_break_time"][-1])
        ok = bool(ep.info["success"][-1]) and np.isfinite(t_to)
        res = f"take-off {1e3 * t_to:.1f} ms" if ok else "no take-off"
        ax.set_title(f"{name}\n{res}, effort {float(np.sum(ep.info['effort'])):.1f}", fontsize=9)
        ax.set_ylim(-1.5, 10)
        if j == 0:
            ax.set_ylabel("claw height y / H")
            ax.legend(loc="upper left", fontsize=7)
        tq = 1e3 * np.arange(ep.length + 1) / f
        axes[1, j].step(tq, np.r_[ep.q, ep.q[-1]], where="post", color="k")
        axes[2, j].step(tq, np.r_[ep.p, ep.p[-1]], where="post", color="tab:green")
        axes[2, j].set_xlabel("t (ms)")
        for a in axes[:, j]:
            a.set_xlim(0, tq[-1])
    assert ep is not None
    lim = ep.config["action"]
    axes[1, 0].set_ylabel("q = L / mg")
    axes[2, 0].set_ylabel("p = T / L")
    axes[1, 0].set_ylim(lim["q_min"] - 0.05 * (lim["q_max"] - lim["q_min"]), lim["q_max"] * 1.05)
    axes[2, 0].set_ylim(lim["p_min"] - 0.05 * (lim["p_max"] - lim["p_min"]), lim["p_max"] * 1.05)
    fig.suptitle(
        f"Takeoff-v1, seed {seed} ({_env_line(ep)}; re-integrated with skimmer.simulate; dotted: meniscus breaks)",
        fontsize=10,
    )
    fig.tight_layout()
    path = out / "takeoff_trajectory.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_skim(model: Optional[Path], out: Path, seed: int = EVAL_SEED) -> Path:
    plt = _mpl()
    env_id = "skimmer/Skim-v1"
    pols = _policies("skim", model)
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True, gridspec_kw={"height_ratios": [2, 2, 1.2]})
    colors = ["tab:purple", "tab:orange", "tab:gray"]
    c = 0.0
    for (name, pol), col in zip(pols, colors):
        ep = run_episode(env_id, pol, seed)
        tr = reintegrate(ep, dense_per_beat=32)
        _report("skim", name, ep, tr)
        c, f, H = ep.constants["c_min"], ep.constants["frequency"], ep.constants["H"]
        d = tr["dense"]
        t_ms = 1e3 * d["t"]
        x = np.r_[ep.start["x"], ep.info["x"]]
        tb = 1e3 * np.arange(len(x)) / f
        v_beat = np.diff(x) * f
        mean_v = float(ep.info["x"][-1] / ep.info["t"][-1])
        label = f"{name}: mean {mean_v:.3f} m/s ({mean_v / BODY_LENGTH:.0f} BL/s)" + (
            "" if bool(ep.info["success"][-1]) else ", breaks"
        )
        axes[0].plot(t_ms, d["xdot"], color=col, lw=0.4, alpha=0.35)
        axes[0].step(tb, np.r_[v_beat, v_beat[-1]], where="post", color=col, lw=1.4, label=label)
        axes[1].plot(t_ms, d["y"] / H, color=col, lw=0.5)
        axes[2].step(tb, np.r_[ep.q, ep.q[-1]], where="post", color=col, lw=1.0)
        axes[2].step(tb, np.r_[ep.p, ep.p[-1]], where="post", color=col, lw=1.0, ls="--")
    axes[0].axhline(c, color="k", ls=":", lw=0.8, label=f"c_min = {c:.2f} m/s")
    axes[0].set_ylabel("ẋ (m/s); steps: wingbeat mean")
    axes[0].legend(fontsize=7, loc="lower right")
    axes[1].axhspan(-1, 1, color="tab:blue", alpha=0.08)
    axes[1].axhline(1, color="tab:red", lw=0.6, ls="--")
    axes[1].set_ylabel("y / H (break above +1)")
    axes[2].set_ylabel("q (solid), p (dashed)")
    axes[2].set_xlabel("t (ms)")
    fig.suptitle(
        f"Skim-v1, seed {seed}: speed profile (thin: in-wingbeat ẋ re-integrated with skimmer.simulate)", fontsize=10
    )
    fig.tight_layout()
    path = out / "skim_speed_profile.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_learning_curves(runs: list[Path], out: Path, baseline_episodes: int = 200) -> Optional[Path]:
    plt = _mpl()
    runs = [r for r in runs if (r / "evaluations.npz").exists()]
    if not runs:
        return None
    by_task: dict[str, list[Path]] = {}
    for r in runs:
        meta = json.loads((r / "train_meta.json").read_text()) if (r / "train_meta.json").exists() else {}
        env_id = meta.get("env_id", "skimmer/Takeoff-v1" if "takeoff" in r.name else "skimmer/Skim-v1")
        by_task.setdefault(env_id, []).append(r)
    fig, axes = plt.subplots(
        2,
        len(by_task),
        figsize=(6 * len(by_task), 6.5),
        sharex="col",
        squeeze=False,
        gridspec_kw={"height_ratios": [2, 1]},
    )
    for j, (env_id, rs) in enumerate(sorted(by_task.items(), reverse=True)):
        ax, axs = axes[0, j], axes[1, j]
        for r in rs:
            ev = np.load(r / "evaluations.npz")
            ts, res = ev["timesteps"], ev["results"]
            m, s = res.mean(axis=1), res.std(axis=1)
            (line,) = ax.plot(ts, m, label=r.name, lw=1.5)
            ax.fill_between(ts, m - s, m + s, color=line.get_color(), alpha=0.15)
            if "successes" in ev:
                axs.plot(ts, 100 * np.mean(ev["successes"], axis=1), color=line.get_color(), lw=1.5)
        n_eval = int(np.load(rs[0] / "evaluations.npz")["results"].shape[1])
        for name, ls in (("feedback", "--"), ("constant", ":")):
            ep = rollout(env_id, make_baseline(name, env_id), n_eval, EVAL_CALLBACK_SEED)
            ax.axhline(ep.ret.mean(), color="k", ls=ls, lw=1, label=f"{name} baseline ({ep.ret.mean():.1f})")
            axs.axhline(100 * ep.success.mean(), color="k", ls=ls, lw=1)
        ax.set_title(f"{env_id}: evaluation on seeds {EVAL_CALLBACK_SEED}+ ({n_eval} episodes)", fontsize=10)
        ax.set_ylabel("mean episode return (± std)")
        lo = min(float(np.load(r / "evaluations.npz")["results"].mean(axis=1).min()) for r in rs)
        ax.set_ylim(bottom=min(lo, ax.get_ylim()[0]) if lo < 0 else None)
        ax.legend(fontsize=7, loc="lower right")
        axs.set_ylabel("success %" if task_of(env_id) == "takeoff" else "no break %")
        axs.set_xlabel("timesteps")
        axs.set_ylim(min(axs.get_ylim()[0], 90), 101)
    fig.tight_layout()
    path = out / "learning_curves.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def video_frames(ep: Trajectory, width: int = 480, height: int = 320) -> list[np.ndarray]:
    """The env's side view at the reset and after every wingbeat of a recorded episode."""
    qs, ps = np.r_[0.0, ep.q], np.r_[0.0, ep.p]  # the last applied action (none at the reset)
    return [
        render_side_view(state_of(st, ep.constants, qs[k], ps[k], ep.config["action"]), width, height)
        for k, st in enumerate(ep.states())
    ]


def record_video(
    env_id: str, policy: Callable[[np.ndarray], Any], folder: Path, prefix: str, seed: int = EVAL_SEED, fps: int = 10
) -> list[Path]:
    """``<folder>/<prefix>-episode-0.mp4``: one recorded episode (seeded ``seed``) as a video."""
    from moviepy.video.io.ImageSequenceClip import ImageSequenceClip  # type: ignore[import-untyped]

    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{prefix}-episode-0.mp4"
    clip = ImageSequenceClip(video_frames(run_episode(env_id, policy, seed)), fps=fps)
    clip.write_videofile(str(path), logger=None)
    clip.close()
    return [path]


def newest(name: str, out: Path, file: str = "") -> Path:
    """``out/name`` (a fresh run) if it exists, else the committed ``results/name``."""
    fresh = out / name
    return fresh if (fresh / file).exists() else RESULTS / name


def main(argv: Optional[list[str]] = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", "--results", dest="out", type=Path, default=RUNS, help="output folder (default runs/)")
    ap.add_argument(
        "--takeoff-model",
        type=Path,
        default=None,
        help="default: <out>/takeoff_ppo/best_model.zip if it exists, else results/takeoff_ppo/…",
    )
    ap.add_argument("--skim-model", type=Path, default=None, help="default: as --takeoff-model, skim_ppo")
    ap.add_argument(
        "--runs",
        type=Path,
        nargs="*",
        default=None,
        help="run folders with evaluations.npz (default: those of results/, each replaced by <out>/<name>)",
    )
    ap.add_argument("--seed", type=int, default=EVAL_SEED)
    ap.add_argument("--no-video", action="store_true")
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    takeoff = args.takeoff_model or newest("takeoff_ppo", out, "best_model.zip") / "best_model.zip"
    skim = args.skim_model or newest("skim_ppo", out, "best_model.zip") / "best_model.zip"
    runs = (
        args.runs
        if args.runs is not None
        else [newest(p.parent.name, out, "evaluations.npz") for p in sorted(RESULTS.glob("*/evaluations.npz"))]
    )
    written = [plot_learning_curves(runs, out), plot_takeoff(takeoff, out, args.seed), plot_skim(skim, out, args.seed)]
    if not args.no_video:
        for env_id, model, fps in (("skimmer/Takeoff-v1", takeoff, 10), ("skimmer/Skim-v1", skim, 30)):
            if model.exists():
                written += record_video(
                    env_id, ModelPolicy(model, env_id), out / "videos", model.parent.name, args.seed, fps
                )
    for p in written:
        if p is not None:
            print(f"wrote {p}")


if __name__ == "__main__":
    main()
