"""Pictures of trained policies: learning curves, a take-off, the skim speed profile, short MP4s.

    python -m train.plots            # writes runs/*.png, *.pdf, runs/videos/ (python -m train.promote to commit them)

Runs and models: each run folder of ``results/`` with an ``evaluations.npz`` (and the models
``<task>_ppo/best_model.zip``), where a folder of the same name in ``--out`` (``runs/``), a fresh
run, takes the committed one's place; ``--runs``, ``--takeoff-model``, ``--skim-model`` choose
others. Every episode runs through ``skimmer.rollout`` (recorded), with the env's constants and
config (legs, frequency, c_min, action limits) read from the env.

Every figure is written twice: ``<name>.png`` (150 dpi) and ``<name>.pdf`` (vector).

- ``learning_curves``: the EvalCallback's mean return (the same validation episodes, seeds
  1 000 000+, at every evaluation) against env steps, per task. Each run folder is one training
  seed (a thin line, named by algorithm and library); the benchmark's records (``--records``,
  default ``results/benchmark/runs``) add the curves over training seeds: the IQM with its 95 %
  percentile-bootstrap band where the records keep ``learning_curve``, else each algorithm's last
  evaluation during training as IQM ± 95 % interval over its seeds. The feedback and best-constant
  baselines on the same episodes are horizontal lines, their success rates in the legend; a run's
  success rate is named where it is below 100 %.
- ``takeoff_trajectory``: for the trained policy, the feedback baseline (resonance pumping) and
  the best constant action, each policy's **median episode**: of its 101 episodes seeded
  ``--seed``+ (default 2 000 000), the one whose take-off time is the median (a failure ranks
  last). y(t)/H on a broken axis (below: the pumping in the ±H band, the dip under −H included;
  above: the whole climb), the contact state (blue attached, red airborne, dotted lines at
  meniscus breaks), q and p per wingbeat. The in-wingbeat trajectory is re-integrated with
  ``skimmer.simulate`` from the env's start state and applied (q, p) schedule (``phi=0``: each
  env step starts a downstroke; the env's rtol), as ``skimmer.tools.demo`` does; the largest deviation
  from the env's own states at the wingbeat boundaries is printed.
- ``skim_speed_profile``: each policy's median Skim-v1 episode by mean speed (of 51): ẋ(t) (dense)
  and the mean speed of each wingbeat against c_min, y/H, and q, p per wingbeat.
- ``episode_<task>`` (``--env ID``, with ``--model PATH`` optional): for any registered env id,
  each policy's median episode (of 51) by the task's headline metric (``skimmer.registry``):
  y/H re-integrated, the distance x and q, p per wingbeat.
- ``videos/<run>-episode-0.mp4``: the env's side view (``skimmer.render``, what
  ``render_mode="rgb_array"`` draws) of the episode seeded ``--seed``, one frame at the reset and
  one per wingbeat (the stroke phase is 0 at every step), at :data:`FPS` for every task, the
  gauges scaled to the env's action limits; written with moviepy as
  ``gymnasium.wrappers.RecordVideo`` does.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np

from skimmer import controllers
from skimmer.figures.episode import draw_height, median_seed, save
from skimmer.registry import headline, nominal
from skimmer.render import render_side_view, state_of
from skimmer.rollout import Trajectory, reintegrate, rollout
from train import BODY_LENGTH, EVAL_SEED, RESULTS, RUNS, pyplot, task_of
from train.baselines import make as make_baseline
from train.evaluate import ModelPolicy
from train.learning_curves import load_records, plot_learning_curves

COLORS = {"attached": "tab:blue", "airborne": "tab:red"}
FPS = 15
"""Frames (wingbeats) per second of every video: 116 wingbeats are 1 s of flight, about 8 s of video."""


def run_episode(env_id: str, policy: Callable[[np.ndarray], Any], seed: int) -> Trajectory:
    """One recorded episode (seeded ``seed``) through the shared rollout."""
    ep = rollout(env_id, policy, 1, seed, record=True)
    assert ep.trajectories is not None
    return ep.trajectories[0]


def _policies(env_id: str, model: Optional[Path]) -> list[tuple[str, Any]]:
    """The trained model (if any), the task's feedback law where it has one, the best constant."""
    pols: list[tuple[str, Any]] = []
    if model is not None and Path(model).exists():
        pols.append((f"trained ({Path(model).parent.name})", ModelPolicy(model, env_id)))
    if controllers.defined_for("feedback", env_id):
        fb = make_baseline("feedback", env_id)
        pols.append((f"feedback: {str(getattr(fb, 'description', '')).split(':')[0]}", fb))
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


