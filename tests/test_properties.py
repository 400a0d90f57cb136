"""Property-based tests (hypothesis): random valid configs and action sequences."""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import skimmer
from skimmer import _core

sys.path.insert(0, str(Path(__file__).resolve().parent))
from oracle import Model as OracleModel  # noqa: E402
from oracle import physics_keywords, simulate_oracle  # noqa: E402

configs = st.fixed_dictionaries(
    {
        "n_legs": st.sampled_from([2, 4]),
        "r": st.floats(0.0, 1.0),
        "frequency": st.floats(10.0, 500.0),
        # F = n·2πσR carries the weight (σ > 0.030 N/m with 2 legs), but not always the weight
        # plus the upstroke's downward push r·q·m g: then the model, which has no buoyancy, lets
        # the claw sink far below −H (docs/reliability.md#the-ranges) — physics, not a bug.
        "sigma": st.floats(0.035, 0.2),
        "wetted": st.booleans(),
        "meniscus": st.sampled_from(["literal", "symmetric"]),
        "q_max": st.floats(0.5, 8.0),
        "force_max": st.floats(0.5, 10.0),
    }
)


def can_sink(c: dict[str, float], cfg: dict[str, Any]) -> bool:
    """Whether the claw may be pushed far below −H. Below −H the menisci pull up with F, and the
    most the weight and the upstroke push down with is m g·(1 + r·q), q ≤ min(q_max, force_max).
    Where F holds twice that, the claw arriving at −H at any speed the drags allow (air drag
    alone caps a fall) stops within m/(2·A) ≈ 60 H of it, so |y| < 100 H while attached; below
    that margin, e.g. 2 legs, σ = 0.0352, f = 10 Hz, r = 0.875, q_max = 2, it sinks past 200 H."""
    q_top = min(cfg["q_max"], cfg["force_max"])
    return bool(c["F"] < 2.0 * c["weight"] * (1.0 + c["r"] * q_top))


# Where the behaviour is: mostly the interior of [-1, 1] (three draws in four), sometimes out of
# range (clipped), up to ±3.
component = st.one_of(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(-3, 3))
actions = st.lists(st.tuples(component, component), min_size=1, max_size=25)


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


def assert_state_is_physical(env: Any, obs: np.ndarray, prev: dict[str, Any], info: dict[str, Any]) -> None:
    """The unclipped state after a wingbeat from the state of ``prev`` (the info before it):
    finite and equal to the info's, the observation its clipped scaling, t one period on (or
    kept, on an integrator failure), and speeds grown by no more than the non-dissipative forces
    allow over one period (|ẋ| by p·q·g·T; |ẏ| by (q + 1)·g·T + F/m·T)."""
    c = env.constants
    s = env.state()
    keys = ("t", "x", "xdot", "y", "ydot")
    assert all(math.isfinite(s[k]) for k in keys), s
    assert all(s[k] == info[k] for k in keys) and s["attached"] == info["attached"]
    lim = _core.OBS_LIMIT
    want = np.array(
        [
            np.clip(s["y"] / c["H"], -lim, lim),
            np.clip(s["ydot"] / c["ydot_scale"], -lim, lim),
            np.clip(s["xdot"] / c["c_min"], -lim, lim),
            1.0 if s["attached"] else 0.0,
        ],
        dtype=np.float32,
    )
    assert np.array_equal(obs, want), (obs, want)
    T = c["period"]
    if info["budget_exceeded"]:
        assert all(s[k] == prev[k] for k in keys), "an integrator failure moved the state"
        return
    assert info["beat"] == prev.get("beat", 0) + 1
    assert s["t"] == pytest.approx(info["beat"] * T, rel=1e-12) and s["t"] - prev["t"] == pytest.approx(T, rel=1e-9)
    g = env.config["physics"]["gravity"]
    q, p, m = info["q"], info["p"], c["weight"] / g
    assert abs(s["xdot"]) <= abs(prev["xdot"]) + p * q * g * T + 1e-3 * c["c_min"]
    ay = (q + 1) * g + c["F"] / m
    assert abs(s["ydot"]) <= abs(prev["ydot"]) + ay * T + 1e-3 * c["ydot_scale"]
    # so |y| stays bounded while attached: it moves at most |ẏ₀|·T + ½·a_y·T² in a wingbeat
    assert abs(s["y"] - prev["y"]) <= abs(prev["ydot"]) * T + 0.5 * ay * T * T + 1e-3 * c["H"]


