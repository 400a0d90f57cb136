"""Aggregate statistics of a benchmark with ``rliable`` (Agarwal et al., 2021), for ``train.benchmark``.

Scores are **normalized returns**: on each level, 0 and 1 are the level's fixed normalization
constants (:mod:`train.benchmark.normalization`: the random policy's and the exact-state planner's mean
returns on episodes of their own seeds, stored with their intervals in
``train/benchmarks/normalization.json``); a run's score is its mean return over its evaluation
episodes, normalized. The constants are read, never recomputed from the references of a benchmark
folder. A level the file does not normalize (its constant's interval too wide, its span too small,
its fingerprint changed), or where an algorithm's IQM interval lies wholly above 1 (no reference
reaches the agents), is reported in **raw returns** (``raw`` in the JSON, ``not_normalized`` says
why) and stays out of every normalized aggregate. With ``rliable``:

- per level and algorithm: IQM (interquartile mean over runs) with a stratified-bootstrap 95 %
  interval (``rly.get_interval_estimates``; on one level the bootstrap is over its runs);
- over all levels: IQM, median, mean and optimality gap over the runs × levels matrix (seeds
  ``0 … n−1`` with n the smallest seed count of the levels, so the matrix is rectangular), each over
  the levels the algorithm ran;
- performance profiles (``rly.create_performance_profile``, the fraction of runs above τ);
- the probability of improvement of each algorithm over each other on the levels both ran
  (``metrics.probability_of_improvement``);
- per level, whether it discriminates (:func:`discrimination`): the spread between algorithms
  against the spread between seeds, and a Kruskal–Wallis test; a level that does not separate its
  algorithms says so in the leaderboard.

Plots (PNG and PDF, :mod:`train.benchmark.aggregate_plots`) go into the output folder:
``aggregate.png``, ``performance_profile.png``, ``probability_of_improvement.png``,
``per_level_iqm.png``, ``sample_efficiency.png``.
"""

from __future__ import annotations

import itertools
import warnings
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "normalizers",
    "unnormalized",
    "score_matrix",
    "discrimination",
    "aggregate",
    "unusable",
    "REPS",
    "MIN_SPAN",
    "SEPARATES_P",
    "MIN_SEPARATION",
]

REPS = 2000
SEED = 0  # the bootstrap's random state: a report regenerated from the same JSON is the same
FloatArray = NDArray[np.float64]


def unusable() -> Optional[str]:
    """Why ``rliable`` cannot be used in this environment (``None``: it can). Its ``arch`` 7 does not
    import under pandas 3, which .venv-rllib has (Ray brings it)."""
    try:
        from rliable import library, metrics  # noqa: F401
    except Exception as e:  # ImportError, or arch's TypeError under pandas 3
        return f"{type(e).__name__}: {e}"
    return None


MIN_SPAN = 1.0  # the upper reference must beat the lower by this much (return units) to normalize a level


def normalizers(constants: dict[str, Any]) -> dict[str, tuple[float, float]]:
    """``{level: (lower, upper)}``: the fixed constants (:mod:`train.benchmark.normalization`'s file, its
    ``levels``) of the levels it normalizes."""
    return {
        str(lv): (float(c["lower"]["mean"]), float(c["upper"]["mean"]))
        for lv, c in dict(constants.get("levels") or {}).items()
        if c.get("normalized")
    }


def unnormalized(constants: dict[str, Any]) -> dict[str, str]:
    """The levels of the constants file that it does not normalize, and why (their scores are
    reported in raw returns)."""
    return {
        str(lv): str(c.get("raw_because") or "not normalized")
        for lv, c in dict(constants.get("levels") or {}).items()
        if not c.get("normalized")
    }


def normalize(ret: float, norm: tuple[float, float]) -> float:
    lo, hi = norm
    return (ret - lo) / (hi - lo) if hi != lo else float("nan")