EXAMPLE_EPISODES = {"takeoff": 101, "skim": 51}
"""Episodes (seeds ``--seed``+) of each policy whose median one is shown (``plot_episode``: 51)."""


def median_example(env_id: str, policy: Any, seed: int, episodes: int) -> tuple[Trajectory, str]:
    """The recorded median episode of ``policy`` among ``episodes`` (seeds ``seed``+), by the
    per-episode value of the task's headline metric (take-off time on Takeoff, mean speed on
    Skim); where the metric counts successes only, a failure ranks last. And the rule, in words."""
    ep = rollout(env_id, policy, episodes, seed)
    m = headline(env_id)
    if m["over"] == "successes":
        score = np.where(ep.success, np.asarray(ep.value(m["of"]), dtype=np.float64), np.inf)
        rule = f"median of {episodes} episodes by {m['name']}, a failure last"
    else:
        score = np.asarray(ep.value(m["of"]), dtype=np.float64)
        rule = f"median of {episodes} episodes by {m['name']}"
    return run_episode(env_id, policy, median_seed(score, seed)), rule


def _limits(axes: Any, ranges: list[tuple[float, float]]) -> None:
    lo, hi = min(r[0] for r in ranges), max(r[1] for r in ranges)
    for a in axes:
        a.set_ylim(lo, hi)


def plot_takeoff(model: Optional[Path], out: Path, seed: int = EVAL_SEED) -> list[Path]:
    plt = pyplot()
    env_id = nominal()["takeoff"]
    pols = _policies(env_id, model)
    n_ep = EXAMPLE_EPISODES["takeoff"]
    fig, axes = plt.subplots(
        4,
        len(pols),
        figsize=(4.4 * len(pols), 7.2),
        gridspec_kw={"height_ratios": [1.6, 2, 0.9, 0.9], "hspace": 0.12},
        squeeze=False,
    )
    ep = None
    lo_r, hi_r = [], []
    for j, (name, pol) in enumerate(pols):
        ep, rule = median_example(env_id, pol, seed, n_ep)
        tr = reintegrate(ep)
        _report("takeoff", name, ep, tr)
        H, f = ep.constants["H"], ep.constants["frequency"]
        d = tr["dense"]
        breaks = 1e3 * np.asarray(tr["takeoff_times"])
        lo, hi = draw_height(axes[0, j], axes[1, j], 1e3 * d["t"], d["y"] / H, d["attached"], breaks, legend=j == 0)
        lo_r.append(lo)
        hi_r.append(hi)
        t_to = float(ep.info["last_break_time"][-1])
        ok = bool(ep.info["success"][-1]) and np.isfinite(t_to)
        res = f"take-off {1e3 * t_to:.1f} ms" if ok else "no take-off"
        axes[0, j].set_title(
            f"{name}\nseed {ep.seed}: {res}, effort {float(np.sum(ep.info['effort'])):.1f}", fontsize=9
        )
        tq = 1e3 * np.arange(ep.length + 1) / f
        axes[2, j].step(tq, np.r_[ep.q, ep.q[-1]], where="post", color="k")
        axes[3, j].step(tq, np.r_[ep.p, ep.p[-1]], where="post", color="tab:green")
        axes[3, j].set_xlabel("t (ms)")
        for a in axes[:, j]:
            a.set_xlim(0, tq[-1])
        for a in axes[1:3, j]:
            a.tick_params(labelbottom=False)
    assert ep is not None
    _limits(axes[0], hi_r)
    _limits(axes[1], lo_r)
    lim = ep.config["action"]
    axes[0, 0].set_ylabel("y / H (climb)")
    axes[1, 0].set_ylabel(f"claw height y / H\n(H = {1e6 * ep.constants['H']:.0f} µm)")
    axes[2, 0].set_ylabel("q = L / mg")
    axes[3, 0].set_ylabel("p = T / L")
    for row, (k0, k1) in ((2, ("q_min", "q_max")), (3, ("p_min", "p_max"))):
        span = lim[k1] - lim[k0]
        for a in axes[row]:
            a.set_ylim(lim[k0] - 0.06 * span, lim[k1] + 0.06 * span)
    fig.suptitle(
        f"Takeoff-v1 ({_env_line(ep)}): each policy's median episode ({rule}, seeds {seed}+)\n"
        "re-integrated with skimmer.simulate; dotted: meniscus breaks",
        fontsize=10,
    )
    fig.subplots_adjust(left=0.07, right=0.99, top=0.86, bottom=0.07, wspace=0.22)
    return save(fig, out / "takeoff_trajectory.png")


