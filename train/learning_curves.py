"""The learning curves of ``python -m train.plots`` (see its doc): the EvalCallback's mean return
against env steps per task, each run folder one training seed, and from the benchmark's records
the IQM over training seeds with its 95 % bootstrap band; the baselines as horizontal lines."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Optional

import numpy as np

from skimmer import controllers
from skimmer.figures.episode import save
from skimmer.registry import nominal, task_of
from skimmer.rollout import rollout
from train import EVAL_CALLBACK_SEED, pyplot
from train.baselines import make as make_baseline

ALGO_NAMES = {"ppo": "PPO (SB3)", "sac": "SAC (SB3)", "td3": "TD3 (SB3)", "rllib_ppo": "PPO (RLlib)"}
ALGO_NAMES["recurrent_ppo"] = "RecurrentPPO (SB3)"
ALGO_COLORS = {
    "PPO (SB3)": "tab:blue",
    "PPO (RLlib)": "tab:orange",
    "SAC (SB3)": "tab:green",
    "TD3 (SB3)": "tab:purple",
}
ALGO_COLORS["RecurrentPPO (SB3)"] = "tab:brown"


def _iqm(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """The interquartile mean along ``axis`` (the mean of the middle 50 %)."""
    from scipy.stats import trim_mean  # type: ignore[import-untyped]

    return np.asarray(trim_mean(x, 0.25, axis=axis))


def seed_band(values: np.ndarray, reps: int = 2000, rng_seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """IQM over training seeds (rows) at each evaluation (columns), and its 95 % percentile
    bootstrap interval (seeds resampled with replacement)."""
    v = np.asarray(values, dtype=np.float64)
    rng = np.random.default_rng(rng_seed)
    idx = rng.integers(0, v.shape[0], size=(reps, v.shape[0]))
    boots = _iqm(v[idx], axis=1)  # (reps, evaluations)
    return _iqm(v, axis=0), np.percentile(boots, 2.5, axis=0), np.percentile(boots, 97.5, axis=0)


def benchmark_curves(records: list[dict[str, Any]], task: str) -> dict[str, dict[str, Any]]:
    """Per algorithm, the benchmark runs of the nominal ``task`` (not its levels): the learning
    curves over seeds where the records keep them (``learning_curve``), else the last evaluation
    during training of each seed (``evaluations_during_training``)."""
    out: dict[str, dict[str, Any]] = {}
    for r in records:
        # another task, or a level of it (skimmer/Takeoff-Noisy-v1); any version of the task's own id
        if r.get("task") != task or str(r.get("level", "")).rpartition("-v")[0] != nominal()[task].rpartition("-v")[0]:
            continue
        d = out.setdefault(r["algo"], {"curves": [], "last": [], "seeds": [], "levels": set()})
        d["seeds"].append(int(r["seed"]))
        d["levels"].add(str(r["level"]))
        if r.get("learning_curve"):
            d["curves"].append(r["learning_curve"])
        last = (r.get("evaluations_during_training") or {}).get("last")
        if last:
            d["last"].append((int(last["timesteps"]), float(last["mean_return"])))
    return out


def load_records(folder: Path) -> list[dict[str, Any]]:
    return [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))]


def _run_label(r: Path) -> tuple[str, str, int]:
    meta = json.loads((r / "train_meta.json").read_text()) if (r / "train_meta.json").exists() else {}
    # a run without train_meta.json (older runs): the task its folder is named after, <task>_<algo>
    env_id = meta.get("env_id") or next((i for t, i in nominal().items() if r.name.startswith(t + "_")), "")
    algo = str(meta.get("algo", "rllib_ppo" if "rllib" in r.name else r.name.split("_", 1)[-1]))
    return env_id, ALGO_NAMES.get(algo, algo), int(meta.get("seed", 0))


def plot_learning_curves(
    runs: list[Path], out: Path, records: Optional[list[dict[str, Any]]] = None, reps: int = 2000
) -> Optional[list[Path]]:
    """Per task: the EvalCallback's mean return against env steps. Runs (each one training seed,
    a thin line) and, from the benchmark ``records``, the IQM over training seeds with its 95 %
    bootstrap band where the records keep curves, else each algorithm's last evaluation during
    training as IQM ± 95 % interval over its seeds (a point with an error bar). The success rate
    goes in the legend where it is 100 % at every evaluation, else in a panel below."""
    plt = pyplot()
    runs = [r for r in runs if (r / "evaluations.npz").exists()]
    records = records or []
    if not runs and not records:
        return None
    by_task: dict[str, list[tuple[Path, str, int, str]]] = {t: [] for t in nominal()}
    for r in runs:
        env_id, label, s = _run_label(r)
        if env_id:
            by_task[task_of(env_id)].append((r, label, s, env_id))
    tasks = [t for t in nominal() if by_task[t] or benchmark_curves(records, t)]
    fig, axes = plt.subplots(1, len(tasks), figsize=(6.2 * len(tasks), 4.8), squeeze=False)
    for j, task in enumerate(tasks):
        ax = axes[0, j]
        env_id = nominal()[task]
        trained_on = sorted({e for *_, e in by_task[task]})
        all_ok, n_eval = True, 0
        for r, label, s, _ in by_task[task]:
            ev = np.load(r / "evaluations.npz")
            ts, res = ev["timesteps"], ev["results"]
            n_eval = int(res.shape[1])
            ok = "successes" not in ev or bool(np.all(np.asarray(ev["successes"]) == 1))
            all_ok &= ok
            extra = "" if ok else f", success {100 * np.mean(ev['successes'], axis=1).min():.0f}–100 %"
            ax.plot(
                ts,
                res.mean(axis=1),
                lw=1.3,
                color=ALGO_COLORS.get(label),
                label=f"{label}, 1 training seed ({s}){extra}",
            )
        for algo, d in sorted(benchmark_curves(records, task).items()):
            name = ALGO_NAMES.get(algo, algo)
            trained_on = sorted(set(trained_on) | set(d["levels"]))
            if len(d["curves"]) >= 2:
                n = min(len(c["timesteps"]) for c in d["curves"])
                ts = np.asarray(d["curves"][0]["timesteps"][:n])
                v = np.array([c["return_mean"][:n] for c in d["curves"]])
                m, lo, hi = seed_band(v, reps)
                (line,) = ax.plot(
                    ts, m, lw=2, color=ALGO_COLORS.get(name), label=f"{name}: IQM of {len(v)} training seeds (95 % CI)"
                )
                ax.fill_between(ts, lo, hi, color=line.get_color(), alpha=0.2)
            elif len(d["last"]) >= 2:
                t = max(ts_ for ts_, _ in d["last"])
                v = np.array([[x] for _, x in d["last"]])
                m, lo, hi = seed_band(v, reps)
                ax.errorbar(
                    [t],
                    m,
                    yerr=[m - lo, hi - m],
                    fmt="o",
                    ms=5,
                    capsize=4,
                    color=ALGO_COLORS.get(name),
                    label=f"benchmark {name}: last evaluation, IQM of {len(v)} seeds (95 % CI)",
                )
        for name, ls in (("feedback", "--"), ("constant", ":")):
            if not controllers.defined_for(name, env_id):
                continue
            pol = make_baseline(name, env_id)
            what = str(getattr(pol, "description", "")).split(":")[0] if name == "feedback" else "best constant"
            ep = rollout(env_id, pol, n_eval or 200, EVAL_CALLBACK_SEED)
            rate = f", success {100 * ep.success.mean():.1f} %"
            ax.axhline(ep.ret.mean(), color="k", ls=ls, lw=1, label=f"{what}: {ep.ret.mean():.1f}{rate}")
        where = f" (trained on {', '.join(trained_on)})" if trained_on and trained_on != [env_id] else ""
        ax.set_title(
            f"{env_id}{where}\nvalidation: the same {n_eval or 200} episodes (seeds {EVAL_CALLBACK_SEED}+)"
            + ("; every run 100 % success" if all_ok and by_task[task] else ""),
            fontsize=9,
        )
        ax.set_ylabel("mean episode return")
        ax.set_xlabel("env steps (wingbeats)")
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return save(fig, out / "learning_curves.png")
