"""The benchmark's fixed normalization constants: each level's 0 and 1, with their own intervals.

    python -m train.benchmark.normalization run --out runs/normalization --cpu-hours 2     # episodes (resumes)
    python -m train.benchmark.normalization status runs/normalization                      # where each level stands
    python -m train.benchmark.normalization promote runs/normalization                     # the constants file

A level's normalized score is ``(return − lower) / (upper − lower)``. Both ends are mean returns of
a reference policy over episodes of the level seeded ``NORMALIZATION_SEED + k`` (disjoint from the
held-out test episodes, the validation episodes, the training envs and every other seed block of
:mod:`train`), so no constant has seen a test seed:

- **lower** (0): the uniform random policy (``skimmer.controllers.Random``).
- **upper** (1): the planner (:mod:`skimmer.tools.planner`, the default suite's settings for the level)
  from the env's **exact state**: the true present state, the episode's drawn domain factors, the last
  commanded q, on every level. It is causal: it never sees the future noise (its candidates meet fresh
  draws of the actuation noise and the ripples, several per candidate on those levels, and the
  worst or the mean of them scores a candidate), only the information a perfect state estimator
  would give. On the sensing-only levels (observation noise, partial or delayed observation) it is
  therefore the nominal planner with a free and exact estimate: "1" means the same thing on every
  level, the best causal controller built here with everything the simulator knows about now.

The episodes are run in chunks, level by level, cheapest-to-finish first, until each constant's span
``upper − lower`` has a 95 % interval (Student-t on each mean, combined) within ``±target`` of
itself (:data:`TARGET`, 2 %), or the CPU budget is spent. A second ``run`` resumes: the episode
records (``OUT/<reference>__<level>.json``, written atomically after every chunk) are kept while
their level's fingerprint and the reference's settings are the same, and set aside (renamed
``.stale``) otherwise.

``promote`` writes the constants file (:data:`CONSTANTS`, tracked) from the records, and copies the
records beside it into ``results/normalization/``: the file says how each constant was obtained (the
policy, its settings, the seeds, the episodes, the CPU time) and whether the level is normalized. A
level is normalized when its span is at least :data:`MIN_SPAN` return units and its interval meets the
target; otherwise it is reported in raw returns, and the file says why. The benchmark
(:mod:`train.benchmark.stats`) reads the constants from the file and never recomputes them; a constant
made on a level whose fingerprint has changed since is not used (the level then reports raw returns
until the constants are made again).
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import time
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

import skimmer
from train import NORMALIZATION_SEED, RESULTS, ROOT, RUNS
from train.files import write_json

__all__ = [
    "NORMALIZATION_SEED",
    "CONSTANTS",
    "TARGET",
    "MIN_SPAN",
    "MIN_EPISODES",
    "mean_interval",
    "span_interval",
    "reference_settings",
    "constants",
    "load_constants",
    "run",
    "promote",
    "main",
]

CONSTANTS = ROOT / "train" / "benchmarks" / "normalization.json"
RECORDS = RESULTS / "normalization"
TARGET = 0.02  # the span's 95 % interval must lie within ±2 % of the span
MIN_SPAN = 1.0  # the upper reference must beat the lower by this much (return units) to normalize
MIN_EPISODES = 20  # before an interval is trusted
RANDOM_CHUNK = 1000  # episodes of the random policy per chunk (cheap: a few batches)
RANDOM_MAX = 20 * RANDOM_CHUNK
PRIOR_CPU_S = {"takeoff": 1.0, "skim": 30.0}  # a planner episode's CPU s before one is measured (other tasks: 30)
SCHEMA = "skimmer-normalization/1"


# --- statistics ---------------------------------------------------------------------------------
def mean_interval(x: Sequence[float]) -> dict[str, Any]:
    """Mean, standard deviation, n and the mean's 95 % Student-t interval of ``x`` (``None`` where
    undefined: the mean of no episode, the spread of one)."""
    from scipy import stats  # type: ignore[import-untyped]

    a = np.asarray(x, dtype=np.float64)
    n = len(a)
    if n < 2:
        return {"mean": float(a[0]) if n else None, "sd": None, "n": n, "ci95": None, "half_width": None}
    mean, sd = float(a.mean()), float(a.std(ddof=1))
    half = float(stats.t.ppf(0.975, n - 1) * sd / math.sqrt(n))
    return {"mean": mean, "sd": sd, "n": n, "ci95": [mean - half, mean + half], "half_width": half}


def span_interval(lower: dict[str, Any], upper: dict[str, Any]) -> Optional[dict[str, Any]]:
    """The span ``upper − lower`` and its 95 % interval: the two means' half-widths combined in
    quadrature (independent episodes), and the half-width relative to the span; ``None`` while
    either end has fewer than two episodes."""
    if lower["half_width"] is None or upper["half_width"] is None:
        return None
    span = float(upper["mean"]) - float(lower["mean"])
    half = math.hypot(float(lower["half_width"]), float(upper["half_width"]))
    rel = half / abs(span) if span != 0 else math.inf
    return {"value": span, "ci95": [span - half, span + half], "half_width": half, "relative_half_width": rel}


# --- the references ------------------------------------------------------------------------------
def reference_settings(env_id: str, suite_path: Path = ROOT / "train" / "benchmarks" / "default.yml") -> dict[str, Any]:
    """The planner's keyword arguments for ``env_id``: the suite's common and task settings, from
    the exact state (``nominal=False``), on one thread; and the suite's settings for the level only
    where the exact-state planner draws noise (actuation noise, ripples): there a level's smaller
    ``samples`` pays for the noise draws per candidate. A sensing-only level's exact state is the
    nominal task's, so it gets the nominal task's planner, and "1" is the same controller."""
    import yaml

    suite = dict(yaml.safe_load(Path(suite_path).read_text()) or {})
    planner = dict(suite.get("planner") or {})
    task = skimmer.task_of(env_id)
    kw = {**dict(planner.get("common") or {}), **dict(planner.get(task) or {})}
    if _draws_noise(env_id):
        kw.update(dict(planner.get(env_id) or {}))
    kw.update({"nominal": False, "threads": 1})
    return kw


def _draws_noise(env_id: str) -> bool:
    """Whether the level's dynamics are stochastic (the planner then scores noise draws)."""
    import gymnasium as gym

    env = gym.make(env_id)
    config = dict(env.unwrapped.config)  # type: ignore[attr-defined]
    env.close()
    act, dist = dict(config.get("actuation", {})), dict(config.get("disturbance", {}))
    return (
        float(act.get("q_noise", 0.0)) > 0
        or float(act.get("p_noise", 0.0)) > 0
        or float(dist.get("kick_prob", 0.0)) > 0
    )


