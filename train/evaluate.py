"""Evaluate a policy (a saved SB3 model or a baseline) on K held-out episodes.

    python -m train.evaluate --env skimmer/Takeoff-v1 --policy results/takeoff_ppo/best_model.zip \
        --episodes 1000 --seed 2000000 --json runs/eval_takeoff.json

``--policy`` is a controller name (``random``, ``constant`` = the best constant action,
``beetle``, ``feedback``, ``resonance_pumping``, ``damped_skim``; see ``skimmer.controllers`` and
``train/baselines.py``), the path of a saved SB3 model (``.zip``; VecNormalize statistics next to
it, ``<stem>_vecnormalize.pkl`` or ``vecnormalize.pkl``, are loaded when present) or an RLlib
checkpoint folder (``python -m train.rllib_train``; needs ``ray[rllib]``; deterministic = the
Gaussian mean). Every policy runs the same episodes through the same loop,
``skimmer.rollout.rollout``. A saved model is loaded with the library that trained it: ``--lib
sb3|sbx``, else the ``lib`` of the ``train_meta.json`` beside it, else the module of the policy
class in the zip (an sbx-rl model's is ``sbx.*``; :func:`skimmer.learners.lib_of_model`), else sb3.

**Episodes.** Episode k (k = 0 … K−1) starts from ``reset(seed=S + k)``, S = ``--seed``
(default 2 000 000, disjoint from the training seeds 0 … n_envs−1, the EvalCallback's
1 000 000 + k and the constant grid search's 3 000 000 + k), batched on the native vector env
(the results do not depend on the batch size or the thread count; see ``skimmer.rollout``).
Deterministic policies (``model.predict(deterministic=True)``).

**JSON keys** (``--json``): ``env_id, policy, episodes, seeds`` ([first, last]),
``env_kwargs, perturb_start``, ``successes``, ``success_rate`` and ``success_ci95`` (Wilson),
which every task reports; the task's own metrics (``skimmer.registry.metrics``:
the core's list, e.g. ``success_rate``, ``takeoff_ms_median`` on Takeoff, ``speed_ms_mean`` on
Skim; ``python -m skimmer.tools.catalog`` prints each task's), each with its 95 % interval under
:func:`ci_key` (Wilson score for a rate, percentile bootstrap with 2000 resamples for a median or
p90, normal for a mean; every interval from ``scipy.stats``); the means and intervals
(``<name>_mean``, ``<name>_ci95``) of ``return``, ``length`` (wingbeats), ``effort`` (Σ
``info["effort"]``, units of m g / f) and ``wing_energy_uj`` (Σ ``info["wing_energy"]`` in µJ;
``wing_energy_j_mean`` in J), which every task reports; ``budget_exceeded`` (episodes truncated
by the integrator budget); ``wall_s``. ``--per-episode`` adds the per-episode arrays.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import stats  # type: ignore[import-untyped]

from skimmer import controllers
from skimmer.cli import add_env_kwargs, call
from skimmer.policy import BatchPolicy, ModelPolicy, load
from skimmer.registry import metrics
from skimmer.rollout import QUANTILES, Episodes, rollout
from train import EVAL_SEED, baselines, markdown_table

__all__ = [
    "wilson_interval",
    "mean_ci",
    "quantile_ci",
    "rollout",
    "summarize",
    "evaluate",
    "ModelPolicy",
    "load_policy",
    "table",
    "main",
]  # rollout: re-exported from skimmer.rollout

CONFIDENCE = 0.95
N_BOOT = 2000


# --- statistics (scipy.stats) -----------------------------------------------------------------
def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (``scipy.stats.binomtest``)."""
    if n <= 0:
        return (0.0, 1.0)
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return (float(ci.low), float(ci.high))


def mean_ci(
    x: NDArray[np.floating[Any]], confidence: float = CONFIDENCE
) -> tuple[Optional[float], Optional[list[float]]]:
    """Mean and its normal-approximation interval (``scipy.stats.norm``; None for an empty sample)."""
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return None, None
    m = float(x.mean())
    if x.size < 2:
        return m, [m, m]
    half = float(stats.norm.ppf(0.5 + confidence / 2)) * float(x.std(ddof=1)) / float(np.sqrt(x.size))
    return m, [m - half, m + half]


