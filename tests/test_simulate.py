"""The open-loop science API: ``skimmer.simulate`` and ``skimmer.constants``."""

from __future__ import annotations

import inspect
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import skimmer
from skimmer import _core

F_HZ = 116.0
DATA = Path(__file__).resolve().parent / "data" / "public_vectors.json"
ARRAYS = ("t", "x", "xdot", "y", "ydot", "attached")
C = skimmer.constants()
H = C["H"]


def scaled_error(res: dict[str, Any], ref: dict[str, Any], rows: slice, c: dict[str, float]) -> float:
    """Largest error in the units y/H, ẏ/(2πfH), ẋ/c_min, x/1 mm."""
    scales = {"y": c["H"], "ydot": c["ydot_scale"], "xdot": c["c_min"], "x": 1e-3}
    return max(float(np.max(np.abs(np.asarray(res[k])[rows] - np.asarray(ref[k])) / s)) for k, s in scales.items())


# ---------------------------------------------------------------------------------------------
# signature and output layout


def test_signature() -> None:
    sig = inspect.signature(skimmer.simulate)
    params = list(sig.parameters.values())
    assert [p.name for p in params[:3]] == ["q", "p", "n_wingbeats"]
    for p in params[:3]:
        assert p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD and p.default is inspect.Parameter.empty
    expected = {
        "legs": None,
        "r": None,
        "phi": None,
        "f": None,
        "y0": None,
        "ydot0": 0.0,
        "xdot0": 0.0,
        "meniscus": None,
        "rtol": None,
        "dense": False,
    }
    names = [p.name for p in params]
    assert names[3 : 3 + 9] == list(expected)[:9]  # documented order
    for name, default in expected.items():
        p = sig.parameters[name]
        assert p.kind is inspect.Parameter.KEYWORD_ONLY, name
        assert p.default == default and type(p.default) is type(default), name
    assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params[3:])


def test_core_simulate_positional_order() -> None:
    """The binding takes q, p, n, then the caller's settings as dicts; the core fills the rest."""
    sig = _core.simulate.__text_signature__
    assert sig == (
        "(q, p, n_wingbeats, args=None, params=None, y0=None, ydot0=0.0, xdot0=0.0, x0=0.0, "
        "dense=False, dense_per_beat=None)"
    )
    q = np.array([1.2])
    raw = _core.simulate(q, q, 4)
    py = skimmer.simulate(1.2, 1.2, 4)
    for k in ARRAYS:
        np.testing.assert_array_equal(raw[k], py[k])


def test_defaults_come_from_the_core_toml_files() -> None:
    """One source of defaults: simulate() with nothing set uses envs/beetle.toml and
    envs/simulate.toml (embedded in the core), exactly as an explicit setting of every value does.
    (The old binding wrote Python-side defaults over beetle.toml.)"""
    import tomllib  # Python >= 3.11 (the test venv's)

    from oracle import PHYSICS_KEYWORDS, physics_keywords  # tests/ is on sys.path under pytest

    root = Path(__file__).resolve().parents[1]
    beetle = tomllib.loads((root / "envs" / "beetle.toml").read_text())
    sim = tomllib.loads((root / "envs" / "simulate.toml").read_text())
    d = skimmer.defaults()
    assert d["physics"] == beetle and d["simulate"] == sim
    implicit = skimmer.simulate(1.5, 1.0, 12, dense=True)
    explicit = skimmer.simulate(
        1.5,
        1.0,
        12,
        **physics_keywords(beetle),
        phi=sim["phi"],
        rtol=sim["rtol"],
        dense=True,
        dense_per_beat=sim["dense_per_beat"],
        params={k: v for k, v in beetle.items() if k not in PHYSICS_KEYWORDS},
    )
    for k in ARRAYS:
        np.testing.assert_array_equal(implicit[k], explicit[k])
        np.testing.assert_array_equal(implicit["dense"][k], explicit["dense"][k])
    assert len(implicit["dense"]["t"]) == 12 * sim["dense_per_beat"] + 1
    # a changed default moves the result (the defaults are really used, not shadowed)
    other = skimmer.simulate(1.5, 1.0, 12, params={"r": beetle["r"] + 0.05})
    assert not np.array_equal(other["y"], implicit["y"])
    # and the envs use the same physics
    env_physics = skimmer.SkimmerEnv("skim").config["physics"]
    assert {k: env_physics[k] for k in beetle if k != "n_legs"} == {k: v for k, v in beetle.items() if k != "n_legs"}
    # a key given twice is an error naming it
    with pytest.raises(ValueError, match="n_legs"):
        skimmer.simulate(1.0, 0.0, 2, legs=2, params={"n_legs": 4})