def _record_path(out: Path, reference: str, env_id: str) -> Path:
    from train.benchmark.run import slug

    return out / f"{reference}__{slug(env_id)}.json"


def _fresh(env_id: str, reference: str, settings: dict[str, Any]) -> dict[str, Any]:
    from train.provenance import commit, level_fingerprint

    return {
        "schema": SCHEMA,
        "level": env_id,
        "reference": reference,
        "settings": settings,
        "seed": NORMALIZATION_SEED,
        "fingerprint": level_fingerprint(env_id),
        "commit": commit(),
        "episodes": {"ret": [], "success": [], "cpu_s": 0.0},
    }


def _load(path: Path, fresh: dict[str, Any]) -> dict[str, Any]:
    """The record at ``path`` if it was made for the same level, fingerprint and settings; else
    ``fresh`` (an old record is renamed ``.stale``, not deleted)."""
    if not path.exists():
        return fresh
    rec = dict(json.loads(path.read_text()))
    same = all(rec.get(k) == fresh[k] for k in ("schema", "level", "reference", "settings", "seed", "fingerprint"))
    if same:
        return rec
    stale = path.with_suffix(".json.stale")
    path.rename(stale)
    print(f"{path.name}: made for another level, fingerprint or settings; set aside as {stale.name}", flush=True)
    return fresh


def _extend(rec: dict[str, Any], ret: Sequence[float], success: Sequence[bool], cpu_s: float) -> None:
    """Appends episodes (seeded ``rec["seed"] + k`` in order) to a record's columns."""
    eps = rec["episodes"]
    eps["ret"] = list(eps["ret"]) + [float(r) for r in ret]
    eps["success"] = list(eps["success"]) + [bool(x) for x in success]
    eps["cpu_s"] = float(eps["cpu_s"]) + float(cpu_s)