def plot_skim(model: Optional[Path], out: Path, seed: int = EVAL_SEED) -> list[Path]:
    plt = pyplot()
    env_id = nominal()["skim"]
    pols = _policies(env_id, model)
    n_ep = EXAMPLE_EPISODES["skim"]
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True, gridspec_kw={"height_ratios": [2, 2, 1.2]})
    colors = ["tab:purple", "tab:orange", "tab:gray"]
    c = 0.0
    rule = ""
    y_all: list[float] = []
    for (name, pol), col in zip(pols, colors):
        ep, rule = median_example(env_id, pol, seed, n_ep)
        tr = reintegrate(ep, dense_per_beat=32)
        _report("skim", name, ep, tr)
        c, f, H = ep.constants["c_min"], ep.constants["frequency"], ep.constants["H"]
        d = tr["dense"]
        t_ms = 1e3 * d["t"]
        x = np.r_[ep.start["x"], ep.info["x"]]
        tb = 1e3 * np.arange(len(x)) / f
        v_beat = np.diff(x) * f
        mean_v = float(ep.info["x"][-1] / ep.info["t"][-1])
        label = f"{name}, seed {ep.seed}: mean {mean_v:.3f} m/s ({mean_v / BODY_LENGTH:.0f} BL/s)" + (
            "" if bool(ep.info["success"][-1]) else f", breaks at {1e3 * float(ep.info['t'][-1]):.0f} ms"
        )
        axes[0].plot(t_ms, d["xdot"], color=col, lw=0.4, alpha=0.35)
        axes[0].step(tb, np.r_[v_beat, v_beat[-1]], where="post", color=col, lw=1.4, label=label)
        axes[1].plot(t_ms, d["y"] / H, color=col, lw=0.5)
        y_all += [float(np.min(d["y"] / H)), float(np.max(d["y"] / H))]
        axes[2].step(tb, np.r_[ep.q, ep.q[-1]], where="post", color=col, lw=1.0)
        axes[2].step(tb, np.r_[ep.p, ep.p[-1]], where="post", color=col, lw=1.0, ls="--")
    axes[0].axhline(c, color="k", ls=":", lw=0.8, label=f"c_min = {c:.2f} m/s (wave drag below)")
    axes[0].set_ylabel("speed ẋ (m/s)\nsteps: wingbeat mean")
    axes[0].legend(fontsize=7, loc="lower right")
    axes[1].axhspan(-1, 1, color="tab:blue", alpha=0.08)
    axes[1].axhline(1, color="tab:red", lw=0.6, ls="--")
    span = max(y_all + [1.0]) - min(y_all + [-1.0])
    axes[1].set_ylim(min(y_all + [-1.0]) - 0.05 * span, max(y_all + [1.0]) + 0.05 * span)
    axes[1].set_ylabel("claw height y / H\n(break above +1)")
    axes[2].set_ylabel("q = L / mg (solid)\np = T / L (dashed)")
    axes[2].set_xlabel("t (ms)")
    fig.suptitle(
        f"Skim-v1: each policy's median episode ({rule}, seeds {seed}+)\n"
        "thin: in-wingbeat ẋ re-integrated with skimmer.simulate",
        fontsize=10,
    )
    fig.tight_layout()
    return save(fig, out / "skim_speed_profile.png")


