"""The figures of a benchmark's aggregate (:mod:`train.benchmark.stats`): IQM with intervals,
performance profiles, probabilities of improvement, per-level IQM and the sample-efficiency
curves, each as PNG and PDF, written through a temporary."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from train import files
from train.benchmark.stats import SEED, four_aggregates, interval_estimates

FloatArray = NDArray[np.float64]


def _save(fig: Any, path: Path) -> None:
    """Writes the figure as PNG and, beside it, PDF, each through a temporary (a killed report
    leaves no half image); closes it."""
    import matplotlib.pyplot as plt

    with files.writing(path, "wb") as f:
        fig.savefig(f, format="png", dpi=150, bbox_inches="tight")
    with files.writing(path.with_suffix(".pdf"), "wb") as f:
        fig.savefig(f, format="pdf", bbox_inches="tight")
    plt.close(fig)


#: how the figures name the suites' algorithms
DISPLAY = {"ppo": "PPO", "sac": "SAC", "td3": "TD3", "recurrent_ppo": "RecurrentPPO"}


def _name(algo: str) -> str:
    return DISPLAY.get(algo, algo)


def curve_plot(out: Path, curves: dict[str, dict[str, Any]]) -> list[str]:
    """``sample_efficiency.png``: one panel per level, each algorithm's IQM curve with its band."""
    if not curves:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    levels = list(curves)
    cols = min(3, len(levels))
    rows = -(-len(levels) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    algos = sorted({a for c in curves.values() for a in c})
    colors = dict(zip(algos, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    for ax, level in zip(axes.flat, levels):
        for a, c in curves[level].items():
            t = np.array(c["timesteps"]) / 1e3
            ax.plot(t, c["iqm"], "o-", ms=3, color=colors[a], label=f"{a} (n={c['runs']})")  # a lone point shows
            ax.fill_between(t, c["ci95"][0], c["ci95"][1], color=colors[a], alpha=0.2, lw=0)
        ax.axhline(0, color="grey", lw=0.5)
        ax.axhline(1, color="grey", lw=0.5, ls="--")
        ax.set_title(level.split("/")[-1], fontsize=9)
        ax.set_xlabel("env steps (thousands)")
        ax.set_ylabel("IQM of normalized validation return\n(0 = random, 1 = planner)", fontsize=8)
        ax.legend(fontsize=7, loc="lower right")
    for ax in list(axes.flat)[len(levels) :]:
        ax.set_visible(False)
    fig.suptitle("Sample efficiency: validation episodes (seeds 1 000 000+), 95 % CI over runs", fontsize=10)
    fig.tight_layout()
    _save(fig, out / "sample_efficiency.png")
    return ["sample_efficiency.png"]


def plots(
    out: Path,
    overall: dict[str, FloatArray],
    pairs: dict[str, tuple[FloatArray, FloatArray]],
    per_level: dict[str, dict[str, Any]],
    reps: int,
) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import library as rly
    from rliable import metrics, plot_utils

    written: list[str] = []
    algos = sorted(overall)
    if algos:
        est, ci = interval_estimates(overall, four_aggregates, reps)
        fig, axes = plot_utils.plot_interval_estimates(
            est,
            ci,
            metric_names=["IQM", "Median", "Mean", "Optimality gap"],
            algorithms=algos,
            xlabel="normalized score",
            row_height=0.6,  # rliable's 0.37 puts the x label on the tick labels at 4 algorithms
            # the label's height is a fraction of the figure's, which grows with the algorithms
            xlabel_y_coordinate=-0.15 - 0.6 / len(algos),
        )
        for i, ax in enumerate(np.atleast_1d(axes)):  # every interval inside its axis, with a margin
            lo = min(float(ci[a][0, i]) for a in algos)
            hi = max(float(ci[a][1, i]) for a in algos)
            pad = 0.08 * max(hi - lo, 0.02)
            ax.set_xlim(lo - pad, hi + pad)
        np.atleast_1d(axes)[0].set_yticklabels([_name(a) for a in algos])
        _save(fig, out / "aggregate.png")
        written.append("aggregate.png")
        tau = np.linspace(-0.5, 1.5, 81)
        np.random.seed(SEED)  # create_performance_profile takes no random state
        prof, prof_ci = rly.create_performance_profile(overall, tau, reps=reps)
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        colors = dict(zip(algos, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
        plot_utils.plot_performance_profiles(
            prof,
            tau,
            performance_profile_cis=prof_ci,
            ax=ax,
            colors=colors,
            xlabel=r"normalized score $\tau$",
            ylabel=r"fraction of runs with score > $\tau$",
        )
        from matplotlib.lines import Line2D

        ax.legend([Line2D([0], [0], color=colors[a]) for a in algos], [_name(a) for a in algos], loc="lower left")
        _save(fig, out / "performance_profile.png")
        written.append("performance_profile.png")
    if pairs:
        est, ci = interval_estimates({k: v for k, v in pairs.items()}, metrics.probability_of_improvement, reps)  # type: ignore
        ax = plot_utils.plot_probability_of_improvement(est, ci, pair_separator=" vs ")
        fig = ax.get_figure()
        _save(fig, out / "probability_of_improvement.png")
        written.append("probability_of_improvement.png")
    if per_level:
        levels = sorted(per_level)
        algos_l = sorted({a for v in per_level.values() for a in v})
        fig, ax = plt.subplots(figsize=(7.0, 0.35 * len(levels) * max(1, len(algos_l)) + 1.0))
        y = 0.0
        ticks, labels = [], []
        for level in levels:
            for j, a in enumerate(algos_l):
                if a not in per_level[level]:
                    continue
                e = per_level[level][a]
                ax.errorbar(
                    [e["iqm"]],
                    [y],
                    xerr=[[e["iqm"] - e["ci95"][0]], [e["ci95"][1] - e["iqm"]]],
                    fmt="o",
                    color=f"C{j}",
                    label=a if level == levels[0] else None,
                )
                ticks.append(y)
                labels.append(f"{level.split('/')[-1]} {a}")
                y += 1
            y += 0.5
        ax.axvline(0, color="grey", lw=0.5)
        ax.axvline(1, color="grey", lw=0.5, ls="--")
        ax.set_yticks(ticks, labels, fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel("IQM of normalized score (0 = random, 1 = planner), 95 % CI")
        _save(fig, out / "per_level_iqm.png")
        written.append("per_level_iqm.png")
    return written
