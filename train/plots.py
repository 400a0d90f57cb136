"""Pictures of trained policies: learning curves, a take-off, the skim speed profile, short MP4s.

    python -m train.plots            # reads results/{takeoff_ppo,skim_ppo,skim_sac}/, writes results/*.png, results/videos/

- ``learning_curves.png``: EvalCallback's ``evaluations.npz`` of each run (mean return ± std and
  success rate on the 1 000 000+ seeds against timesteps), with the baselines' mean return on
  the same seeds as horizontal lines.
- ``takeoff_trajectory.png``: one Takeoff-v0 episode (seed 2 000 000) of the trained policy, the
  feedback baseline (resonance pumping) and the best constant action: y(t)/H with the ±H band
  and the contact state (blue attached, red airborne, dotted lines at meniscus breaks), q and p
  per wingbeat. The in-wingbeat trajectory is re-integrated with ``skimmer.simulate`` from the
  env's start state and applied (q, p) schedule (``phi=0``: each env step starts a downstroke;
  the env's rtol), as ``skimmer.demo`` does; the largest deviation from the env's own states at
  the wingbeat boundaries is printed.
- ``skim_speed_profile.png``: one Skim-v0 episode of the trained policy, the feedback baseline
  and the best constant: ẋ(t) (dense) and the mean speed of each wingbeat against c_min, y/H,
  and q, p per wingbeat.
- ``videos/<run>-episode-0.mp4``: ``gymnasium.wrappers.RecordVideo`` over
  ``render_mode="rgb_array"``, one frame per wingbeat (the stroke phase is 0 at every step).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Callable, Optional

import gymnasium as gym
import numpy as np

import skimmer
from train import EVAL_CALLBACK_SEED, EVAL_SEED, task_of
from train.baselines import make as make_baseline
from train.evaluate import ModelPolicy, rollout

COLORS = {"attached": "tab:blue", "airborne": "tab:red"}


def _mpl() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def run_episode(env_id: str, policy: Callable[[np.ndarray], np.ndarray], seed: int,
                env: Optional[gym.Env] = None) -> dict[str, Any]:
    """One episode of a single env; start state, applied (q, p) per wingbeat, infos."""
    env = env if env is not None else gym.make(env_id)
    obs, info = env.reset(seed=seed)
    start = dict(info)
    qs, ps, infos = [], [], []
    while True:
        act = np.asarray(policy(obs[None, :]))[0]
        obs, _, terminated, truncated, info = env.step(act)
        qs.append(float(info["q"]))
        ps.append(float(info["p"]))
        infos.append(dict(info))
        if terminated or truncated:
            break
    core: Any = env.unwrapped
    return {"start": start, "q": np.array(qs), "p": np.array(ps), "infos": infos,
            "config": core.config, "constants": dict(core.constants)}


def reintegrate(ep: dict[str, Any], dense_per_beat: int = 64) -> dict[str, Any]:
    """The episode re-integrated in-wingbeat with ``skimmer.simulate`` (phi = 0, env rtol).

    One run over the whole (q, p) schedule from the env's start state. In the chaotic belt the
    env's per-step restarts and one continuous run drift apart at round-off level and then
    exponentially; if the run ends more than 1e-3 H from the env's states and the claw is
    attached at every wingbeat start (Skim-v0), each wingbeat is instead re-integrated from the
    env's own state at its start (exact to the integrator tolerance, ``piecewise = True``).
    """
    cfg, s = ep["config"], ep["start"]
    ph = cfg["physics"]
    kw: dict[str, Any] = dict(legs=int(ph["n_legs"]), r=float(ph["r"]), phi=0.0, f=float(ph["frequency"]),
              rtol=float(cfg["solver"]["rtol"]), dense=True, dense_per_beat=dense_per_beat)
    H = ep["constants"]["H"]
    y_env = np.array([i["y"] for i in ep["infos"]])
    tr = skimmer.simulate(ep["q"], ep["p"], len(ep["q"]), y0=s["y"], ydot0=s["ydot"], xdot0=s["xdot"], x0=s["x"], **kw)
    tr["max_dev_H"] = float(np.max(np.abs(tr["y"][1:] - y_env)) / H)
    tr["piecewise"] = False
    starts = [s] + ep["infos"][:-1]
    if tr["max_dev_H"] > 1e-3 and all(bool(st["attached"]) for st in starts):
        f = float(ph["frequency"])
        parts = [skimmer.simulate(ep["q"][k], ep["p"][k], 1, y0=st["y"], ydot0=st["ydot"], xdot0=st["xdot"],
                                  x0=st["x"], **kw) for k, st in enumerate(starts)]
        last = len(parts) - 1  # drop each wingbeat's end sample (the next one's start) but the last's
        dense = {key: np.concatenate([p["dense"][key][: None if k == last else -1] for k, p in enumerate(parts)])
                 for key in parts[0]["dense"]}
        dense["t"] = dense["t"] + np.concatenate([np.full(len(p["dense"]["t"]) - (k != last), k / f)
                                                  for k, p in enumerate(parts)])
        y_end = np.array([p["y"][-1] for p in parts])
        tr = {"dense": dense, "takeoff_times": [k / f + t for k, p in enumerate(parts) for t in p["takeoff_times"]],
              "max_dev_H": float(np.max(np.abs(y_end - y_env)) / H), "piecewise": True}
    return tr


def _policies(task: str, model: Optional[Path]) -> list[tuple[str, Any]]:
    env_id = "skimmer/Takeoff-v0" if task == "takeoff" else "skimmer/Skim-v0"
    pols: list[tuple[str, Any]] = []
    if model is not None and Path(model).exists():
        pols.append((f"trained ({Path(model).parent.name})", ModelPolicy(model, env_id)))
    fb = "resonance pumping" if task == "takeoff" else "damped skimming"
    pols.append((f"feedback: {fb}", make_baseline("feedback", env_id)))
    c = make_baseline("constant", env_id)
    pols.append((f"best constant q={c.q:g}, p={c.p:g}", c))
    return pols


def plot_takeoff(model: Optional[Path], out: Path, seed: int = EVAL_SEED) -> Path:
    plt = _mpl()
    env_id = "skimmer/Takeoff-v0"
    pols = _policies("takeoff", model)
    fig, axes = plt.subplots(3, len(pols), figsize=(4.6 * len(pols), 6.5), sharey="row",
                             gridspec_kw={"height_ratios": [3, 1, 1]}, squeeze=False)
    for j, (name, pol) in enumerate(pols):
        ep = run_episode(env_id, pol, seed)
        tr = reintegrate(ep)
        print(f"takeoff {name}: {len(ep['q'])} wingbeats, re-integration vs env max |dy| = {tr['max_dev_H']:.1e} H"
              + (" (per wingbeat)" if tr["piecewise"] else ""))
        H, f = ep["constants"]["H"], ep["constants"]["frequency"]
        d = tr["dense"]
        t_ms, y, att = 1e3 * d["t"], d["y"] / H, d["attached"].astype(bool)
        ax = axes[0, j]
        ax.axhspan(-1, 1, color="tab:blue", alpha=0.08, label="meniscus band ±H")
        ax.axhline(0, color="tab:blue", lw=0.6)
        ax.plot(t_ms, np.where(att, y, np.nan), color=COLORS["attached"], lw=1.1, label="attached")
        ax.plot(t_ms, np.where(~att, y, np.nan), color=COLORS["airborne"], lw=1.1, label="airborne")
        for tb in tr["takeoff_times"]:
            ax.axvline(1e3 * tb, color="tab:red", ls=":", lw=0.8)
        last = ep["infos"][-1]
        t_to = last["last_break_time"]
        res = f"take-off {1e3 * t_to:.1f} ms" if last["success"] and t_to is not None else "no take-off"
        ax.set_title(f"{name}\n{res}, effort {sum(i['effort'] for i in ep['infos']):.1f}", fontsize=9)
        ax.set_ylim(-1.5, 10)
        if j == 0:
            ax.set_ylabel("claw height y / H")
            ax.legend(loc="upper left", fontsize=7)
        tq = 1e3 * np.arange(len(ep["q"]) + 1) / f
        axes[1, j].step(tq, np.r_[ep["q"], ep["q"][-1]], where="post", color="k")
        axes[2, j].step(tq, np.r_[ep["p"], ep["p"][-1]], where="post", color="tab:green")
        axes[2, j].set_xlabel("t (ms)")
        for a in axes[:, j]:
            a.set_xlim(0, tq[-1])
    axes[1, 0].set_ylabel("q = L / mg")
    axes[2, 0].set_ylabel("p = T / L")
    axes[1, 0].set_ylim(-0.2, 4.2)
    axes[2, 0].set_ylim(-0.05, 1.05)
    fig.suptitle(f"Takeoff-v0, seed {seed} (4 legs, 116 Hz; re-integrated with skimmer.simulate; dotted: meniscus breaks)",
                 fontsize=10)
    fig.tight_layout()
    path = out / "takeoff_trajectory.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_skim(model: Optional[Path], out: Path, seed: int = EVAL_SEED) -> Path:
    plt = _mpl()
    env_id = "skimmer/Skim-v0"
    pols = _policies("skim", model)
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True, gridspec_kw={"height_ratios": [2, 2, 1.2]})
    colors = ["tab:purple", "tab:orange", "tab:gray"]
    for (name, pol), col in zip(pols, colors):
        ep = run_episode(env_id, pol, seed)
        tr = reintegrate(ep, dense_per_beat=32)
        print(f"skim {name}: {len(ep['q'])} wingbeats, re-integration vs env max |dy| = {tr['max_dev_H']:.1e} H"
              + (" (per wingbeat)" if tr["piecewise"] else ""))
        c, f, H = ep["constants"]["c_min"], ep["constants"]["frequency"], ep["constants"]["H"]
        d = tr["dense"]
        t_ms = 1e3 * d["t"]
        x = np.r_[ep["start"]["x"], [i["x"] for i in ep["infos"]]]
        tb = 1e3 * np.arange(len(x)) / f
        v_beat = np.diff(x) * f
        last = ep["infos"][-1]
        mean_v = last["x"] / last["t"]
        label = f"{name}: mean {mean_v:.3f} m/s ({mean_v / 6e-3:.0f} BL/s)" + ("" if last["success"] else ", breaks")
        axes[0].plot(t_ms, d["xdot"], color=col, lw=0.4, alpha=0.35)
        axes[0].step(tb, np.r_[v_beat, v_beat[-1]], where="post", color=col, lw=1.4, label=label)
        axes[1].plot(t_ms, d["y"] / H, color=col, lw=0.5)
        axes[2].step(tb, np.r_[ep["q"], ep["q"][-1]], where="post", color=col, lw=1.0)
        axes[2].step(tb, np.r_[ep["p"], ep["p"][-1]], where="post", color=col, lw=1.0, ls="--")
    axes[0].axhline(c, color="k", ls=":", lw=0.8, label="c_min = 0.23 m/s")
    axes[0].set_ylabel("ẋ (m/s); steps: wingbeat mean")
    axes[0].legend(fontsize=7, loc="lower right")
    axes[1].axhspan(-1, 1, color="tab:blue", alpha=0.08)
    axes[1].axhline(1, color="tab:red", lw=0.6, ls="--")
    axes[1].set_ylabel("y / H (break above +1)")
    axes[2].set_ylabel("q (solid), p (dashed)")
    axes[2].set_xlabel("t (ms)")
    fig.suptitle(f"Skim-v0, seed {seed}: speed profile (thin: in-wingbeat ẋ re-integrated with skimmer.simulate)", fontsize=10)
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
        env_id = meta.get("env_id", "skimmer/Takeoff-v0" if "takeoff" in r.name else "skimmer/Skim-v0")
        by_task.setdefault(env_id, []).append(r)
    fig, axes = plt.subplots(2, len(by_task), figsize=(6 * len(by_task), 6.5), sharex="col", squeeze=False,
                             gridspec_kw={"height_ratios": [2, 1]})
    for j, (env_id, rs) in enumerate(sorted(by_task.items(), reverse=True)):
        ax, axs = axes[0, j], axes[1, j]
        for r in rs:
            ev = np.load(r / "evaluations.npz")
            ts, res = ev["timesteps"], ev["results"]
            m, s = res.mean(axis=1), res.std(axis=1)
            line, = ax.plot(ts, m, label=r.name, lw=1.5)
            ax.fill_between(ts, m - s, m + s, color=line.get_color(), alpha=0.15)
            if "successes" in ev:
                axs.plot(ts, 100 * np.mean(ev["successes"], axis=1), color=line.get_color(), lw=1.5)
        n_eval = int(np.load(rs[0] / "evaluations.npz")["results"].shape[1])
        for name, ls in (("feedback", "--"), ("constant", ":")):
            ep = rollout(env_id, make_baseline(name, env_id), n_eval, EVAL_CALLBACK_SEED)
            ax.axhline(ep["ret"].mean(), color="k", ls=ls, lw=1, label=f"{name} baseline ({ep['ret'].mean():.1f})")
            axs.axhline(100 * ep["success"].mean(), color="k", ls=ls, lw=1)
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


def record_video(env_id: str, policy: Callable[[np.ndarray], np.ndarray], folder: Path, prefix: str,
                 seed: int = EVAL_SEED, fps: int = 10) -> list[Path]:
    from gymnasium.wrappers import RecordVideo

    folder.mkdir(parents=True, exist_ok=True)
    env = RecordVideo(gym.make(env_id, render_mode="rgb_array"), str(folder), episode_trigger=lambda e: e == 0,
                      name_prefix=prefix, fps=fps)
    run_episode(env_id, policy, seed, env=env)
    env.close()  # type: ignore[no-untyped-call, unused-ignore]
    return sorted(folder.glob(f"{prefix}-episode-0.mp4"))


def main(argv: Optional[list[str]] = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--takeoff-model", type=Path, default=Path("results/takeoff_ppo/best_model.zip"))
    ap.add_argument("--skim-model", type=Path, default=Path("results/skim_ppo/best_model.zip"))
    ap.add_argument("--runs", type=Path, nargs="*", default=None, help="run folders with evaluations.npz")
    ap.add_argument("--seed", type=int, default=EVAL_SEED)
    ap.add_argument("--no-video", action="store_true")
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    out = args.results
    out.mkdir(parents=True, exist_ok=True)
    runs = args.runs if args.runs is not None else sorted(p.parent for p in out.glob("*/evaluations.npz"))
    written = [plot_learning_curves(runs, out), plot_takeoff(args.takeoff_model, out, args.seed),
               plot_skim(args.skim_model, out, args.seed)]
    if not args.no_video:
        for env_id, model, prefix, fps in (("skimmer/Takeoff-v0", args.takeoff_model, "takeoff_ppo", 10),
                                           ("skimmer/Skim-v0", args.skim_model, "skim_ppo", 30)):
            if model.exists():
                written += record_video(env_id, ModelPolicy(model, env_id), out / "videos", prefix, args.seed, fps)
    for p in written:
        if p is not None:
            print(f"wrote {p}")


if __name__ == "__main__":
    main()