def quantile_ci(
    x: NDArray[np.floating[Any]], q: float, n_boot: int = N_BOOT, seed: int = 0, confidence: float = CONFIDENCE
) -> tuple[Optional[float], Optional[list[float]]]:
    """Quantile ``q`` (0.5 = median) and its percentile-bootstrap interval (``scipy.stats.bootstrap``)."""
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return None, None
    est = float(np.quantile(x, q))
    if x.size < 2:
        return est, [est, est]
    res = stats.bootstrap(
        (x,),
        lambda s, axis: np.quantile(s, q, axis=axis),
        n_resamples=n_boot,
        vectorized=True,
        method="percentile",
        confidence_level=confidence,
        rng=np.random.default_rng(seed),
    )
    return est, [float(res.confidence_interval.low), float(res.confidence_interval.high)]


def ci_key(name: str) -> str:
    """The key of a metric's 95 % interval: ``success_rate`` → ``success_ci95``, ``speed_ms_mean``
    → ``speed_ms_ci95``, ``takeoff_ms_median`` → ``takeoff_ms_median_ci95``."""
    for suffix in ("_rate", "_mean"):
        if name.endswith(suffix):
            return name[: -len(suffix)] + "_ci95"
    return name + "_ci95"


def metric(m: dict[str, Any], ep: Episodes) -> tuple[Optional[float], Optional[list[float]]]:
    """One metric of the task (a dict of ``skimmer.registry.metrics``) over the episodes, and its
    95 % interval: Wilson for a rate, normal for a mean, bootstrap for a median or p90; None for
    an empty sample."""
    vals = ep.metric_values(m)
    if m["aggregate"] == "rate":
        n, k = int(vals.size), int(np.count_nonzero(vals))
        return (k / n if n else None), list(wilson_interval(k, n))
    if m["aggregate"] == "mean":
        return mean_ci(vals)
    return quantile_ci(vals, QUANTILES[m["aggregate"]])


def summarize(env_id: str, ep: Episodes) -> dict[str, Any]:
    """The metrics of :func:`rollout`'s per-episode arrays: the task's own
    (``skimmer.registry.metrics``, each with :func:`ci_key`), then what every task reports (see
    the module doc)."""
    n, k = int(ep.success.size), int(ep.success.sum())
    r: dict[str, Any] = {"episodes": n, "successes": k, "success_rate": k / n if n else None}
    r["success_ci95"] = list(wilson_interval(k, n))
    means: list[tuple[str, NDArray[Any]]] = [
        ("return", ep.ret),
        ("length", ep.length),
        ("effort", ep.effort),
        ("wing_energy_uj", 1e6 * ep.energy),
    ]
    for name, vals in means:
        r[f"{name}_mean"], r[f"{name}_ci95"] = mean_ci(vals)
    for m in metrics(env_id):
        r[m["name"]], r[ci_key(m["name"])] = metric(m, ep)
    r["wing_energy_j_mean"] = float(ep.energy.mean()) if n else None
    r["budget_exceeded"] = int(ep.budget_exceeded.sum())
    return r


def evaluate(
    env_id: str,
    policy: "str | BatchPolicy",
    episodes: int = 1000,
    seed: int = EVAL_SEED,
    *,
    n_envs: int = 256,
    threads: Optional[int] = None,
    env_kwargs: Optional[dict[str, Any]] = None,
    perturb_start: float = 0.0,
    per_episode: bool = False,
    lib: Optional[str] = None,
) -> dict[str, Any]:
    """Evaluates ``policy`` (a name or path for :func:`load_policy`, or a batch callable); ``lib``:
    the learner library of a saved model (None: detected, see :class:`ModelPolicy`)."""
    t0 = time.perf_counter()
    name = policy if isinstance(policy, str) else getattr(policy, "name", repr(policy))
    fn = load_policy(policy, env_id, seed=seed, env_kwargs=env_kwargs, lib=lib) if isinstance(policy, str) else policy
    ep = rollout(
        env_id, fn, episodes, seed, n_envs=n_envs, threads=threads, env_kwargs=env_kwargs, perturb_start=perturb_start
    )
    res: dict[str, Any] = {
        "env_id": env_id,
        "policy": str(name),
        "description": getattr(fn, "description", ""),
        "seeds": [seed, seed + episodes - 1],
        "env_kwargs": dict(env_kwargs or {}),
        "perturb_start": perturb_start,
    }
    res.update(summarize(env_id, ep))
    res["wall_s"] = time.perf_counter() - t0
    if per_episode:
        res["per_episode"] = {k: v.tolist() for k, v in ep.arrays().items()}
    return res


# --- policies ---------------------------------------------------------------------------------
def load_policy(
    policy: str,
    env_id: str,
    seed: int = EVAL_SEED,
    env_kwargs: Optional[dict[str, Any]] = None,
    lib: Optional[str] = None,
) -> BatchPolicy:
    """:func:`skimmer.policy.load`, with ``constant`` the best constant action (train.baselines)."""
    if policy == "constant":
        made: BatchPolicy = baselines.make(policy, env_id, seed=seed, env_kwargs=env_kwargs)
        return made
    return load(policy, env_id, seed=seed, env_kwargs=env_kwargs, lib=lib)


