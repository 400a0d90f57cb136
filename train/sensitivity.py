"""Sensitivity of trained and baseline policies to perturbed starts and parameters (chaos).

    python -m train.sensitivity --env skimmer/Takeoff-v1 --model results/takeoff_ppo/best_model.zip
    python -m train.sensitivity --env skimmer/Skim-v1 --model results/skim_ppo/best_model.zip

Every scenario runs the same policies (trained for the default config; baselines as
defined for it) on the same ``--episodes`` seeds (4 000 000 + k) and reports the metrics of
``train.evaluate``:

- ``default``: the task's own start distribution and parameters (reference row);
- ``start x1``, ``start x2``: perturbed starts through reset options,
  ``y = −H + H·U(0, s)``, ``ẏ = 2πfH·U(−s/2, s/2)``, ``ẋ = c_min·U(0, s)`` with s = 1, 2
  (Takeoff-v1 draws y from −H + H·U(0, 0.2) and ẏ from ±0.1·2πfH, Skim-v1 starts near rest);
- parameters as env kwargs: ``r`` 0.10 / 0.20 (upstroke/downstroke force ratio, default 0.15),
  ``sigma`` 0.060 / 0.085 N/m (surface tension −17 % / +18 %: warm or contaminated water, cold
  water), ``n_legs`` 2 (the take-off posture; the default is 4, the only other value the model allows), and
  ``wetted`` (Wenzel-wetted claws: the meniscus never breaks, so a take-off is impossible and a
  skim cannot break).

The stroke phase at the start cannot be perturbed: the env starts every wingbeat at phase 0
(``phi = 0``) by construction, so that a new action never makes the wing force jump. A random
pre-roll of whole wingbeats would not change it either (each step is exactly one wingbeat); it
would only change the start state, which the start perturbations above sample directly.

Writes ``--json`` (default ``runs/sensitivity_<task>.json``; the committed ones are
``results/sensitivity_<task>.json``): one entry per scenario × policy. Controllers are built for
each scenario's env (its action map); models are loaded once.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Optional

from skimmer import controllers
from skimmer.registry import headline
from train import RUNS, SENSITIVITY_SEED, markdown_table, task_of
from train.evaluate import cell, evaluate, header, load_policy, success_metric

SCENARIOS: list[tuple[str, dict[str, Any], float]] = [
    ("default", {}, 0.0),
    ("start x1", {}, 1.0),
    ("start x2", {}, 2.0),
    ("r = 0.10", {"r": 0.10}, 0.0),
    ("r = 0.20", {"r": 0.20}, 0.0),
    ("sigma = 0.060", {"sigma": 0.060}, 0.0),
    ("sigma = 0.085", {"sigma": 0.085}, 0.0),
    ("n_legs = 2", {"n_legs": 2}, 0.0),
    ("wetted", {"wetted": True}, 0.0),
]


def _shown(env_id: str) -> list[dict[str, Any]]:
    """What a cell shows: the success rate with its interval, then the task's headline metric."""
    return [success_metric(env_id), headline(env_id)]


def _cell(r: dict[str, Any]) -> str:
    rate, head = _shown(r["env_id"])
    return f"{cell(rate, r)}, {cell(head, r, ci=False)} {head['unit']}".rstrip()


def run(
    env_id: str,
    policies: list[str],
    episodes: int = 1000,
    seed: int = SENSITIVITY_SEED,
    scenarios: Optional[list[tuple[str, dict[str, Any], float]]] = None,
) -> list[dict[str, Any]]:
    scenarios = scenarios if scenarios is not None else SCENARIOS
    models = {p: load_policy(p, env_id, seed=seed) for p in policies if p not in controllers.NAMES}
    out = []
    for name, kw, scale in scenarios:
        for p in policies:
            fn = models[p] if p in models else load_policy(p, env_id, seed=seed, env_kwargs=kw)
            r = evaluate(env_id, fn, episodes, seed, env_kwargs=kw, perturb_start=scale)
            r["policy"], r["scenario"] = p, name
            out.append(r)
    return out


def table(results: list[dict[str, Any]]) -> str:
    """One row per scenario, one column per policy (results of one env id)."""
    policies = list(dict.fromkeys(r["policy"] for r in results))
    scen = list(dict.fromkeys(r["scenario"] for r in results))
    rate, head = _shown(results[0]["env_id"])
    what = f"{header(rate)}, {header(head, ci=False)}"
    rows = [
        [s] + [_cell(next(r for r in results if r["scenario"] == s and r["policy"] == p)) for p in policies]
        for s in scen
    ]
    return "\n".join(markdown_table([f"scenario ({what})", *policies], rows))


def main(argv: Optional[list[str]] = None) -> list[dict[str, Any]]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="skimmer/Takeoff-v1")
    ap.add_argument("--model", nargs="*", default=[], help="saved model path(s)")
    ap.add_argument("--baselines", nargs="*", default=["feedback", "constant", "beetle"])
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=SENSITIVITY_SEED)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    task = task_of(args.env)
    results = run(args.env, [str(m) for m in args.model] + list(args.baselines), args.episodes, args.seed)
    print(f"{args.env}: {args.episodes} episodes per cell, seeds {args.seed}..{args.seed + args.episodes - 1}")
    print(table(results))
    path = args.json or RUNS / f"sensitivity_{task}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=1))
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