SINKS = {
    "n_legs": 2,
    "r": 0.875,
    "frequency": 10.0,
    "sigma": 0.0352,
    "wetted": False,
    "meniscus": "literal",
    "q_max": 2.0,
    "force_max": 10.0,
}


def run_random_episode(cfg: dict, acts: list, seed: int) -> float:
    """Steps ``acts`` from ``reset(seed)`` of a Takeoff config and checks what the model
    guarantees for every accepted config; returns the largest |y|/H while attached."""
    env = _core.Env("takeoff", dict(cfg, rtol=1e-6, horizon=1000))
    c = env.constants
    obs, prev = env.reset(seed)
    deepest = 0.0
    for a in acts:
        obs, rew, term, trunc, info = env.step(np.array(a))
        assert np.all(np.isfinite(obs)) and math.isfinite(rew)
        # The observation clips ±inf to ±100, so also the unclipped state: finite, physical
        # (speeds and the height move no more per wingbeat than the forces allow).
        assert_state_is_physical(env, obs, prev, info)
        prev = info
        # The contact state is never impossible: attached claws sit at or below +H (or above it
        # only when wetted); airborne ones above the water.
        if info["attached"]:
            assert info["y"] <= c["H"] * (1 + 1e-9) or cfg["wetted"]
            deepest = max(deepest, abs(info["y"]) / c["H"])
        else:
            assert info["y"] >= -1e-12
        assert obs[3] == (1.0 if info["attached"] else 0.0)
        if term or trunc:
            break
    return deepest


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=configs, acts=actions, seed=st.integers(0, 2**31))
# menisci that barely carry the weight: the claw sinks past 200 H, which the model accepts
@example(cfg=SINKS, acts=[(1.0, 0.0), (-1.0, 0.0), (-1.0, 0.0)], seed=0)
def test_random_configs_and_actions_stay_finite_and_consistent(cfg: dict, acts: list, seed: int) -> None:
    """Every accepted config, those that sink without bound included: finite, physical steps."""
    run_random_episode(cfg, acts, seed)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    cfg=configs.filter(lambda cfg: not can_sink(_core.Env("takeoff", cfg).constants, cfg)),
    acts=actions,
    seed=st.integers(0, 2**31),
)
def test_configs_whose_menisci_hold_the_claw_keep_it_within_100_H(cfg: dict, acts: list, seed: int) -> None:
    """Where F holds twice the largest downward push (``can_sink`` is false), |y| < 100 H while
    attached; the configs that can sink are left to the test above."""
    assert run_random_episode(cfg, acts, seed) < 100