@pytest.mark.parametrize("n", [1, 5, 37])
def test_output_layout(n: int) -> None:
    r = skimmer.simulate(1.2, 0.5, n)
    for k in ARRAYS + ("wing_work",):
        a = r[k]
        assert isinstance(a, np.ndarray) and a.shape == (n + 1,), k
        assert a.dtype == (np.bool_ if k == "attached" else np.float64), k
    np.testing.assert_allclose(r["t"], np.arange(n + 1) / F_HZ, rtol=1e-14, atol=0)
    assert r["t"][0] == 0.0
    assert isinstance(r["takeoff_times"], list) and isinstance(r["reattach_times"], list)
    assert "dense" not in r
    assert set(r["stats"]) >= {"steps", "rejected", "events", "rhs_evals"}
    # start state: at rest, attached
    assert (r["x"][0], r["xdot"][0], r["y"][0], r["ydot"][0]) == (0.0, 0.0, -H, 0.0)
    assert r["attached"][0]


def test_t_follows_frequency() -> None:
    r = skimmer.simulate(1.0, 1.0, 6, f=100.0)
    np.testing.assert_allclose(r["t"], np.arange(7) / 100.0, rtol=1e-14, atol=0)


def test_initial_state_arguments() -> None:
    r = skimmer.simulate(1.0, 0.5, 3, y0=-0.5 * H, ydot0=0.01, xdot0=0.02, x0=1e-3)
    assert (r["y"][0], r["ydot"][0], r["xdot"][0], r["x"][0]) == (-0.5 * H, 0.01, 0.02, 1e-3)