# --- table ---------------------------------------------------------------------------------
# What every task reports, whether or not its metrics name it (``info["success"]``, a mean).
SUCCESS_RATE: dict[str, Any] = {"name": "success_rate", "aggregate": "rate", "unit": ""}


def success_metric(env_id: str) -> dict[str, Any]:
    """The task's own ``success_rate`` metric (with its meaning), else :data:`SUCCESS_RATE`."""
    return next((m for m in metrics(env_id) if m["name"] == "success_rate"), SUCCESS_RATE)


def header(m: dict[str, Any], ci: bool = True) -> str:
    """A metric's column header: its name and unit (a rate in %)."""
    unit = "%" if m["aggregate"] == "rate" else m["unit"]
    return str(m["name"]) + (f" {unit}" if unit else "") + (" [95 % CI]" if ci else "")


def cell(m: dict[str, Any], r: dict[str, Any], ci: bool = True) -> str:
    """A metric's value in a result of :func:`summarize` (with its interval): a rate in % with one
    decimal, anything else with four significant digits; "—" where there is none."""
    v, lo_hi = r.get(m["name"]), r.get(ci_key(m["name"])) if ci else None
    if v is None or v != v:
        return "—"
    scale, spec = (100.0, ".1f") if m["aggregate"] == "rate" else (1.0, ".4g")
    s = format(v * scale, spec)
    if lo_hi is not None:
        s += f" [{lo_hi[0] * scale:{spec}}, {lo_hi[1] * scale:{spec}}]"
    return s


# What every task reports after its own metrics: (name, unit), each a mean with its interval.
_TAIL = [("effort_mean", "m g / f"), ("wing_energy_uj_mean", "µJ"), ("return_mean", "")]


def table(results: Sequence[dict[str, Any]]) -> str:
    """A markdown table of evaluation results (one row per result, same task): the task's metrics
    (``skimmer.registry.metrics``), then effort, wing energy and return."""
    if not results:
        return ""
    columns = metrics(results[0]["env_id"])
    names = {m["name"] for m in columns}
    columns += [{"name": n, "unit": u, "aggregate": "mean"} for n, u in _TAIL if n not in names]
    head = ["policy"] + [header(m) for m in columns]
    rows = [[r["policy"]] + [cell(m, r) for m in columns] for r in results]
    return "\n".join(markdown_table(head, rows))


def main(argv: Optional[list[str]] = None) -> list[dict[str, Any]]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="skimmer/Takeoff-v1")
    ap.add_argument(
        "--policy",
        nargs="+",
        default=["feedback"],
        help=f"controller name(s) ({', '.join(controllers.NAMES)}) or model path(s)",
    )
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=EVAL_SEED, help="episode k is seeded seed + k")
    ap.add_argument("--n-envs", type=int, default=256, help="batch size (results do not depend on it)")
    ap.add_argument("--threads", type=int, default=None)
    add_env_kwargs(ap)
    ap.add_argument(
        "--perturb-start",
        type=float,
        default=0.0,
        help="perturbed starts: y = -H + H*U(0,s), ydot = 2pifH*U(-s/2,s/2), xdot = c_min*U(0,s)",
    )
    ap.add_argument("--json", type=Path, default=None, help="write the results (a list if several policies)")
    ap.add_argument("--per-episode", action="store_true", help="add per-episode arrays to the JSON")
    from skimmer.learners import LibraryMissing, xla_single_thread
    from train.flags import add_lib

    add_lib(ap, None, "learner library of the saved models: sb3 or sbx (default: from train_meta.json or the zip)")
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    xla_single_thread()  # an sbx model's jax, as torch: one thread
    try:
        results = [call(evaluate, args, env_id=args.env, policy=p) for p in args.policy]
    except LibraryMissing as e:
        raise SystemExit(f"train.evaluate: {e}") from None
    extra = f", env kwargs {args.env_kwargs}" if args.env_kwargs else ""
    extra += f", perturbed starts (scale {args.perturb_start})" if args.perturb_start else ""
    print(f"{args.env}: {args.episodes} episodes, seeds {args.seed}..{args.seed + args.episodes - 1}{extra}")
    print(table(results))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results[0] if len(results) == 1 else results, indent=2))
        print(f"wrote {args.json}")
    return results


if __name__ == "__main__":
    main()