def plot_episode(env_id: str, model: Optional[Path], out: Path, seed: int = EVAL_SEED) -> list[Path]:
    """``episode_<task>.png``, for any registered env id: each policy's median episode (by the
    task's headline metric, :func:`median_example`): y/H (dense, re-integrated), the distance x and
    q, p per wingbeat against t."""
    plt = pyplot()
    pols = _policies(env_id, model)
    n_ep = EXAMPLE_EPISODES.get(task_of(env_id), 51)
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.0), sharex=True, gridspec_kw={"height_ratios": [2, 1.2, 1.2]})
    colors = ["tab:purple", "tab:orange", "tab:gray", "tab:green"]
    rule, ep = "", None
    for (name, pol), col in zip(pols, colors):
        ep, rule = median_example(env_id, pol, seed, n_ep)
        tr = reintegrate(ep, dense_per_beat=32)
        _report(task_of(env_id), name, ep, tr)
        d, H, f = tr["dense"], ep.constants["H"], ep.constants["frequency"]
        tb = 1e3 * np.arange(ep.length + 1) / f
        axes[0].plot(
            1e3 * d["t"], d["y"] / H, color=col, lw=0.8, label=f"{name}, seed {ep.seed}, return {ep.rewards.sum():.2f}"
        )
        axes[1].plot(tb, 1e3 * np.r_[ep.start["x"], ep.info["x"]], color=col, lw=1.0)
        axes[2].step(tb, np.r_[ep.q, ep.q[-1]], where="post", color=col, lw=1.0)
        axes[2].step(tb, np.r_[ep.p, ep.p[-1]], where="post", color=col, lw=1.0, ls="--")
    assert ep is not None
    axes[0].axhspan(-1, 1, color="tab:blue", alpha=0.08, label="meniscus band ±H")
    axes[0].set_ylabel("claw height y / H")
    axes[0].legend(fontsize=7, loc="best")
    axes[1].set_ylabel("distance x (mm)")
    axes[2].set_ylabel("q = L / mg (solid)\np = T / L (dashed)")
    axes[2].set_xlabel("t (ms)")
    fig.suptitle(f"{env_id} ({_env_line(ep)}): each policy's median episode\n({rule}, seeds {seed}+)", fontsize=10)
    fig.tight_layout()
    return save(fig, out / f"episode_{task_of(env_id)}.png")


def video_frames(ep: Trajectory, width: int = 480, height: int = 320) -> list[np.ndarray]:
    """The env's side view at the reset and after every wingbeat of a recorded episode."""
    qs, ps = np.r_[0.0, ep.q], np.r_[0.0, ep.p]  # the last applied action (none at the reset)
    return [
        render_side_view(state_of(st, ep.constants, qs[k], ps[k], ep.config["action"]), width, height)
        for k, st in enumerate(ep.states())
    ]


def record_video(
    env_id: str, policy: Callable[[np.ndarray], Any], folder: Path, prefix: str, seed: int = EVAL_SEED, fps: int = FPS
) -> list[Path]:
    """``<folder>/<prefix>-episode-0.mp4``: one recorded episode (seeded ``seed``) as a video, one
    frame per wingbeat at ``fps`` (the same for every task)."""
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
    ap.add_argument(
        "--records",
        type=Path,
        default=RESULTS / "benchmark" / "runs",
        help="benchmark records (*.json) for the curves over training seeds (default results/benchmark/runs)",
    )
    ap.add_argument("--seed", type=int, default=EVAL_SEED, help="first seed of the episodes whose median is shown")
    ap.add_argument("--no-video", action="store_true")
    ap.add_argument(
        "--env",
        default=None,
        help="only this env id: the generic episode figure (episode_<task>.png) and its video",
    )
    ap.add_argument("--model", type=Path, default=None, help="with --env: a saved model to show beside the baselines")
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    if args.env is not None:
        paths = plot_episode(args.env, args.model, out, args.seed)
        if not args.no_video and args.model is not None and args.model.exists():
            paths += record_video(
                args.env, ModelPolicy(args.model, args.env), out / "videos", args.model.parent.name, args.seed
            )
        for p in paths:
            print(f"wrote {p}")
        return
    takeoff = args.takeoff_model or newest("takeoff_ppo", out, "best_model.zip") / "best_model.zip"
    skim = args.skim_model or newest("skim_ppo", out, "best_model.zip") / "best_model.zip"
    runs = (
        args.runs
        if args.runs is not None
        else [newest(p.parent.name, out, "evaluations.npz") for p in sorted(RESULTS.glob("*/evaluations.npz"))]
    )
    records = load_records(args.records) if args.records is not None and args.records.is_dir() else []
    written: list[Path] = []
    written += plot_learning_curves(runs, out, records) or []
    written += plot_takeoff(takeoff, out, args.seed)
    written += plot_skim(skim, out, args.seed)
    if not args.no_video:
        for env_id, model in ((nominal()["takeoff"], takeoff), (nominal()["skim"], skim)):
            if model.exists():
                written += record_video(
                    env_id, ModelPolicy(model, env_id), out / "videos", model.parent.name, args.seed
                )
    for p in written:
        if p is not None:
            print(f"wrote {p}")


if __name__ == "__main__":
    main()