def test_dense_output() -> None:
    n, dpb = 4, 64
    r = skimmer.simulate(6.5, 1.0, n, dense=True, dense_per_beat=dpb)
    d = r["dense"]
    assert set(d) == set(ARRAYS)
    m = len(d["t"])
    assert m in (n * dpb, n * dpb + 1)
    for k in ARRAYS:
        assert isinstance(d[k], np.ndarray) and d[k].shape == (m,), k
    assert d["attached"].dtype == np.bool_
    dt = 1.0 / (F_HZ * dpb)
    assert d["t"][0] == 0.0
    np.testing.assert_allclose(np.diff(d["t"]), dt, rtol=1e-9)
    # samples at the wingbeat starts agree with the per-beat arrays
    idx = np.arange(0, m, dpb)
    for k in ("x", "xdot", "y", "ydot"):
        scale = {"x": 1e-3, "xdot": C["c_min"], "y": H, "ydot": C["ydot_scale"]}[k]
        np.testing.assert_allclose(d[k][idx] / scale, r[k][idx // dpb] / scale, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(d["attached"][idx], r["attached"][idx // dpb])
    # finely sampled: it resolves the take-off (attached, then airborne well above +H)
    assert d["attached"][0] and not d["attached"][-1]
    assert d["y"].max() > H
    # the per-beat output does not depend on asking for the dense one
    plain = skimmer.simulate(6.5, 1.0, n)
    for k in ARRAYS:
        np.testing.assert_array_equal(plain[k], r[k])


def test_dense_sample_count_is_consistent() -> None:
    extra = set()
    for n in (1, 3, 4, 5, 6):
        for dpb in (1, 2, 16, 64):
            d = skimmer.simulate(1.0, 1.0, n, dense=True, dense_per_beat=dpb)["dense"]
            extra.add(len(d["t"]) - n * dpb)
            np.testing.assert_allclose(d["t"], np.arange(len(d["t"])) / (F_HZ * dpb), rtol=1e-13, atol=0)
    assert len(extra) == 1, extra


# ---------------------------------------------------------------------------------------------
# per-wingbeat schedules


def test_schedule_scalar_equals_constant_array() -> None:
    n = 20
    a = skimmer.simulate(1.2, 1.5, n)
    b = skimmer.simulate(np.full(n, 1.2), [1.5] * n, n)
    for k in ARRAYS + ("wing_work",):
        np.testing.assert_array_equal(a[k], b[k])
    assert a["takeoff_times"] == b["takeoff_times"]


def test_schedule_switch_breaks_after_the_switch() -> None:
    """q = 0 for 3 wingbeats (stays at rest), then 6.5: the break comes after the switch and
    is the rest-start take-off shifted by 3 wingbeats."""
    n_rest, n = 3, 8
    q = np.r_[np.zeros(n_rest), np.full(n - n_rest, 6.5)]
    sched = skimmer.simulate(q, 1.0, n)
    direct = skimmer.simulate(6.5, 1.0, n - n_rest)
    assert np.all(sched["y"][: n_rest + 1] == -H) and np.all(sched["attached"][: n_rest + 1])
    assert np.all(sched["x"][: n_rest + 1] == 0.0)
    assert sched["takeoff_times"], "no take-off"
    assert all(t > n_rest / F_HZ for t in sched["takeoff_times"])
    assert sched["takeoff_times"][0] == pytest.approx(n_rest / F_HZ + direct["takeoff_times"][0], abs=1e-9)
    assert len(sched["takeoff_times"]) == len(direct["takeoff_times"])
    assert scaled_error(sched, direct, slice(n_rest, None), C) < 1e-6
    # the same schedule held at 0 never breaks
    assert skimmer.simulate(np.zeros(n), 1.0, n)["takeoff_times"] == []


def test_schedule_of_p() -> None:
    n = 10
    p = np.r_[np.zeros(5), np.full(5, 2.0)]
    r = skimmer.simulate(1.2, p, n)
    flat = skimmer.simulate(1.2, 0.0, 5)
    np.testing.assert_array_equal(r["x"][:6], flat["x"])  # no thrust while p = 0
    assert np.all(r["x"][:6] == 0.0)
    assert r["x"][-1] > 0.0 and np.all(np.diff(r["x"][5:]) > 0)


@pytest.mark.parametrize(
    "kwargs",
    [
        pytest.param({"q": np.zeros(9)}, id="q-short"),
        pytest.param({"q": np.zeros(11)}, id="q-long"),
        pytest.param({"p": np.zeros(9)}, id="p-short"),
        pytest.param({"p": [1.0, 2.0]}, id="p-len2"),
        pytest.param({"q": np.zeros((2, 5))}, id="q-2d"),
        pytest.param({"q": np.zeros((10, 1))}, id="q-column"),
        pytest.param({"q": math.nan}, id="q-nan"),
        pytest.param({"q": np.r_[np.ones(9), np.nan]}, id="q-array-nan"),
        pytest.param({"p": math.inf}, id="p-inf"),
        pytest.param({"meniscus": "curved"}, id="meniscus"),
        pytest.param({"meniscus": "Literal"}, id="meniscus-case"),
        pytest.param({"legs": 3}, id="legs3"),
        pytest.param({"legs": 0}, id="legs0"),
        pytest.param({"r": 1.5}, id="r"),
        pytest.param({"f": 0.0}, id="f0"),
        pytest.param({"rtol": 0.0}, id="rtol0"),
        pytest.param({"phi": math.nan}, id="phi-nan"),
        pytest.param({"n_wingbeats": -1}, id="n-negative"),
        pytest.param({"n_wingbeats": 2.5}, id="n-float"),
        pytest.param({"n_wingbeats": True}, id="n-bool"),
        pytest.param({"dense": True, "dense_per_beat": 0}, id="dense0"),
        pytest.param({"params": {"sigma": -1.0}}, id="params-bad-value"),
        pytest.param({"params": {"nope": 1.0}}, id="params-unknown"),
    ],
)
def test_bad_inputs_raise_value_error(kwargs: dict[str, Any]) -> None:
    args: dict[str, Any] = {"q": 1.0, "p": 1.0, "n_wingbeats": 10}
    args.update(kwargs)
    with pytest.raises(ValueError):
        skimmer.simulate(**args)


def test_error_messages_name_the_problem() -> None:
    with pytest.raises(ValueError, match="`q`"):
        skimmer.simulate(np.zeros(3), 1.0, 5)
    with pytest.raises(ValueError, match="meniscus"):
        skimmer.simulate(1.0, 1.0, 5, meniscus="x")
    with pytest.raises(ValueError, match="n_legs"):
        skimmer.simulate(1.0, 1.0, 5, legs=3)
    with pytest.raises(ValueError, match="sigma"):
        skimmer.simulate(1.0, 1.0, 5, params={"sigma": 0.0})


def test_zero_wingbeats_scalar() -> None:
    r = skimmer.simulate(1.0, 1.0, 0)
    assert r["t"].shape == (1,) and r["y"][0] == -H and r["takeoff_times"] == []


def test_zero_wingbeats_empty_schedule() -> None:
    # An empty schedule is the schedule of zero wingbeats (length n_wingbeats = 0): it returns the
    # start state, as the scalar case does (the test used to pass whether it raised or not).
    r = skimmer.simulate(np.array([]), np.array([]), 0)
    s = skimmer.simulate(1.0, 1.0, 0)
    assert r["t"].shape == (1,) and r["y"][0] == -H and r["takeoff_times"] == []
    for k in ("t", "x", "xdot", "y", "ydot", "attached"):
        np.testing.assert_array_equal(r[k], s[k])
    with pytest.raises(ValueError, match="`q`"):  # a non-empty schedule for zero wingbeats
        skimmer.simulate(np.zeros(2), np.zeros(2), 0)


# ---------------------------------------------------------------------------------------------
# acceptance: 4 legs, f = 116 Hz, r = 0.15, φ = π/2, start at rest, p = 1


def test_q08_stays_at_rest() -> None:
    r = skimmer.simulate(0.8, 1.0, 100)
    assert np.all(r["y"] == -H)
    assert np.all(r["ydot"] == 0.0)
    assert np.all(r["attached"])
    assert r["takeoff_times"] == [] and r["reattach_times"] == []


def test_q15_stays_attached_and_is_aperiodic() -> None:
    n = 300
    r = skimmer.simulate(1.5, 1.0, n)
    assert np.all(r["attached"])
    assert r["takeoff_times"] == []
    y = r["y"] / H
    yd = r["ydot"] / C["ydot_scale"]
    assert np.all(y <= 1.0)
    assert np.ptp(y[100:]) > 0.5  # it keeps moving (no decay to rest)
    tail = 100
    for period in range(1, 101):
        gap = np.maximum(np.abs(y[tail + period :] - y[tail:-period]), np.abs(yd[tail + period :] - yd[tail:-period]))
        assert gap.max() > 0.05, f"looks periodic with period {period} wingbeats"


def test_q65_takes_off_in_the_second_wingbeat() -> None:
    r = skimmer.simulate(6.5, 1.0, 4)
    assert r["takeoff_times"], "no take-off"
    t0 = r["takeoff_times"][0]
    assert 1.0 / F_HZ < t0 < 2.0 / F_HZ
    assert not r["attached"][-1]


def _vectors() -> list[dict[str, Any]]:
    vectors: list[dict[str, Any]] = json.loads(DATA.read_text())["vectors"]
    return vectors


@pytest.mark.parametrize("vec", _vectors(), ids=lambda v: f"{v['meniscus']}-legs{v['legs']}-q{v['q']}-p{v['p']}")
def test_public_vectors(vec: dict[str, Any]) -> None:
    n = len(vec["t"])
    c = skimmer.constants(n_legs=vec["legs"], meniscus=vec["meniscus"])
    r = skimmer.simulate(vec["q"], vec["p"], n, legs=vec["legs"], y0=vec["y0"], meniscus=vec["meniscus"], rtol=1e-10)
    rows = slice(1, None)  # the vectors list t = k/f for k = 1..n
    np.testing.assert_allclose(r["t"][rows], vec["t"], rtol=1e-13, atol=0)
    assert scaled_error(r, vec, rows, c) <= 1e-6
    np.testing.assert_array_equal(r["attached"][rows], np.asarray(vec["attached"], dtype=bool))
    assert len(r["takeoff_times"]) == len(vec["takeoff_times"])
    assert len(r["reattach_times"]) == len(vec["reattach_times"])
    np.testing.assert_allclose(r["takeoff_times"], vec["takeoff_times"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(r["reattach_times"], vec["reattach_times"], rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# constants


def test_constants_values() -> None:
    c = skimmer.constants()
    assert c["H"] == pytest.approx(259.6e-6, rel=1e-3)
    assert c["F"] == pytest.approx(103.1e-6, rel=1e-3)
    assert c["q_static"] == pytest.approx(5.78, abs=5e-3)
    assert skimmer.constants(n_legs=2)["q_static"] == pytest.approx(3.39, abs=5e-3)
    assert skimmer.constants(n_legs=2)["F"] == pytest.approx(c["F"] / 2, rel=1e-12)
    # derived relations
    assert c["weight"] == pytest.approx(2.2e-6 * 9.81, rel=1e-12)
    assert c["q_static"] == pytest.approx((c["F"] + c["weight"]) / c["weight"], rel=1e-12)
    assert c["ydot_scale"] == pytest.approx(2 * math.pi * 116.0 * c["H"], rel=1e-12)
    assert c["period"] == pytest.approx(1 / 116.0, rel=1e-15)
    assert c["rest_height"] == -c["H"]
    assert c["c_min"] == 0.23 and c["frequency"] == 116.0 and c["r_claw"] == 57e-6
    assert all(isinstance(v, float) for v in c.values())
    assert c["r"] == skimmer.defaults()["physics"]["r"]
    assert skimmer.constants(frequency=100.0)["period"] == pytest.approx(0.01)


def test_constants_match_core_and_env() -> None:
    assert skimmer.constants() == _core.constants() == _core.constants(None)
    assert skimmer.constants(n_legs=2) == _core.constants({"n_legs": 2})
    assert _core.Env("takeoff").constants == skimmer.constants()


@pytest.mark.parametrize(("kwargs", "key"), [({"n_legs": 3}, "n_legs"), ({"foo": 1.0}, "foo"), ({"mass": 0.0}, "mass")])
def test_constants_bad_params(kwargs: dict[str, Any], key: str) -> None:
    with pytest.raises(ValueError, match=key):
        skimmer.constants(**kwargs)
