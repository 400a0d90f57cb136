"""The benchmark's leaderboard (markdown) from its JSON records, for ``train.benchmark --report``.

One matrix (levels × policies: IQM of the normalized score with its 95 % stratified-bootstrap
interval; the reference policies' single evaluations as plain numbers), one detailed table per task
(success rate, the task's headline metric, return and the best checkpoint's, budget and
validation steps and wall time per run), whether each level separates its algorithms, the
aggregate over levels and the probabilities of improvement. ``replace_block`` writes it between
``<!-- leaderboard:start -->`` and ``<!-- leaderboard:end -->`` of a markdown file.
"""

from __future__ import annotations

import statistics
from pathlib import Path
from typing import Any, Optional, Sequence

from skimmer.registry import headline, nominal
from train import files, markdown_table
from train.evaluate import cell, header

__all__ = ["leaderboard", "replace_block", "START", "END", "REFERENCES"]

START, END = "<!-- leaderboard:start -->", "<!-- leaderboard:end -->"
REFERENCES = ("random", "constant", "feedback", "planner")


def _f(v: Optional[float], digits: int = 2) -> str:
    return "—" if v is None or v != v else f"{v:.{digits}f}"


def _ci(v: float, ci: Sequence[float], digits: int = 2) -> str:
    return f"{v:.{digits}f} [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def _short(level: str) -> str:
    return level.split("/", 1)[-1]


def _median(xs: Sequence[Optional[float]]) -> Optional[float]:
    ys = [float(x) for x in xs if x is not None and x == x]
    return statistics.median(ys) if ys else None


def _mean(xs: Sequence[Optional[float]]) -> Optional[float]:
    ys = [float(x) for x in xs if x is not None and x == x]
    return statistics.fmean(ys) if ys else None


def _headline(task: str) -> dict[str, Any]:
    """The task's headline metric (the core's registry), e.g. Takeoff's median take-off time."""
    return headline(nominal()[task])


def _task_metric(task: str, metrics: Sequence[dict[str, Any]]) -> str:
    """The headline over runs: the median of a median or percentile, the mean of a mean or rate."""
    m = _headline(task)
    values = [r.get(m["name"]) for r in metrics]
    v = _median(values) if m["aggregate"] in ("median", "p90") else _mean(values)
    return cell(m, {m["name"]: v}, ci=False)


def cost_line(records: Sequence[dict[str, Any]], jobs: int) -> str:
    """What the records cost, from their own times: the wall times as run (at the machine's load
    then) and the CPU times (a run's process, all threads; its wall time where a record has none),
    each divided by the parallel jobs: the suite's duration as run, and on a quiet machine."""
    wall = sum(float(r.get("wall_s") or 0.0) for r in records)
    cpu = sum(float(r.get("cpu_s") or r.get("wall_s") or 0.0) for r in records)
    missing = sum(1 for r in records if not r.get("cpu_s"))
    note = f" ({missing} records without a CPU time count their wall time)" if missing else ""
    return (
        f"Cost: {len(records)} records; their wall times add up to {wall:,.0f} s, their CPU times to "
        f"{cpu:,.0f} s{note}: with {jobs} parallel job(s), {wall / jobs / 3600:.2f} h as run, "
        f"≈ {cpu / jobs / 3600:.2f} h on a quiet machine."
    )


def learner_line(runs: Sequence[dict[str, Any]]) -> Optional[str]:
    """Which learner library trained each algorithm, when any is not SB3 (a leaderboard of SB3 runs
    alone, the reference, says nothing of it), with the versions its records name."""
    by: dict[str, list[str]] = {}
    for r in runs:
        lib = str(r.get("lib") or "sb3")
        v = dict(r.get("versions") or {})
        label = (
            f"sbx (sbx-rl {v.get('sbx_rl')}, jax {v.get('jax')})"
            if lib == "sbx"
            else f"sb3 (stable-baselines3 {v.get('stable_baselines3')})"
        )
        names = by.setdefault(label, [])
        if r["algo"] not in names:
            names.append(str(r["algo"]))
    if all(label.startswith("sb3") for label in by):
        return None
    return "Learners: " + "; ".join(f"{', '.join(sorted(a))}: {label}" for label, a in sorted(by.items())) + "."