def test_the_sinking_example_is_accepted_and_sinks_past_100_H() -> None:
    """The config that made the 100 H bound fail: accepted, finite, and deeper than 100 H."""
    c = _core.Env("takeoff", SINKS).constants
    assert c["F"] > c["weight"] and can_sink(c, SINKS)
    assert run_random_episode(SINKS, [(1.0, 0.0), (-1.0, 0.0), (-1.0, 0.0)], 0) > 100


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    q=st.floats(0.0, 8.0),
    p=st.floats(0.0, 2.0),
    legs=st.sampled_from([2, 4]),
    meniscus=st.sampled_from(["literal", "symmetric"]),
    y0f=st.floats(-1.0, 0.9),
    wetted=st.booleans(),
)
@example(q=6.5, p=1.0, legs=4, meniscus="literal", y0f=-1.0, wetted=False)  # a break at t·f ≈ 1.27
@example(q=4.0, p=0.5, legs=2, meniscus="symmetric", y0f=0.5, wetted=False)  # a break after ~5.6 wingbeats
@example(q=6.5, p=1.0, legs=4, meniscus="literal", y0f=-1.0, wetted=True)  # the same lift, never a break
def test_energy_gain_never_exceeds_wing_work(
    q: float, p: float, legs: int, meniscus: str, y0f: float, wetted: bool
) -> None:
    """Kinetic + potential + surface energy gained ≤ mechanical work of the wing force, per
    wingbeat, attached, airborne or breaking in between.

    E = ½m(ẋ² + ẏ²) + m g y + U(y), with U(y) = −∫₀^y S dy' while attached and 0 airborne
    (docs/model.md#surface-tension: S = 0 airborne). The drags only remove energy. A break
    (docs/model.md#contact: y = +H, the claw becomes airborne) drops U from U(H) = F·R·gd(H/R)
    > 0, the energy stored in the stretched menisci, to 0: that energy is lost, not turned into
    motion. A re-attachment at y = 0 is continuous (U(0) = 0). So per wingbeat
    ΔE + n_breaks·U(H) ≤ W_wing, the sharper form of ΔE ≤ W_wing."""
    c = skimmer.constants(n_legs=legs)
    m = c["weight"] / 9.81
    n = 8
    r = skimmer.simulate(q, p, n, legs=legs, meniscus=meniscus, y0=y0f * c["H"], rtol=1e-10, wetted=wetted)
    u_h = surface_potential(c, c["H"], meniscus, wetted, True)
    # the closed form: U(H) = F·R·gd(H/R), gd(z) = 2 atan(tanh(z/2))
    assert u_h == pytest.approx(c["F"] * c["r_claw"] * 2 * math.atan(math.tanh(c["H"] / c["r_claw"] / 2)), rel=1e-9)

    def energy(k: int) -> float:
        y = r["y"][k]
        return (
            0.5 * m * (r["xdot"][k] ** 2 + r["ydot"][k] ** 2)
            + c["weight"] * y
            + surface_potential(c, y, meniscus, wetted, bool(r["attached"][k]))
        )

    scale = c["F"] * c["H"]
    breaks = np.asarray(r["takeoff_times"])
    if wetted:
        assert breaks.size == 0 and np.all(r["attached"])
    for k in range(n):
        n_breaks = int(np.sum((breaks > r["t"][k]) & (breaks <= r["t"][k + 1])))
        gained = energy(k + 1) - energy(k)
        work = r["wing_work"][k + 1] - r["wing_work"][k]
        assert gained + n_breaks * u_h <= work + 1e-6 * scale, (k, gained, n_breaks, work)


def test_energy_across_breaks_and_re_landings_is_balanced() -> None:
    """The bound above is tight where nothing dissipates: with no air (ρ_air = 0) an airborne
    wingbeat gains exactly the wing work; a wingbeat with a break loses the menisci's U(H) on
    top of the water drag; a re-landing adds nothing. Two breaks and two re-landings."""
    c = skimmer.constants()
    m = c["weight"] / 9.81
    q = np.array([6.5] * 2 + [0.0] * 8)
    r = skimmer.simulate(q, 0.0, 10, rtol=1e-10, params={"rho_air": 0.0})
    assert len(r["takeoff_times"]) == 2 and len(r["reattach_times"]) == 2
    u_h = surface_potential(c, c["H"], "literal", False, True)
    scale = c["F"] * c["H"]

    def energy(k: int) -> float:
        y = r["y"][k]
        return (
            0.5 * m * (r["xdot"][k] ** 2 + r["ydot"][k] ** 2)
            + c["weight"] * y
            + surface_potential(c, y, "literal", False, bool(r["attached"][k]))
        )

    kinds = set()
    for k in range(10):
        t0, t1 = r["t"][k], r["t"][k + 1]
        nb = sum(t0 < t <= t1 for t in r["takeoff_times"])
        nr = sum(t0 < t <= t1 for t in r["reattach_times"])
        gained = energy(k + 1) - energy(k)
        work = r["wing_work"][k + 1] - r["wing_work"][k]
        assert gained + nb * u_h <= work + 1e-6 * scale, k
        if not r["attached"][k] and not r["attached"][k + 1] and nb == nr == 0:
            assert gained == pytest.approx(work, abs=1e-7 * scale), k  # ballistic: nothing lost
            kinds.add("airborne")
        elif nb:
            kinds.add("break")
        elif nr:
            kinds.add("re-landing")
    assert kinds == {"airborne", "break", "re-landing"}