def score_matrix(
    runs: Sequence[dict[str, Any]],
    norms: dict[str, tuple[float, float]],
    algo: str,
    levels: Sequence[str],
    n_seeds: Optional[int] = None,
) -> Optional[FloatArray]:
    """Normalized scores (runs × levels) of ``algo``; seeds sorted, the first ``n_seeds`` of each
    level (``None``: every seed, one level only). ``None`` if a level has too few runs."""
    cols: list[FloatArray] = []
    for level in levels:
        recs = sorted((r for r in runs if r["algo"] == algo and r["level"] == level), key=lambda r: int(r["seed"]))
        if n_seeds is not None:
            recs = recs[:n_seeds]
        if not recs or (n_seeds is not None and len(recs) < n_seeds) or level not in norms:
            return None
        cols.append(np.array([normalize(float(r["metrics"]["return_mean"]), norms[level]) for r in recs]))
    return np.stack(cols, axis=1)


def four_aggregates(x: FloatArray) -> FloatArray:
    """IQM, median, mean and optimality gap (rliable's aggregates) of a runs × levels matrix."""
    from rliable import metrics

    return np.array(
        [
            metrics.aggregate_iqm(x),
            metrics.aggregate_median(x),
            metrics.aggregate_mean(x),
            metrics.aggregate_optimality_gap(x),
        ]
    )


def interval_estimates(
    scores: dict[str, FloatArray], fn: Callable[[FloatArray], FloatArray], reps: int
) -> tuple[dict[str, FloatArray], dict[str, FloatArray]]:
    from rliable import library as rly

    np.random.seed(SEED)  # rliable draws from numpy's global stream where it takes no random state
    with warnings.catch_warnings():  # arch 7 deprecates RandomState (rliable passes one)
        warnings.simplefilter("ignore", FutureWarning)
        est, ci = rly.get_interval_estimates(
            scores, fn, reps=reps, confidence_interval_size=0.95, random_state=np.random.RandomState(SEED)
        )
    return dict(est), dict(ci)


#: below this Kruskal–Wallis p-value a level separates its algorithms from their seeds' spread
SEPARATES_P = 0.05
#: and by at least this much of the normalization's span between their IQMs (below it the level
#: is saturated: every algorithm about as good, however consistent its seeds)
MIN_SEPARATION = 0.05


def discrimination(
    cells: dict[str, dict[str, Any]], key: str = "scores", min_separation: float = MIN_SEPARATION
) -> Optional[dict[str, Any]]:
    """Whether a level tells its algorithms apart: the spread between algorithms (the range of
    their IQMs) against the spread between seeds (the median over algorithms of the standard
    deviation of their runs' scores), and the Kruskal–Wallis test of the algorithms' scores.
    ``separates``: p below :data:`SEPARATES_P` and IQMs at least :data:`MIN_SEPARATION` apart
    (``why`` says which fails). ``None`` with fewer than two algorithms of two runs each. On a level
    reported in raw returns (``key="returns"``) the spreads are in return units and only the test
    decides (``min_separation=0``)."""
    from scipy.stats import kruskal  # type: ignore[import-untyped]

    cells = {a: c for a, c in cells.items() if len(c[key]) >= 2}
    if len(cells) < 2:
        return None
    samples = [np.asarray(c[key], dtype=np.float64) for c in cells.values()]
    iqms = [float(c["iqm"]) for c in cells.values()]
    pooled = np.concatenate(samples)
    p = 1.0 if np.all(pooled == pooled[0]) else float(kruskal(*samples).pvalue)  # all tied: nothing to tell
    spread = max(iqms) - min(iqms)
    why = [
        *([f"Kruskal–Wallis p = {p:.2g} ≥ {SEPARATES_P}"] if p >= SEPARATES_P else []),
        *([f"IQMs within {spread:.3f} < {min_separation} (saturated)"] if spread < min_separation else []),
    ]
    return {
        "algorithms": sorted(cells),
        "between_algorithms": spread,
        "between_seeds": float(np.median([np.std(x, ddof=1) for x in samples])),
        "kruskal_p": p,
        "separates": not why,
        "why": "; ".join(why) or None,
    }


