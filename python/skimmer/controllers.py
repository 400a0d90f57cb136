"""Hand-written controllers (baselines; no learning), all in one registry.

Every controller is a batch policy ``obs (N, 4) float32 -> actions (N, 2) float32``; a single
observation (shape ``(4,)``) is a batch of 1 and gives a single action (shape ``(2,)``), so
``env.step(controller(obs))`` works on one env and ``vec.step(controller(obs))`` on a batch.
Each has a ``name`` and a one-line ``description``. Controllers that think in the lift amplitude
``q = L / (m g)`` and the thrust-to-lift ratio ``p`` take the action map of the env they run on
(``skimmer.action_map(env_id, **config)``, ``env.unwrapped.action_map``, ``vec.action_map``):
no action limits are copied here.

``make(name, env_id, ...)`` builds one by name (``NAMES``):

- ``random``: uniform actions in [-1, 1]² (numpy stream seeded by ``seed``).
- ``constant``: the same (q, p) every wingbeat (``q=…, p=…``; the *best* constant, found by a
  grid search, is ``train.baselines.make("constant", env_id)``).
- ``beetle``: the beetle's nominal open-loop flapping, a constant (q, p):
  Takeoff-v1: ``q = 3.39, p = 0``: the paper's estimate of the beetle's maximal lift,
  ``L_max = 2·(2πσR_claw) + m g = 73.2 µN`` (Suppl. Sec. 3, from the static equilibrium in
  the 2-leg take-off posture), all of it directed into lift as in a stalled vertical take-off
  (the stroke plane angle approaches zero at take-off, Fig. 5B).
  Skim-v1: ``q = 2.5, p = 2``: the body tilted to the end of the body-angle range (thrust
  twice the lift; interfacial flight is thrust-dominated, Suppl. Fig. 4) at the largest lift
  whose chaotic vertical oscillation stays within the observed ≈ 2H peak-to-peak (0.2–0.5 mm)
  without breaking the meniscus (README: q = 2.5 never breaks in 200 wingbeats, q = 2.75 does
  in 30 % of the episodes).
- ``resonance_pumping`` (``feedback`` on Takeoff-v1): full lift while the claw moves up
  (ẏ > 0) or is airborne, none otherwise; no thrust.
- ``damped_skim`` (``feedback`` on Skim-v1): "damped skimming", the opposite of pumping: full
  thrust (p = 2) and full lift (q = 4) while the claw moves down (ẏ ≤ 0 at the start of the
  wingbeat), so the downstroke's lift opposes the motion and damps the oscillation, and half of
  it (q = 2) while it moves up (a full downstroke then would pump it towards +H and break the
  meniscus). Its two levels were picked from a small grid (q_down 3–4, q_up 1–2.5, with and
  without a guard at high y) by mean return on the grid-search seeds; a guard gained nothing
  beyond noise.
- ``feedback``: the task's hand-written feedback, one of the two above.

The model behind ẏ, H and the meniscus is specified in docs/model.md.
"""

from __future__ import annotations

from typing import Any, Callable, Optional, Protocol

import numpy as np
from numpy.typing import ArrayLike

from ._adapter import ActType as Action
from ._adapter import ObsType as Obs
from .make import action_map as action_map_of
from .registry import task_of

__all__ = [
    "ActionMap",
    "Controller",
    "Random",
    "Constant",
    "ResonancePumping",
    "DampedSkim",
    "resonance_pumping",
    "make",
    "NAMES",
    "BEETLE",
    "BEETLE_WHY",
    "FEEDBACK",
    "SKIM_FEEDBACK",
    "TASKS_OF",
    "defined_for",
]

# The beetle's nominal (q, p) per task and the damped-skimming levels (see the module doc).
BEETLE = {"takeoff": (3.39, 0.0), "skim": (2.5, 2.0)}
SKIM_FEEDBACK = {"q_down": 4.0, "q_up": 2.0, "p": 2.0}