def _random_chunk(rec: dict[str, Any], n: int) -> None:
    from train.evaluate import evaluate

    t0 = time.process_time()
    start = len(rec["episodes"]["ret"])
    res = evaluate(rec["level"], "random", n, int(rec["seed"]) + start, threads=1, per_episode=True)
    pe = res["per_episode"]
    _extend(rec, pe["ret"], pe["success"], time.process_time() - t0)


def _planner_chunk(rec: dict[str, Any], n: int) -> None:
    from skimmer.tools.planner import Planner

    t0 = time.process_time()
    start = len(rec["episodes"]["ret"])
    pl = Planner(rec["level"], **dict(rec["settings"]))
    try:
        eps = [pl.episode(int(rec["seed"]) + k) for k in range(start, start + n)]
    finally:
        pl.close()
    _extend(rec, [e["ret"] for e in eps], [e["success"] for e in eps], time.process_time() - t0)
    rec["episodes"]["fallbacks"] = int(rec["episodes"].get("fallbacks", 0)) + sum(int(e["fallbacks"]) for e in eps)


def _n(rec: dict[str, Any]) -> int:
    return len(rec["episodes"]["ret"])


def _stats(rec: dict[str, Any]) -> dict[str, Any]:
    return mean_interval(rec["episodes"]["ret"])


def constants(lower: dict[str, Any], upper: dict[str, Any], target: float = TARGET) -> dict[str, Any]:
    """One level's entry of the constants file from its two reference records."""
    lo, hi = _stats(lower), _stats(upper)
    span = span_interval(lo, hi)
    n_hi = hi["n"]
    if span is None or n_hi < MIN_EPISODES or lo["n"] < MIN_EPISODES:
        why: Optional[str] = f"too few episodes ({lo['n']} lower, {n_hi} upper; at least {MIN_EPISODES} each)"
    elif span["value"] < MIN_SPAN:
        why = f"the upper reference beats the lower by {span['value']:.2f} < {MIN_SPAN:g} return units"
    elif span["relative_half_width"] > target:
        why = (
            f"the span's 95 % interval is ±{100 * span['relative_half_width']:.1f} % of the span after "
            f"{n_hi} upper episodes (target ±{100 * target:g} %)"
        )
    else:
        why = None

    def side(rec: dict[str, Any], st: dict[str, Any], policy: str) -> dict[str, Any]:
        eps, n = rec["episodes"], _n(rec)
        return {
            "policy": policy,
            "settings": rec["settings"],
            "seeds": [int(rec["seed"]), int(rec["seed"]) + n - 1] if n else None,
            "cpu_s": float(eps["cpu_s"]),
            "success_rate": float(np.mean(eps["success"])) if n else None,
            **st,
        }

    return {
        "level": lower["level"],
        "fingerprint": lower["fingerprint"],
        "lower": side(lower, lo, "random"),
        "upper": side(upper, hi, "planner from the exact state"),
        "span": span,
        "normalized": why is None,
        "raw_because": why,
    }


def _cost_left(rec: dict[str, Any], lo: dict[str, Any], target: float) -> float:
    """CPU seconds the upper reference still needs to meet ``target`` (its share of the span's
    variance scaled to the episodes it needs); ``inf`` when it cannot be estimated yet."""
    n = _n(rec)
    if n < MIN_EPISODES:  # first the minimum, everywhere: its cost, or a guess before any episode
        per = float(rec["episodes"]["cpu_s"]) / n if n else PRIOR_CPU_S.get(skimmer.task_of(str(rec["level"])), 30.0)
        return (MIN_EPISODES - n) * per
    hi = _stats(rec)
    span = hi["mean"] - lo["mean"]
    if span < MIN_SPAN:
        return math.inf
    allowed = (target * span) ** 2 - lo["half_width"] ** 2
    if allowed <= 0:
        return math.inf
    need = n * hi["half_width"] ** 2 / allowed
    per = float(rec["episodes"]["cpu_s"]) / n
    return max(need - n, 0.0) * per


