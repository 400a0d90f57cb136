"""Any agent under the benchmark's protocol: ``python -m train.benchmark --agent module:factory``.

An agent is a factory, called once per run (level × seed):

    factory(env_id: str, *, make_env: Callable[[int], VecEnv], budget: int, seed: int) -> policy

- ``make_env(n_envs)`` gives the level's training envs: a stable-baselines3 ``VecEnv`` (the native
  one), seeded from the run's own stream (:func:`train.provenance.run_seeds`; every call a fresh
  block of streams). Every env step of every env it made counts against ``budget`` (env steps, the
  suite's budget for the task); a step past it raises :class:`BudgetExceeded`.
- ``seed`` is the run's model seed, for the agent's own randomness.
- The factory returns the policy to score: a callable from a batch of observations, shape
  ``(n, 4)`` float32, to a batch of actions ``(n, 2)`` in [-1, 1]. It is evaluated as every run
  is (:func:`train.evaluate.evaluate`: the suite's held-out episodes, seeds 2 000 000 + k).

Rules (what a submission may use), the same for every algorithm of the leaderboard:

- only what ``make_env``'s envs give through the ``VecEnv`` interface: observations, rewards,
  dones and infos. No privileged state: their ``get_state``/``set_state`` and the start options
  (``set_options``) are refused, and no other env of the package may be made while training;
- the budget counts every env step, exploration and validation included;
- hyperparameters per task (never per level: the factory may read ``env_id``'s task, not tune on
  its level), found on training seeds only; the held-out seeds are never seen before scoring;
- an initial action bias (a prior on the action, as :class:`skimmer.sb3.ActionBiasInit`) is
  allowed: it is part of the agent, and is documented with it.

``examples/submission_agent.py`` is an agent that follows them.
"""

from __future__ import annotations

import importlib
import time
from typing import Any, Callable

import numpy as np

import skimmer
from train import lazy_attributes

__all__ = ["BudgetExceeded", "load_agent", "agent_run"]


class BudgetExceeded(RuntimeError):
    """An agent stepped its envs past its run's budget."""


def _budgeted_class() -> type:
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class BudgetedVecEnv(VecEnvWrapper):  # type: ignore[misc, unused-ignore]
        """A VecEnv whose steps count against a shared budget, without its privileged calls."""

        def __init__(self, venv: Any, counter: list[int], budget: int) -> None:
            super().__init__(venv)
            self._counter, self._budget = counter, budget

        def reset(self) -> Any:
            return self.venv.reset()

        def step_async(self, actions: Any) -> None:
            if self._counter[0] + self.num_envs > self._budget:
                raise BudgetExceeded(
                    f"the agent asked for env steps {self._counter[0] + 1}..{self._counter[0] + self.num_envs}, "
                    f"past its budget of {self._budget}"
                )
            self._counter[0] += self.num_envs
            self.venv.step_async(actions)

        def step_wait(self) -> Any:
            return self.venv.step_wait()

        def set_options(self, options: Any = None) -> None:
            raise PermissionError("a submission may not choose its episodes' starts (set_options)")

        def get_state(self) -> Any:
            raise PermissionError("a submission may not read the envs' exact state (get_state)")

        def set_state(self, state: Any) -> None:
            raise PermissionError("a submission may not set the envs' state (set_state)")

    BudgetedVecEnv.__qualname__ = "BudgetedVecEnv"
    return BudgetedVecEnv


__getattr__ = lazy_attributes(__name__, BudgetedVecEnv=_budgeted_class)  # importing this module needs no SB3


def load_agent(spec: str) -> Callable[..., Any]:
    """The factory named ``module:attribute`` (``module`` importable, e.g. from the working
    directory or an installed package)."""
    module, sep, attr = spec.partition(":")
    if not sep or not module or not attr:
        raise ValueError(f"--agent must be module:factory, got {spec!r}")
    obj: Any = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    if not callable(obj):
        raise TypeError(f"--agent {spec}: {obj!r} is not callable")
    return obj  # type: ignore[no-any-return]


def agent_run(
    spec: str, env_id: str, budget: int, seeds: dict[str, int]
) -> tuple[Callable[[Any], Any], dict[str, Any]]:
    """Calls the agent ``spec`` for one run; returns its policy and what it used (env steps, envs
    made, the training time)."""
    factory = load_agent(spec)
    wrapper = _budgeted_class()
    counter, made = [0], [0]

    def make_env(n_envs: int) -> Any:
        first = seeds["env_seed"] + made[0]
        made[0] += int(n_envs)
        return wrapper(skimmer.make_vec(env_id, int(n_envs), seed=first, backend="sb3"), counter, budget)

    t0 = time.perf_counter()
    policy = factory(env_id, make_env=make_env, budget=int(budget), seed=int(seeds["model_seed"]))
    if not callable(policy):
        raise TypeError(f"--agent {spec} returned {policy!r}, not a policy (a callable from observations to actions)")
    used = {"env_steps": counter[0], "envs_made": made[0], "train_wall_s": time.perf_counter() - t0}

    def act(obs: Any) -> Any:
        return np.asarray(policy(np.asarray(obs, dtype=np.float32)), dtype=np.float32)

    return act, used