def sample_efficiency(
    runs: Sequence[dict[str, Any]], norms: dict[str, tuple[float, float]], reps: int = REPS
) -> dict[str, dict[str, Any]]:
    """Per level and algorithm, the IQM over runs of the normalized validation return at each
    evaluation step (the EvalCallback's ``learning_curve`` of the records: its validation episodes,
    normalized with the level's constants), with a 95 % stratified-bootstrap interval per step.
    Only the steps every run of the cell evaluated at; cells of fewer than two runs are left out."""
    out: dict[str, dict[str, Any]] = {}
    for level in sorted({r["level"] for r in runs if r["level"] in norms}):
        cells: dict[str, Any] = {}
        for algo in sorted({r["algo"] for r in runs if r["level"] == level}):
            curves = [
                r["learning_curve"]
                for r in runs
                if r["algo"] == algo and r["level"] == level and r.get("learning_curve")
            ]
            if len(curves) < 2:
                continue
            steps = sorted(set.intersection(*(set(c["timesteps"]) for c in curves)))
            if not steps:
                continue
            m = np.array(
                [[normalize(c["return_mean"][c["timesteps"].index(t)], norms[level]) for t in steps] for c in curves]
            )
            est, ci = interval_estimates(
                {algo: m}, lambda x: np.array([metrics_iqm(x[:, k]) for k in range(x.shape[1])]), reps
            )
            cells[algo] = {
                "timesteps": steps,
                "iqm": [float(v) for v in est[algo]],
                "ci95": [[float(v) for v in ci[algo][0]], [float(v) for v in ci[algo][1]]],
                "runs": len(curves),
            }
        if cells:
            out[level] = cells
    return out


def metrics_iqm(x: FloatArray) -> float:
    """rliable's IQM of the scores ``x`` (all of them)."""
    from rliable import metrics

    return float(metrics.aggregate_iqm(x))


def raw_returns(runs: Sequence[dict[str, Any]], level: str, reps: int = REPS) -> dict[str, Any]:
    """Per algorithm on ``level``: the IQM over runs of their mean returns (raw, not normalized)
    with its 95 % bootstrap interval, the runs and their returns by seed."""

    rets: dict[str, FloatArray] = {}
    for a in sorted({r["algo"] for r in runs if r["level"] == level}):
        recs = sorted((r for r in runs if r["algo"] == a and r["level"] == level), key=lambda r: int(r["seed"]))
        rets[a] = np.array([[float(r["metrics"]["return_mean"])] for r in recs])
    return _iqm_cells(rets, "returns", reps) if rets else {}


def _iqm_cells(columns: dict[str, FloatArray], key: str, reps: int) -> dict[str, dict[str, Any]]:
    """Per algorithm, from its (runs × 1) matrix: rliable's IQM with its 95 % stratified-bootstrap
    interval, the run count and the values themselves (under ``key``)."""
    from rliable import metrics

    est, ci = interval_estimates(columns, lambda x: np.array([metrics.aggregate_iqm(x)]), reps)
    return {
        a: {
            "iqm": float(est[a][0]),
            "ci95": [float(ci[a][0, 0]), float(ci[a][1, 0])],
            "runs": int(m.shape[0]),
            key: m[:, 0].tolist(),
        }
        for a, m in columns.items()
    }