class ActionMap(Protocol):
    """The env's map between actions in [-1, 1]² and (q, p), computed in Rust (vectorised):
    ``skimmer.action_map(env_id, **config)``, ``env.unwrapped.action_map``, ``vec.action_map``."""

    def to_qp(self, actions: Any) -> tuple[Any, Any]: ...

    def to_action(self, q: Any, p: Any) -> Any: ...


class Controller:
    """Base class: ``__call__`` takes a batch (or one observation), subclasses implement ``act``."""

    name: str = ""
    description: str = ""

    def __call__(self, obs: ArrayLike) -> Action:
        o = np.asarray(obs, dtype=np.float32)
        a = self.act(o.reshape(-1, 4))
        return a[0] if o.ndim == 1 else a

    def act(self, obs: Obs) -> Action:
        """Actions ``(N, 2)`` for observations ``(N, 4)``."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name}: {self.description}>"


class Random(Controller):
    name = "random"
    description = "uniform random actions in [-1, 1]^2"

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def act(self, obs: Obs) -> Action:
        return self.rng.uniform(-1.0, 1.0, size=(obs.shape[0], 2)).astype(np.float32)


class Constant(Controller):
    """The same (q, p) every wingbeat, through the env's action map."""

    def __init__(self, q: float, p: float, action_map: ActionMap, name: str = "constant", why: str = "") -> None:
        self.q, self.p = float(q), float(p)
        a = action_map.to_action(np.asarray(self.q, dtype=np.float64), np.asarray(self.p, dtype=np.float64))
        self.action = np.asarray(a, dtype=np.float32).reshape(2)
        self.name = name
        self.description = f"constant q = {q:g}, p = {p:g}" + (f" ({why})" if why else "")

    def act(self, obs: Obs) -> Action:
        return np.tile(self.action, (obs.shape[0], 1))


class ResonancePumping(Controller):
    """Full lift while the claw moves up (ẏ > 0) or is airborne, none otherwise; no thrust.

    Pumping in phase with the meniscus spring's rebound breaks the meniscus within a few
    wingbeats at a fraction of the wing effort of constant maximal flapping. Its actions are the
    corners of the action box (q_max or q_min, p_min), so it needs no action map.
    """

    name = "resonance_pumping"
    description = "resonance pumping: q = q_max while ydot > 0 or airborne, else q = q_min; p = p_min"

    def act(self, obs: Obs) -> Action:
        up = (obs[:, 1] > 0.0) | (obs[:, 3] < 0.5)
        return np.stack([np.where(up, 1.0, -1.0), -np.ones(len(obs))], axis=1).astype(np.float32)


class DampedSkim(Controller):
    """Skim-v1 feedback: high lift while the claw moves down, less while it moves up."""

    name = "damped_skim"

    def __init__(self, action_map: ActionMap, q_down: float = 4.0, q_up: float = 2.0, p: float = 2.0) -> None:
        self.action_map = action_map
        self.q_down, self.q_up, self.p = q_down, q_up, p
        self.description = f"damped skimming: p = {p:g}; q = {q_down:g} while ydot <= 0, {q_up:g} while ydot > 0"

    def act(self, obs: Obs) -> Action:
        q = np.where(obs[:, 1] > 0.0, self.q_up, self.q_down).astype(np.float64)
        out = self.action_map.to_action(q, np.full(len(obs), self.p, dtype=np.float64))
        return np.asarray(out, dtype=np.float32).reshape(len(obs), 2)


_pumping = ResonancePumping()


def resonance_pumping(obs: ArrayLike) -> Action:
    """:class:`ResonancePumping` as a plain function (one observation or a batch)."""
    return _pumping(obs)


# --- the registry -----------------------------------------------------------------------------
Factory = Callable[[str, Callable[[], ActionMap], int, dict[str, Any]], Controller]


