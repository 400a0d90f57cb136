"""Property-based tests (hypothesis): random valid configs and action sequences."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import skimmer
from skimmer import _core

configs = st.fixed_dictionaries(
    {
        "n_legs": st.sampled_from([2, 4]),
        "r": st.floats(0.0, 1.0),
        "frequency": st.floats(10.0, 500.0),
        # F = n·2πσR must carry the weight (σ > 0.030 N/m with 2 legs): below that the model,
        # which has no buoyancy, lets the claw sink without bound — physics, not a bug.
        "sigma": st.floats(0.035, 0.2),
        "wetted": st.booleans(),
        "meniscus": st.sampled_from(["literal", "symmetric"]),
        "q_max": st.floats(0.5, 8.0),
        "force_max": st.floats(0.5, 10.0),
    }
)
actions = st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=1, max_size=25)


def surface_potential(c: dict[str, float], y: float, meniscus: str, wetted: bool, attached: bool) -> float:
    """U(y) = −∫₀^y S dy' for an attached claw (numerical, piecewise on the branches of S)."""
    if not attached:
        return 0.0
    F, H, R = c["F"], c["H"], c["r_claw"]

    def S(v: float) -> float:
        if v < -H:
            return F
        if v < 0:
            z = (abs(v) - H) / R if meniscus == "symmetric" else (v - H) / R
            return F / math.cosh(z)
        if v <= H:
            return -F / math.cosh((v - H) / R)
        return -F if wetted else 0.0

    edges = sorted({0.0, y, *[e for e in (-H, H) if min(0.0, y) < e < max(0.0, y)]})
    total = 0.0
    for a, b in itertools.pairwise(edges):
        xs, ws = np.polynomial.legendre.leggauss(20)
        mid, half = (a + b) / 2, (b - a) / 2
        total += half * sum(w * S(mid + half * x) for x, w in zip(xs, ws))
    return -total if y >= 0 else total


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=configs, acts=actions, seed=st.integers(0, 2**31))
def test_random_configs_and_actions_stay_finite_and_consistent(cfg: dict, acts: list, seed: int) -> None:
    env = _core.Env("takeoff", dict(cfg, rtol=1e-6, horizon=1000))
    c = env.constants
    obs = env.reset(seed)
    for a in acts:
        obs, rew, term, trunc, info = env.step(np.array(a))
        assert np.all(np.isfinite(obs)) and math.isfinite(rew)
        # The contact state is never impossible: attached claws sit at or below +H (or above it
        # only when wetted); airborne ones above the water.
        if info["attached"]:
            assert info["y"] <= c["H"] * (1 + 1e-9) or cfg["wetted"]
            assert abs(info["y"]) < 100 * c["H"]  # bounded while attached
        else:
            assert info["y"] >= -1e-12
        assert obs[3] == (1.0 if info["attached"] else 0.0)
        if term or trunc:
            break


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(q=st.floats(0.0, 4.0), p=st.floats(0.0, 2.0), legs=st.sampled_from([2, 4]),
       meniscus=st.sampled_from(["literal", "symmetric"]), y0f=st.floats(-1.0, 0.9))
def test_energy_gain_never_exceeds_wing_work(q: float, p: float, legs: int, meniscus: str, y0f: float) -> None:
    """Kinetic + potential energy gained ≤ mechanical work of the wing force (drags only remove
    energy), per wingbeat, while attached throughout the wingbeat."""
    c = skimmer.constants(n_legs=legs)
    m = c["weight"] / 9.81
    wetted = True  # the meniscus never breaks: the energy balance holds over every wingbeat
    r = skimmer.simulate(q, p, 8, legs=legs, meniscus=meniscus, y0=y0f * c["H"], rtol=1e-10, wetted=wetted)

    def energy(k: int) -> float:
        y = r["y"][k]
        return 0.5 * m * (r["xdot"][k] ** 2 + r["ydot"][k] ** 2) + c["weight"] * y + surface_potential(
            c, y, meniscus, wetted, True)

    scale = c["F"] * c["H"]
    for k in range(8):
        gained = energy(k + 1) - energy(k)
        work = r["wing_work"][k + 1] - r["wing_work"][k]
        assert gained <= work + 1e-6 * scale, (k, gained, work)


EXTREMES = [
    {"r": 0.0}, {"r": 1.0}, {"frequency": 10.0}, {"frequency": 500.0},
    {"r_claw": 5e-6}, {"r_claw": 1e-3}, {"sigma": 1e-4}, {"sigma": 1.0},
    {"n_legs": 2}, {"wetted": True}, {"n_legs": 2, "wetted": True, "r": 1.0, "frequency": 500.0},
]


@pytest.mark.parametrize("extra", EXTREMES, ids=lambda d: ",".join(f"{k}={v}" for k, v in d.items()))
@pytest.mark.parametrize("task", ["takeoff", "skim"])
def test_extreme_parameters_never_hang_or_nan(task: str, extra: dict) -> None:
    """The per-wingbeat step/event budget bounds the work: every step returns, finite, and a
    budget overrun is a truncation flagged in info (never an infinite loop)."""
    env = _core.Env(task, dict(extra, horizon=60))
    rng = np.random.default_rng(0)
    env.reset(1)
    for _ in range(60):
        obs, rew, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
        assert np.all(np.isfinite(obs)) and math.isfinite(rew)
        if info["budget_exceeded"]:
            assert trunc
        if term or trunc:
            env.reset(None)