EXTREMES = [
    {"r": 0.0},
    {"r": 1.0},
    {"frequency": 10.0},
    {"frequency": 500.0},
    {"r_claw": 5e-6},
    {"r_claw": 1e-3},
    {"sigma": 1e-4},
    {"sigma": 1.0},
    {"n_legs": 2},
    {"wetted": True},
    {"n_legs": 2, "wetted": True, "r": 1.0, "frequency": 500.0},
]


@pytest.mark.parametrize("extra", EXTREMES, ids=lambda d: ",".join(f"{k}={v}" for k, v in d.items()))
@pytest.mark.parametrize("task", ["takeoff", "skim"])
def test_extreme_parameters_never_hang_or_nan(task: str, extra: dict) -> None:
    """The per-wingbeat step/event budget bounds the work: every step returns, finite, and a
    budget overrun is a truncation flagged in info (never an infinite loop)."""
    env = _core.Env(task, dict(extra, horizon=60))
    rng = np.random.default_rng(0)
    _, prev = env.reset(1)
    for _ in range(60):
        obs, rew, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
        assert np.all(np.isfinite(obs)) and math.isfinite(rew)
        assert_state_is_physical(env, obs, prev, info)
        prev = info
        if info["budget_exceeded"]:
            assert trunc
        if term or trunc:
            _, prev = env.reset(None)


# ---- independent reasons for values other tests pin from earlier runs (regression values) ---
# tests/test_analysis.py pins q = 4.93 (delayed take-off after ~4.4 wingbeats), 1.2668 (q = 6.5)
# and period 3 at q = 1.013; tests/test_train.py pins the Skim constant gait's 0.259 m/s. Those
# are regression values (what the core gave); these tests give each an independent reason: the
# pure-Python oracle written from docs/model.md (tests/oracle.py).
def test_takeoff_times_of_the_pinned_q_values_agree_with_the_oracle() -> None:
    c = skimmer.constants()
    # q = 4.93 is a dynamic take-off: below the static threshold, above the airborne one.
    assert math.pi / (1 - c["r"]) < 4.93 < c["q_static"]
    for q, n, lo, hi in [(4.93, 6, 4.0, 5.0), (6.5, 2, 1.2658, 1.2678)]:
        core = skimmer.simulate(q, 0.0, n, rtol=1e-10)["takeoff_times"]
        ref = simulate_oracle(q, 0.0, n, rtol=1e-10)["takeoff_times"]
        assert core and ref
        assert lo < ref[0] * c["frequency"] < hi, (q, ref[0] * c["frequency"])
        assert core[0] == pytest.approx(ref[0], abs=1e-8), q  # the oracle's event-time tolerance


def test_period_3_at_q_1013_is_a_period_3_orbit_of_the_oracle() -> None:
    """From the core's strobe after 200 wingbeats, the independent oracle comes back to the
    same state after 3 and 6 wingbeats (to 1e-6 scaled), and not after 1 or 2."""
    o_m = OracleModel()
    core = skimmer.simulate(1.013, 0.0, 200)
    k = 200
    ref = simulate_oracle(1.013, 0.0, 6, y0=core["y"][k], ydot0=core["ydot"][k], xdot0=core["xdot"][k], rtol=1e-10)
    z = np.stack([np.asarray(ref["y"]) / o_m.H, np.asarray(ref["ydot"]) / o_m.ydot_scale], axis=1)
    d = np.max(np.abs(z - z[0]), axis=1)
    assert d[3] < 1e-6 and d[6] < 1e-6, d
    assert d[1] > 1e-4 and d[2] > 1e-4 and d[4] > 1e-4 and d[5] > 1e-4, d
    assert np.all(ref["attached"]) and not ref["takeoff_times"]