def _constant(env_id: str, am: Callable[[], ActionMap], seed: int, kw: dict[str, Any]) -> Controller:
    if "q" not in kw or "p" not in kw:
        raise ValueError("the constant controller needs q=… and p=… (the best constant: train.baselines.make)")
    return Constant(kw.pop("q"), kw.pop("p"), am(), kw.pop("name", "constant"), kw.pop("why", ""))


def _task(env_id: str, name: str) -> str:
    task = task_of(env_id)
    defined = TASKS_OF[name]
    if defined is not None and task not in defined:
        raise ValueError(f"the {name} controller is defined for the tasks {', '.join(defined)}, not {task!r}")
    return task


# Why the beetle's constant action on each task is what it is.
BEETLE_WHY = {"takeoff": "the paper's L_max = 73.2 uN, all lift", "skim": "nominal skimming, thrust = 2 lift"}


def _beetle(env_id: str, am: Callable[[], ActionMap], seed: int, kw: dict[str, Any]) -> Controller:
    task = _task(env_id, "beetle")
    q, p = BEETLE[task]
    return Constant(q, p, am(), "beetle", BEETLE_WHY[task])


def _damped(env_id: str, am: Callable[[], ActionMap], seed: int, kw: dict[str, Any]) -> Controller:
    return DampedSkim(am(), **{**SKIM_FEEDBACK, **{k: kw.pop(k) for k in list(kw) if k in SKIM_FEEDBACK}})


# The hand-designed feedback law of each task it is designed for.
FEEDBACK: dict[str, Factory] = {
    "takeoff": lambda env_id, am, seed, kw: ResonancePumping(),
    "skim": _damped,
}


def _feedback(env_id: str, am: Callable[[], ActionMap], seed: int, kw: dict[str, Any]) -> Controller:
    made = FEEDBACK[_task(env_id, "feedback")](env_id, am, seed, kw)
    made.name = "feedback"
    return made


REGISTRY: dict[str, Factory] = {
    "random": lambda env_id, am, seed, kw: Random(seed),
    "constant": _constant,
    "beetle": _beetle,
    "feedback": _feedback,
    "resonance_pumping": lambda env_id, am, seed, kw: ResonancePumping(),
    "damped_skim": _damped,
}
NAMES = tuple(REGISTRY)
# The tasks each controller is designed for (None: any task); ``make`` refuses the others.
TASKS_OF: dict[str, Optional[tuple[str, ...]]] = {
    "random": None,
    "constant": None,
    "beetle": tuple(BEETLE),
    "feedback": tuple(FEEDBACK),
    "resonance_pumping": None,
    "damped_skim": None,
}


def defined_for(name: str, env_id: str) -> bool:
    """Whether the controller ``name`` is designed for ``env_id``'s task (``make`` builds it)."""
    tasks = TASKS_OF[name]
    return tasks is None or task_of(env_id) in tasks


def make(
    name: str,
    env_id: str,
    *,
    seed: int = 0,
    action_map: Optional[ActionMap] = None,
    env_kwargs: Optional[dict[str, Any]] = None,
    **params: Any,
) -> Controller:
    """The controller ``name`` for ``env_id``, a batch policy with ``name`` and ``description``.

    ``action_map`` defaults to that of ``env_id`` under the config overrides ``env_kwargs`` (the
    env it will run on); ``params`` are the controller's own (``q``, ``p`` for ``constant``;
    ``q_down``, ``q_up``, ``p`` for ``damped_skim``).
    """
    task_of(env_id)  # ValueError for an unknown env id
    if name not in REGISTRY:
        raise ValueError(f"unknown controller {name!r}; known: {', '.join(NAMES)}")

    def am() -> ActionMap:
        return action_map if action_map is not None else action_map_of(env_id, **(env_kwargs or {}))

    kw = dict(params)
    made = REGISTRY[name](env_id, am, seed, kw)
    if kw:
        raise ValueError(f"controller {name!r} takes no parameters {', '.join(sorted(kw))}")
    return made