def aggregate(
    runs: Sequence[dict[str, Any]],
    constants: dict[str, Any],
    out: Optional[Path] = None,
    reps: int = REPS,
    plots: bool = True,
) -> dict[str, Any]:
    """The aggregate JSON (per-level and overall IQMs, probabilities of improvement), plots into
    ``out``. ``constants``: the fixed normalization constants (:func:`train.benchmark.normalization.load_constants`).

    A level the constants do not normalize, or where some algorithm's IQM interval lies wholly above
    1 (no reference reaches the agents there, so a ratio would pretend), is reported in raw returns
    (``raw``) and stays out of every normalized aggregate; ``not_normalized`` says why."""
    import rliable
    from rliable import metrics

    norms = normalizers(constants)
    raw_why = unnormalized(constants)
    algos = sorted({r["algo"] for r in runs})
    levels = sorted({r["level"] for r in runs})

    per_level: dict[str, dict[str, Any]] = {}
    for level in levels:
        if level not in norms:
            raw_why.setdefault(level, "no normalization constants for this level")
            continue
        scores = {a: m for a in algos if (m := score_matrix(runs, norms, a, [level])) is not None}
        if not scores:
            continue
        cells = _iqm_cells(scores, "scores", reps)
        above = sorted(a for a, c in cells.items() if c["ci95"][0] > 1.0)
        if above:  # the upper reference does not reach these agents
            raw_why[level] = f"the reference does not reach {', '.join(above)} (IQM interval above 1)"
            continue
        per_level[level] = cells
    norms = {lv: n for lv, n in norms.items() if lv not in raw_why}
    raw = {lv: cells for lv in levels if lv in raw_why and (cells := raw_returns(runs, lv, reps))}
    overall: dict[str, FloatArray] = {}
    overall_levels: dict[str, list[str]] = {}
    for a in algos:
        lv = [lv for lv in levels if lv in per_level and a in per_level[lv]]
        if not lv:
            continue
        n = min(per_level[x][a]["runs"] for x in lv)
        m = score_matrix(runs, norms, a, lv, n)
        if m is not None:
            overall[a], overall_levels[a] = m, lv
    summary: dict[str, Any] = {}
    if overall:
        est, ci = interval_estimates(overall, four_aggregates, reps)
        for a in overall:
            summary[a] = {
                name: {"value": float(est[a][i]), "ci95": [float(ci[a][0, i]), float(ci[a][1, i])]}
                for i, name in enumerate(("iqm", "median", "mean", "optimality_gap"))
            }
            summary[a].update({"levels": overall_levels[a], "runs_per_level": int(overall[a].shape[0])})
    pairs: dict[str, tuple[FloatArray, FloatArray]] = {}
    for a, b in itertools.permutations(sorted(overall), 2):
        common = [lv for lv in overall_levels[a] if lv in overall_levels[b]]
        n = min(min(per_level[x][a]["runs"], per_level[x][b]["runs"]) for x in common) if common else 0
        if n < 2:
            continue
        xa, xb = score_matrix(runs, norms, a, common, n), score_matrix(runs, norms, b, common, n)
        if xa is not None and xb is not None and a < b:
            pairs[f"{a} vs {b}"] = (xa, xb)
    poi: dict[str, Any] = {}
    if pairs:
        est, ci = interval_estimates(pairs, metrics.probability_of_improvement, reps)  # type: ignore[arg-type]
        poi = {k: {"value": float(np.ravel(est[k])[0]), "ci95": [float(v) for v in np.ravel(ci[k])[:2]]} for k in pairs}
    curves = sample_efficiency(runs, norms, reps)
    written: list[str] = []
    if out is not None and plots:
        out.mkdir(parents=True, exist_ok=True)
        from train.benchmark import aggregate_plots

        written = aggregate_plots.plots(out, overall, pairs, per_level, reps) + aggregate_plots.curve_plot(out, curves)
    return {
        "normalization": {lv: {"lower": lo, "upper": hi} for lv, (lo, hi) in norms.items()},
        "constants": {k: constants.get(k) for k in ("path", "sha256", "seed", "target")},
        "discrimination": {
            **{lv: d for lv, cells in per_level.items() if (d := discrimination(cells)) is not None},
            **{lv: d for lv, cells in raw.items() if (d := discrimination(cells, "returns", 0.0)) is not None},
        },
        "not_normalized": {lv: raw_why[lv] for lv in sorted(raw_why) if lv in levels},
        "per_level": per_level,
        "raw": raw,
        "overall": summary,
        "probability_of_improvement": poi,
        "sample_efficiency": curves,
        "bootstrap": {
            "reps": reps,
            "confidence": 0.95,
            "method": "stratified bootstrap (rliable)",
            "rliable": getattr(rliable, "__version__", None),
        },
        "plots": written,
    }