def test_skim_constant_gait_speed_agrees_with_the_oracle() -> None:
    """The q = 2.5, p = 2 gait's mean speed x/t over Skim-v1's 200 wingbeats (0.259 m/s, pinned
    in tests/test_train.py) is the independent oracle's over the same 200 wingbeats from the same
    start. The env integrates at its rtol: a wingbeat's ẋ is off by about rtol c_min (the ẋ
    tolerance scale) and over n wingbeats those errors add up, so the bound is n rtol c_min for
    the env plus the same for the oracle at its rtol (1e-8)."""
    env = gym.make("skimmer/Skim-v1").unwrapped
    phys = env.config["physics"]
    a = env.action_map.to_action(np.array([2.5]), np.array([2.0]))[0]
    _, start = env.reset(seed=0)
    while True:
        _, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    n = info["beat"]
    assert info["success"] and n == env.config["skim"]["horizon"] and (info["q"], info["p"]) == (2.5, 2.0)
    rtol_ref = 1e-8
    # Skim-v1's stroke phase is 0 at every wingbeat boundary (phi = 0 at t = 0), as OracleEnv's.
    ref = simulate_oracle(
        2.5,
        2.0,
        n,
        **physics_keywords(phys),
        phi=0.0,
        y0=start["y"],
        ydot0=start["ydot"],
        xdot0=start["xdot"],
        rtol=rtol_ref,
    )
    assert ref["t"][-1] == pytest.approx(info["t"], rel=1e-15) and not ref["takeoff_times"]
    tol = n * (env.config["solver"]["rtol"] + rtol_ref) * env.constants["c_min"]
    assert info["x"] / info["t"] == pytest.approx(ref["x"][-1] / ref["t"][-1], abs=tol)
    assert info["x"] / info["t"] == pytest.approx(0.259, abs=0.002)  # the regression value itself


_FAILING_PROPERTY = """
import sys
sys.path.insert(0, sys.argv[1])
import conftest  # noqa: F401  (loads the hypothesis profile)
from hypothesis import given, strategies as st
from hypothesis.configuration import storage_directory

seen = []

@given(st.integers(0, 10**9))
def prop(n):
    seen.append(n)
    assert n < 10**8

try:
    prop()
except AssertionError:
    pass
print(seen[:20])
print(storage_directory("constants", intent_to_write=False).path)
"""


def test_ci_hypothesis_is_derandomized_and_writes_no_database(tmp_path: Path) -> None:
    """With ``CI`` set (tests/conftest.py's ``ci`` profile) a failing property draws the same
    examples every run and writes nothing into the working folder; without it, the failure is
    stored in its .hypothesis/ (which is what made one machine fail every later run)."""
    import os
    import subprocess

    tests = str(Path(__file__).resolve().parent)
    drop = ("CI", "HYPOTHESIS_PROFILE", "HYPOTHESIS_STORAGE_DIRECTORY")
    env = {k: v for k, v in os.environ.items() if k not in drop}

    def run(folder: Path, ci: bool) -> str:
        folder.mkdir()
        (folder / "prop.py").write_text(_FAILING_PROPERTY)  # the checkout: the script lives in it
        e = dict(env, CI="true") if ci else env
        r = subprocess.run([sys.executable, "prop.py", tests], cwd=folder, env=e, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        return r.stdout

    first, second = run(tmp_path / "ci1", True), run(tmp_path / "ci2", True)
    assert first.splitlines()[0] == second.splitlines()[0] != "[]"
    # hypothesis's other files (its cache of the tests' constants) go outside the working folder
    repo = Path(__file__).resolve().parents[1]
    for out, folder in ((first, "ci1"), (second, "ci2")):
        home = Path(out.splitlines()[1]).resolve()
        assert not home.is_relative_to(tmp_path / folder) and not home.is_relative_to(repo), home
    assert not (tmp_path / "ci1" / ".hypothesis").exists() and not (tmp_path / "ci2" / ".hypothesis").exists()
    run(tmp_path / "dev", False)
    assert (tmp_path / "dev" / ".hypothesis").exists()