# --- running -------------------------------------------------------------------------------------
def run(
    out: Path,
    levels: Sequence[str],
    cpu_hours: float,
    target: float = TARGET,
    chunk: Optional[dict[str, int]] = None,
) -> dict[str, dict[str, Any]]:
    """Runs reference episodes into ``out`` (see the module doc) until every level meets
    ``target`` or ``cpu_hours`` of CPU time are spent; returns the constants reached so far."""
    out.mkdir(parents=True, exist_ok=True)
    chunk = {"takeoff": 10, "skim": 1, **(chunk or {})}
    budget = cpu_hours * 3600.0
    recs: dict[str, dict[str, dict[str, Any]]] = {}
    for env_id in levels:
        lower = _load(_record_path(out, "random", env_id), _fresh(env_id, "random", {"policy": "random"}))
        upper = _load(_record_path(out, "planner", env_id), _fresh(env_id, "planner", reference_settings(env_id)))
        recs[env_id] = {"random": lower, "planner": upper}
    c0 = time.process_time()  # the budget is the episodes': reading the records is not counted
    while time.process_time() - c0 < budget:
        for env_id in levels:  # the lower end first: cheap, and what the upper needs depends on it
            lower, lo = recs[env_id]["random"], _stats(recs[env_id]["random"])
            planned = _n(recs[env_id]["planner"]) > 0  # the span is known once the upper end has begun
            span = abs(_stats(recs[env_id]["planner"])["mean"] - lo["mean"]) if planned else 0.0
            # at most a quarter of the span's variance budget for the lower end
            wide = planned and lo["half_width"] > 0.5 * target * max(span, MIN_SPAN)
            if lo["n"] == 0 or (lo["n"] < RANDOM_MAX and wide):
                _random_chunk(lower, RANDOM_CHUNK)
                write_json(_record_path(out, "random", env_id), lower, indent=None)
        todo: dict[str, float] = {}
        for env_id in levels:
            upper = recs[env_id]["planner"]
            left = _cost_left(upper, _stats(recs[env_id]["random"]), target)
            if _n(upper) < MIN_EPISODES or 0 < left < math.inf:
                todo[env_id] = left
        if not todo:
            break
        env_id = min(todo, key=lambda lv: (todo[lv], lv))  # the cheapest to finish first
        upper = recs[env_id]["planner"]
        _planner_chunk(upper, chunk.get(skimmer.task_of(env_id), 1))
        write_json(_record_path(out, "planner", env_id), upper, indent=None)
        span = constants(recs[env_id]["random"], upper, target)["span"]
        at = f"span {span['value']:.2f} ±{100 * span['relative_half_width']:.1f} %" if span else "no span yet"
        print(
            f"{env_id}: {_n(upper)} planner episodes, {at}, {(time.process_time() - c0) / 3600:.2f} CPU-h spent",
            flush=True,
        )
    return {lv: constants(recs[lv]["random"], recs[lv]["planner"], target) for lv in levels}


def _records(folder: Path) -> dict[str, dict[str, dict[str, Any]]]:
    by: dict[str, dict[str, dict[str, Any]]] = {}
    for p in sorted(folder.glob("*__*.json")):
        rec = dict(json.loads(p.read_text()))
        by.setdefault(str(rec["level"]), {})[str(rec["reference"])] = rec
    return by


def promote(
    folder: Path, constants_path: Path = CONSTANTS, records: Path = RECORDS, target: float = TARGET
) -> dict[str, Any]:
    """Writes the constants file from the records in ``folder`` and copies the records into
    ``records`` (both atomically; the records first, so the file never names records that are not
    there)."""
    by = _records(folder)
    levels = {}
    for lv in sorted(set(by) | {t["id"] for t in skimmer.tasks()}):  # every id, even with no episode yet
        r = by.get(lv, {})
        lower = r.get("random") or _fresh(lv, "random", {"policy": "random"})
        upper = r.get("planner") or _fresh(lv, "planner", reference_settings(lv))
        levels[lv] = constants(lower, upper, target)
    if Path(folder).resolve() != Path(records).resolve():
        records.mkdir(parents=True, exist_ok=True)
        for p in sorted(folder.glob("*__*.json")):
            tmp = records / f".{p.name}.tmp"
            shutil.copyfile(p, tmp)
            tmp.replace(records / p.name)
    data = {
        "schema": SCHEMA,
        "doc": "train/benchmark/normalization.py (module doc): how each constant was obtained",
        "command": "python -m train.benchmark.normalization run --out runs/normalization; python -m train.benchmark.normalization promote runs/normalization",
        "seed": NORMALIZATION_SEED,
        "target": target,
        "min_span": MIN_SPAN,
        "records": str(Path(records).resolve().relative_to(ROOT))
        if Path(records).resolve().is_relative_to(ROOT)
        else str(records),
        "levels": levels,
    }
    write_json(constants_path, data)
    return data