def leaderboard(
    runs: Sequence[dict[str, Any]],
    refs: Sequence[dict[str, Any]],
    agg: dict[str, Any],
    meta: dict[str, Any],
    command: Optional[str] = None,
) -> str:
    """The leaderboard markdown (see the module doc)."""
    per_level: dict[str, dict[str, Any]] = agg.get("per_level", {})
    norms: dict[str, dict[str, float]] = agg.get("normalization", {})
    algos = sorted({r["algo"] for r in runs})
    levels = sorted(
        {r["level"] for r in list(runs) + list(refs)},
        key=lambda lv: (lv not in ("skimmer/Takeoff-v1", "skimmer/Skim-v1"), lv),
    )
    ref_by = {(r["level"], r["algo"]): r for r in refs}

    raw: dict[str, dict[str, Any]] = agg.get("raw", {})

    def norm(level: str, ret: float) -> Optional[float]:
        n = norms.get(level)
        if not n or n["upper"] == n["lower"]:
            return None
        return (ret - n["lower"]) / (n["upper"] - n["lower"])

    lines: list[str] = []
    inv = list(meta.get("invocations", []))
    suite = dict(meta.get("suite", {}))
    if meta.get("suite_path"):
        # The command that runs (or resumes) the whole suite: the invocations may each have done
        # a part of it (--only, --no-report).
        out = meta.get("out", "runs/benchmark")
        lines.append(f"Command: `python -m train.benchmark --suite {meta['suite_path']} --out {out}`")
    elif command or inv:
        lines.append(f"Command: `{command or inv[-1].get('command', '')}`")
    if inv:
        last = inv[-1]
        m = dict(last.get("machine", {}))
        total = sum(float(i.get("wall_s", 0.0)) for i in inv)
        lines.append(
            f"Machine: {m.get('cpu_count')}-core {m.get('machine')} ({m.get('platform')}); "
            f"{len(inv)} invocation(s), {total:.0f} s wall in all, {meta.get('jobs')} parallel job(s)."
        )
    if runs:
        lines.append(cost_line(list(runs) + list(refs), int(meta.get("jobs") or 1)))
        learner = learner_line(runs)
        if learner:
            lines.append(learner)
    if suite:
        budget = ", ".join(f"{k} {float(v):,.0f}" for k, v in dict(suite.get("budget") or {}).items())
        lines.append(
            f"Budget (env steps per run, unless an algorithm sets its own): {budget}; evaluation: "
            f"{suite.get('eval_episodes')} held-out episodes per run (seeds 2 000 000+)."
        )
    lines.append("")
    src = dict(agg.get("constants") or {})
    lines.append(
        "Normalized score: per level, 0 = the random policy's and 1 = the exact-state planner's mean return, "
        f"fixed constants made on their own episodes (`{src.get('path') or 'train/benchmarks/normalization.json'}`, "
        "seeds 5 000 000+, each span's 95 % interval within ±2 %). Trained: IQM over runs [95 % "
        "stratified-bootstrap CI] (rliable); references: one evaluation on the held-out episodes. "
        "Levels in *italics* are not normalized and show raw returns (below: why)."
    )
    lines.append("")
    cols = algos + [r for r in REFERENCES if any(k[1] == r for k in ref_by)]
    matrix = []
    for level in levels:
        is_raw = level in raw or level not in norms
        cells = [f"*{_short(level)}*" if is_raw else _short(level)]
        for c in cols:
            if c in algos:
                e = (raw if is_raw else per_level).get(level, {}).get(c)
                cells.append(f"{_ci(e['iqm'], e['ci95'])} (n={e['runs']})" if e else "")
            else:
                r = ref_by.get((level, c))
                ret = float(r["metrics"]["return_mean"]) if r else None
                cells.append("" if ret is None else _f(ret) if is_raw else _f(norm(level, ret)))
        matrix.append(cells)
    lines += markdown_table(["level", *cols], matrix)
    nn = dict(agg.get("not_normalized", {}))
    if nn:
        lines.append("")
        lines.append(
            "Reported in raw returns (out of every normalized aggregate): "
            + "; ".join(f"{_short(lv)} ({why})" for lv, why in sorted(nn.items()))
            + "."
        )
    lines.append("")
    for task in nominal():
        head = header(_headline(task), ci=False) + " (over runs)"
        tl = [lv for lv in levels if any(r["level"] == lv and r["task"] == task for r in list(runs) + list(refs))]
        if not tl:
            continue
        rows: list[list[Any]] = []
        for level in tl:
            for a in algos:
                rs = [r for r in runs if r["algo"] == a and r["level"] == level]
                if not rs:
                    continue
                ms = [r["metrics"] for r in rs]
                rows.append(
                    [
                        _short(level),
                        a,
                        len(rs),
                        _f(100 * (_mean([m["success_rate"] for m in ms]) or 0), 1),
                        _task_metric(task, ms),
                        _f(_mean([m["return_mean"] for m in ms])),
                        _f(_mean([dict(r.get("best_checkpoint_metrics") or {}).get("return_mean") for r in rs])),
                        _f(_mean([r["training_steps"] for r in rs]), 0),
                        _f(_mean([r.get("validation_steps") for r in rs]), 0),
                        _f(_mean([r["wall_s"] for r in rs]), 0),
                    ]
                )
            for c in REFERENCES:
                r = ref_by.get((level, c))
                if r is None:
                    continue
                m = r["metrics"]
                cost = (
                    f"{r['wall_s']:.0f} ({r['ms_per_decision']:.0f} ms/decision)"
                    if c == "planner"
                    else _f(r["wall_s"], 0)
                )
                rows.append(
                    [
                        _short(level),
                        c,
                        f"{m['episodes']} ep.",
                        _f(100 * m["success_rate"], 1),
                        _task_metric(task, [m]),
                        _f(m["return_mean"]),
                        "—",
                        "—",
                        "—",
                        cost,
                    ]
                )
        cols = [
            f"{task} level",
            "policy",
            "runs",
            "success %",
            head,
            "return",
            "best checkpoint's return",
            "env steps / run",
            "validation steps / run",
            "wall s / run",
        ]
        lines += markdown_table(cols, rows, right_from=2) + [""]
    disc = dict(agg.get("discrimination") or {})
    if disc:
        lines.append(
            "Does a level tell the algorithms apart? The range of their IQMs against the spread of one "
            "algorithm's seeds (the median over algorithms of their runs' standard deviation), and the "
            "Kruskal–Wallis test of their scores; a level separates them with p < 0.05 and IQMs at least "
            "0.05 apart (else it is too noisy for its seeds, or saturated)."
        )
        lines.append("")
        rows = [
            [
                _short(lv),
                ", ".join(d["algorithms"]),
                _f(d["between_algorithms"]),
                _f(d["between_seeds"]),
                f"{d['kruskal_p']:.3g}",
                "yes" if d["separates"] else f"**no**: {d['why']}",
            ]
            for lv, d in sorted(disc.items(), key=lambda kv: levels.index(kv[0]) if kv[0] in levels else 99)
        ]
        cols = ["level", "algorithms", "IQM range", "seeds' SD", "Kruskal–Wallis p", "separates"]
        lines += markdown_table(cols, rows) + [""]
    overall = agg.get("overall", {})
    if overall:
        cols = ["algorithm", "levels", "runs per level", "IQM [95 % CI]", "median", "mean", "optimality gap"]
        stats = ("iqm", "median", "mean", "optimality_gap")
        rows = [
            [a, len(s["levels"]), s["runs_per_level"], *(_ci(s[k]["value"], s[k]["ci95"]) for k in stats)]
            for a, s in sorted(overall.items())
        ]
        lines += markdown_table(cols, rows) + [""]
    poi = agg.get("probability_of_improvement", {})
    if poi:
        rows = [[k, _ci(v["value"], v["ci95"])] for k, v in sorted(poi.items())]
        lines += markdown_table(["P(X > Y) on the levels both ran", "value [95 % CI]"], rows) + [""]
    if agg.get("plots"):
        lines.append("Plots: " + ", ".join(f"`{p}`" for p in agg["plots"]) + ".")
    return "\n".join(lines).rstrip() + "\n"


def replace_block(path: Path, md: str) -> None:
    """Writes ``md`` between the leaderboard markers of ``path`` (appended, with markers, if absent)."""
    text = path.read_text() if path.exists() else ""
    block = f"{START}\n{md}{END}"
    if START in text and END in text:
        a, b = text.index(START), text.index(END) + len(END)
        text = text[:a] + block + text[b:]
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    files.write_text(path, text)  # a killed report leaves the docs file whole
