"""A benchmark submission that follows ``train.benchmark.submission``'s interface and rules.

    python -m train.benchmark --quick --agent examples.submission_agent:constant_search --out runs/agent_quick

``constant_search`` learns the best constant action of a level from its own training envs: it
tries every action of a 5 × 5 grid over the action box on ``make_env(16)``'s envs for an equal
share of the budget, and returns the one with the highest mean reward per env step. It reads
nothing but what the envs return, and spends no more than its budget.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

GRID = np.linspace(-1.0, 1.0, 5)
N_ENVS = 16


def constant_search(env_id: str, *, make_env: Callable[[int], Any], budget: int, seed: int) -> Callable[[Any], Any]:
    candidates = [np.array([q, p], dtype=np.float32) for q in GRID for p in GRID]
    steps_each = budget // (len(candidates) * N_ENVS)  # env steps per env for one candidate
    if steps_each < 1:
        raise ValueError(f"a budget of {budget} env steps is too small for {len(candidates)} x {N_ENVS} envs")
    venv = make_env(N_ENVS)
    venv.reset()
    scores = []
    for a in candidates:
        total = 0.0
        for _ in range(steps_each):
            _, rewards, _, _ = venv.step(np.tile(a, (N_ENVS, 1)))
            total += float(np.sum(rewards))
        scores.append(total / (steps_each * N_ENVS))
    best = candidates[int(np.argmax(scores))]
    venv.close()

    def policy(obs: Any) -> Any:
        return np.tile(best, (len(obs), 1))

    return policy
