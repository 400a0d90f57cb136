"""skimmer's core against an independent pure-Python oracle of the model specification (docs/model.md) (``tests/oracle.py``).

(a) the oracle reproduces the public test vectors; (b) ``skimmer.simulate`` agrees with the
oracle over short horizons (literal and symmetric menisci, 2 and 4 legs, rest and off-rest
starts, a break and a re-attachment); (c) ``skimmer._core.Env`` agrees with ``OracleEnv``.

Errors are scaled: y by H, ẏ by 2πfH, ẋ by c_min, x by 1 mm. Both sides run at rtol 1e-10.
The literal model is chaotic between q ≈ 1 and q ≈ 2.8 (the claw bounces on y = -H), so an
integration error grows by ×10–30 per wingbeat there; those cases use shorter horizons
(from rest: 4 legs, q = 1.2: 3 wingbeats; 2 legs, q = 1.5 and 2.5: 12; off rest, literal: 12),
chosen so that skimmer's own rtol-1e-10 error (~1e-8 after the first wingbeat of the q = 1.2
case, against the converged solution; the oracle's is ~1e-10) stays below the 1e-5 bound.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import skimmer  # noqa: E402
from oracle import Model, OracleEnv, simulate_oracle  # noqa: E402
from skimmer import _core  # noqa: E402

DATA = Path(__file__).resolve().parent / "data" / "public_vectors.json"
RTOL = 1e-10
STATE_TOL = 1e-5  # scaled, oracle vs skimmer
TIME_TOL = 1e-8  # s, take-off / re-attachment times
_M = Model()
H = _M.H
SCALES = {"y": H, "ydot": _M.ydot_scale, "xdot": _M.c, "x": 1e-3}


def scaled_errors(a: dict[str, Any], b: dict[str, Any], rows: slice = slice(None)) -> np.ndarray:
    """Per-row largest scaled error over y, ẏ, ẋ, x."""
    return np.max([np.abs(np.asarray(a[k])[rows] - np.asarray(b[k])) / s for k, s in SCALES.items()], axis=0)


# ---- model constants (docs/model.md#check-values) --------------------------------------------------
def test_oracle_constants_match_model_md_and_skimmer() -> None:
    m4, m2 = Model(legs=4), Model(legs=2)
    assert m4.H == pytest.approx(259.6e-6, abs=0.05e-6)
    assert m4.F == pytest.approx(103.1e-6, abs=0.05e-6)
    assert m4.mg == pytest.approx(21.58e-6, abs=0.005e-6)
    assert (m4.F + m4.mg) / m4.mg == pytest.approx(5.78, abs=0.005)
    assert (m2.F + m2.mg) / m2.mg == pytest.approx(3.39, abs=0.005)
    assert m2.F + m2.mg == pytest.approx(73.2e-6, abs=0.05e-6)
    assert m4.Ax(0.3) == pytest.approx(6.1e-6, abs=0.05e-6)
    assert m4.Cx(0.3, 2) == pytest.approx(36.1e-6, abs=0.05e-6)
    assert m4.Ax(1.5) == pytest.approx(m4.Cx(1.5, 2), rel=0.05)  # air = capillary drag near 1.5 m/s
    c = skimmer.constants()
    assert m4.H == pytest.approx(c["H"], rel=1e-14)
    assert m4.F == pytest.approx(c["F"], rel=1e-14)
    for legs in (2, 4):
        cs = skimmer.constants(meniscus="symmetric", n_legs=legs)
        assert Model(legs=legs, meniscus="symmetric").rest_height == pytest.approx(cs["rest_height"], rel=1e-12)


# ---- (a) public vectors -------------------------------------------------------------------------
def _vectors() -> list[dict[str, Any]]:
    return list(json.loads(DATA.read_text())["vectors"])


@pytest.mark.parametrize("vec", _vectors(), ids=lambda v: f"{v['meniscus']}-{v['legs']}legs-q{v['q']}-p{v['p']}")
def test_oracle_reproduces_public_vectors(vec: dict[str, Any]) -> None:
    n = len(vec["t"])
    res = simulate_oracle(vec["q"], vec["p"], n, legs=vec["legs"], y0=vec["y0"], meniscus=vec["meniscus"], rtol=RTOL)
    np.testing.assert_allclose(res["t"][1:], vec["t"], rtol=0, atol=1e-15)
    assert list(res["attached"][1:]) == list(vec["attached"])
    assert len(res["takeoff_times"]) == len(vec["takeoff_times"])
    assert len(res["reattach_times"]) == len(vec["reattach_times"])
    err = float(scaled_errors(res, vec, slice(1, None)).max())
    assert err <= 1e-6, f"scaled error {err:.3e}"  # measured: 4.1e-8, 1.1e-8, 2.7e-10


# ---- (b) skimmer.simulate vs the oracle ----------------------------------------------------------
def _horizon(meniscus: str, legs: int, q: float) -> int:
    if meniscus == "literal" and legs == 4 and q == 1.2:
        return 3  # chaotic bouncing on y = -H: diverges (> 1e-5) from the 4th wingbeat
    if meniscus == "literal" and legs == 2 and q in (1.5, 2.5):
        return 12  # chaotic: diverges from about the 14th wingbeat
    return 20


REST_CASES = [
    (men, legs, q, p)
    for men in ("literal", "symmetric")
    for legs in (2, 4)
    for q in (0.8, 1.2, 1.5, 2.5, 6.5)
    for p in (0.0, 1.0, 2.0)
]

OFF_REST = [  # (q, p, y0, ydot0, xdot0)
    (1.2, 1.0, -1.3e-4, 0.02, 0.1),
    (2.5, 0.0, -3.0e-4, -0.05, 0.0),  # below -H, moving down
    (0.8, 2.0, 1.0e-4, 0.0, 0.3),  # above the water line, |ẋ| > c_min
    (1.5, 1.0, 0.0, 0.0, 0.0),  # exactly on the y = 0 switch
    (6.5, 0.0, -2.0e-4, 0.1, -0.1),  # backwards, then a break
]
OFF_REST_CASES = [(men, legs, *c) for men in ("literal", "symmetric") for legs in (2, 4) for c in OFF_REST]

BREAK_Q = [6.5] * 2 + [0.0] * 8  # a break, the fall and a re-landing (and a second break)


def _compare(kw: dict[str, Any], q: Any, p: Any, n: int) -> tuple[dict[str, Any], dict[str, Any]]:
    ref = simulate_oracle(q, p, n, rtol=RTOL, **kw)
    got = skimmer.simulate(q, p, n, rtol=RTOL, **kw)
    np.testing.assert_array_equal(got["attached"], ref["attached"])
    for key in ("takeoff_times", "reattach_times"):
        assert len(got[key]) == len(ref[key]), (key, got[key], ref[key])
        if ref[key]:
            np.testing.assert_allclose(got[key], ref[key], rtol=0, atol=TIME_TOL, err_msg=key)
    np.testing.assert_allclose(got["t"], ref["t"], rtol=0, atol=1e-15)
    err = scaled_errors(got, ref)
    assert err.max() <= STATE_TOL, (
        f"scaled error {err.max():.3e} first above tol at wingbeat {int(np.argmax(err > STATE_TOL))}"
    )
    return ref, got


@pytest.mark.parametrize("men,legs,q,p", REST_CASES)
def test_simulate_matches_oracle_from_rest(men: str, legs: int, q: float, p: float) -> None:
    _compare(dict(legs=legs, meniscus=men), q, p, _horizon(men, legs, q))


@pytest.mark.parametrize("men,legs,q,p,y0,ydot0,xdot0", OFF_REST_CASES)
def test_simulate_matches_oracle_off_rest(
    men: str, legs: int, q: float, p: float, y0: float, ydot0: float, xdot0: float
) -> None:
    n = 12 if men == "literal" else 15  # literal, 4 legs, q = 1.2 reaches 9e-6 at 15 (chaos)
    _compare(dict(legs=legs, meniscus=men, y0=y0, ydot0=ydot0, xdot0=xdot0), q, p, n)


@pytest.mark.parametrize("men,legs", [(m, l) for m in ("literal", "symmetric") for l in (2, 4)])
@pytest.mark.parametrize("p", [0.0, 1.0])
def test_simulate_matches_oracle_break_and_reattach(men: str, legs: int, p: float) -> None:
    ref, _ = _compare(dict(legs=legs, meniscus=men), BREAK_Q, p, len(BREAK_Q))
    assert ref["takeoff_times"] and ref["reattach_times"]
    assert not ref["attached"][2] and ref["attached"][3:].any()  # airborne, then back on the water


def test_simulate_matches_oracle_schedules_and_wetted() -> None:
    q = [6.5] * 2 + [0.0] * 6 + [1.2] * 4
    p = np.linspace(0.0, 1.0, len(q))
    _compare(dict(legs=4, meniscus="literal"), q, p, len(q))
    ref, _ = _compare(dict(legs=4, meniscus="literal", wetted=True), BREAK_Q, 0.5, len(BREAK_Q))
    assert not ref["takeoff_times"] and ref["attached"].all()  # the Wenzel meniscus holds


# ---- (c) the environment vs OracleEnv ------------------------------------------------------------
def _env_qp(env: Any, a: np.ndarray) -> tuple[float, float]:
    """Takeoff-v1's documented action map, checked against the core's."""
    act = env.config["action"]
    a = np.clip(a, -1.0, 1.0)
    q = act["q_min"] + (a[0] + 1.0) / 2.0 * (act["q_max"] - act["q_min"])
    p = act["p_min"] + (a[1] + 1.0) / 2.0 * (act["p_max"] - act["p_min"])
    if q * math.sqrt(1.0 + p * p) > act["force_max"]:
        q = act["force_max"] / math.sqrt(1.0 + p * p)
    qc, pc = env.action_to_qp(a)
    assert (qc, pc) == pytest.approx((q, p), rel=1e-12, abs=1e-12)
    return q, p


@pytest.mark.parametrize(
    "action,steps",
    [
        ([1.0, -1.0], 20),  # q = 4, p = 0: the brief's case
        ([-0.4, -1.0], 20),  # q = 1.2, p = 0 (chaotic belt, slowly diverging)
        ([0.2, 0.5], 12),  # q = 2.4, p = 0.75 (chaotic: > 1e-5 from the 15th wingbeat)
    ],
)
def test_env_matches_oracle_env(action: list[float], steps: int) -> None:
    env = _core.Env("takeoff", {"rtol": RTOL, "start_y": [0.0, 0.0], "start_ydot": [0.0, 0.0]})
    env.reset(0)
    s0 = env.state()
    assert s0["y"] == pytest.approx(-H, rel=1e-14) and s0["ydot"] == 0.0 and s0["xdot"] == 0.0
    a = np.array(action, dtype=np.float64)
    q, p = _env_qp(env, a)
    oenv = OracleEnv(legs=int(env.config["physics"]["n_legs"]), rtol=RTOL)
    oenv.reset(s0["y"], s0["ydot"], s0["xdot"])
    scale = np.array([H, _M.ydot_scale, _M.c])
    for k in range(steps):
        _, _, terminated, truncated, _ = env.step(a)
        s = env.state()
        o = oenv.step(q, p)
        assert bool(o[3]) == bool(s["attached"]), f"step {k}"
        assert s["t"] == pytest.approx((k + 1) / _M.f, rel=1e-14)
        err = float(np.max(np.abs(o[:3] - np.array([s["y"], s["ydot"], s["xdot"]])) / scale))
        assert err <= STATE_TOL, f"step {k}: scaled error {err:.3e}"
        if terminated or truncated:
            break


def test_many_bounces_on_minus_h_stay_accurate() -> None:
    """Regression: 170 bounces on y = -H in one wingbeat (literal, 2 legs). Event roots found on
    the interpolant used to be snapped onto the switch unpolished, and the errors added up to
    2.3e-5 (scaled) at rtol 1e-10; Newton-polished on the integrated solution they stay < 1e-6."""
    kw = dict(legs=2, phi=2.8769, rtol=1e-10)
    s = skimmer.simulate(4.4404, 1.8666, 1, **kw)
    o = simulate_oracle(4.4404, 1.8666, 1, **kw)
    c = skimmer.constants(n_legs=2)
    err = max(
        np.max(np.abs(s["y"] - o["y"])) / c["H"],
        np.max(np.abs(s["ydot"] - o["ydot"])) / c["ydot_scale"],
        np.max(np.abs(s["xdot"] - o["xdot"])) / c["c_min"],
        np.max(np.abs(s["x"] - o["x"])) / 1e-3,
    )
    assert s["stats"]["events"] > 100
    assert err < 1e-6, err