def load_constants(path: Path = CONSTANTS, check_fingerprints: bool = True) -> dict[str, Any]:
    """The constants file, with its ``path`` (relative to the checkout where it lies inside) and
    ``sha256``; a missing file gives no level (every level is then reported in raw returns). With
    ``check_fingerprints``, a level whose fingerprint differs from the level's now, or that is no
    longer registered, is marked not normalized (``raw_because`` says so)."""
    import hashlib

    path = Path(path)
    shown = str(path.resolve().relative_to(ROOT)) if path.resolve().is_relative_to(ROOT) else str(path)
    if not path.exists():
        return {"schema": SCHEMA, "path": shown, "sha256": None, "levels": {}}
    blob = path.read_bytes()
    data = dict(json.loads(blob))
    data.update({"path": shown, "sha256": hashlib.sha256(blob).hexdigest()})
    if check_fingerprints:
        from train.provenance import level_fingerprint

        for lv, c in data["levels"].items():
            try:
                now = level_fingerprint(lv)
            except Exception as e:  # an id that is no longer registered
                now = f"unavailable ({type(e).__name__})"
            if now != c["fingerprint"]:
                c["normalized"] = False
                c["raw_because"] = "the level changed since its constants were made (its fingerprint differs)"
    return data


def _status(folder: Path, target: float) -> None:
    """One line per registered level: its constants so far, or which reference has no episode yet."""
    recs = _records(folder)
    for lv in sorted(set(recs) | {t["id"] for t in skimmer.tasks()}):
        r = recs.get(lv, {})
        if not {"random", "planner"} <= set(r):
            missing = " and ".join(k for k in ("random", "planner") if k not in r)
            print(f"{lv:34s} no {missing} episodes yet")
        else:
            c = constants(r["random"], r["planner"], target)
            lo, hi, span = c["lower"], c["upper"], c["span"]
            rel = f"±{100 * span['relative_half_width']:.1f} %" if span else "—"
            print(
                f"{lv:34s} lower {lo['mean']:9.2f} (n {lo['n']:5d})  upper {hi['mean'] or math.nan:9.2f} "
                f"(n {hi['n']:4d}, {hi['cpu_s'] / 3600:.2f} CPU-h)  span {rel}"
                f"  {'normalized' if c['normalized'] else 'raw: ' + str(c['raw_because'])}"
            )


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(description="the benchmark's fixed normalization constants (module doc)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run reference episodes (resumes)")
    r.add_argument("--out", type=Path, default=RUNS / "normalization")
    r.add_argument("--levels", nargs="*", default=None, help="env ids (default: every id)")
    r.add_argument("--cpu-hours", type=float, default=1.0)
    r.add_argument("--target", type=float, default=TARGET)
    s = sub.add_parser("status", help="where each level stands")
    s.add_argument("folder", type=Path, nargs="?", default=RUNS / "normalization")
    s.add_argument("--target", type=float, default=TARGET)
    p = sub.add_parser("promote", help="write the constants file from the records")
    p.add_argument("folder", type=Path, nargs="?", default=RUNS / "normalization")
    p.add_argument("--target", type=float, default=TARGET)
    args = ap.parse_args(argv)
    if args.cmd == "run":
        lv = list(args.levels) if args.levels else [t["id"] for t in skimmer.tasks()]
        run(args.out, lv, args.cpu_hours, args.target)
        _status(args.out, args.target)
    elif args.cmd == "status":
        _status(args.folder, args.target)
    else:
        data = promote(args.folder, target=args.target)
        print(
            f"{CONSTANTS.relative_to(ROOT)}: {sum(c['normalized'] for c in data['levels'].values())} of {len(data['levels'])} levels normalized"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
