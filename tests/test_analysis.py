"""skimmer.analysis (the paper's Figs 6–7, S2 and the reproduction table) and the
``python -m skimmer.figures`` command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import skimmer
from skimmer import analysis as an
from skimmer import figures

H = skimmer.constants()["H"]


def test_regimes_of_a_few_q() -> None:
    """4 legs, 116 Hz, from rest: rest (period 1) at 0.8, chaos at 1.5, a delayed take-off at
    4.93 (after ~4.4 wingbeats, early enough not to depend on rtol) and an instant one at 6.5.

    The q values and break times are regression values (pinned from earlier runs of the core);
    the independent reason for the two take-off times is the oracle (tests/oracle.py), in
    tests/test_properties.py::test_takeoff_times_of_the_pinned_q_values_agree_with_the_oracle."""
    b = an.bifurcation([0.8, 1.5, 4.93, 6.5], transient=100, record=150)
    names = [an.REGIMES[k] for k in b["regime"]]
    assert names == ["periodic", "chaotic", "takeoff_delayed", "takeoff_instant"]
    assert b["period"][0] == 1 and b["resting"][0]
    assert np.all(b["y"][0] == -1.0)
    assert 4.0 < b["first_break_beats"][2] < 5.0
    assert b["first_break_beats"][3] == pytest.approx(1.2668, abs=1e-3)  # regression value; README: t = 1.267/f
    assert np.all(np.isnan(b["y"][2:])), "strobes after the first break are blanked"
    assert np.all(np.isfinite(b["y"][:2]))


def test_detect_period() -> None:
    k = np.arange(60)
    z3 = np.stack([np.sin(2 * np.pi * k / 3), np.cos(2 * np.pi * k / 3)], axis=1)
    assert an.detect_period(z3, 12, 1e-9) == 3
    assert an.detect_period(np.random.default_rng(0).random((60, 2)), 12, 1e-3) == 0
    # a period-2 orbit still converging: the 4-step residual is a little smaller, robust says 2
    z = np.array([(-1.0 if i % 2 else -0.3) + 1e-3 * math.sin(0.7 * i) for i in range(200)])
    res = an.period_residuals(z[:, None], 12)
    assert an.detect_period(z[:, None], 12, 3e-3) == 2
    assert an.robust_period(res, 3e-3) == 2


def test_lyapunov_sign_periodic_and_chaotic() -> None:
    ly = an.lyapunov_scan([0.8, 0.9, 1.5, 2.0], transient=100, beats=200)
    ex = ly["exponent"]
    assert np.all((ex[:2] == -np.inf) | (ex[:2] < 0)), ex
    assert np.all(ex[2:] > 10.0), ex
    assert not ly["broke"].any()


def test_period3_window_is_stable_but_visits_the_saddle_region() -> None:
    """Suppl. Sec. 4 calls every orbit through −H ≤ y < 0 chaotic; q = 1.013 is period 3 there.

    q = 1.013 and its period are regression values (found by earlier scans of the core); the
    independent reason: the oracle (tests/oracle.py) started from the core's strobe returns to it
    after 3 wingbeats and not 1 or 2, in
    tests/test_properties.py::test_period_3_at_q_1013_is_a_period_3_orbit_of_the_oracle."""
    b = an.bifurcation([1.013], transient=200, record=300)
    assert b["period"][0] == 3
    s = an.saddle_time_fraction(1.013)
    assert s["saddle_region"] > 0.5 and s["exponent"] < 0


@pytest.mark.parametrize("legs,target", [(2, 30.0), (4, 60.0)])
def test_optimal_takeoff_frequency_bands(legs: int, target: float) -> None:
    """The minimum-lift take-off frequency (first break, 1 s horizon, coarse grid): the floor
    band holds ≈30 Hz for 2 legs and ≈60 Hz for 4 legs, and not the physiological 116 Hz."""
    o = an.optimal_takeoff_frequency(
        legs, q_values=np.round(np.arange(0.95, 1.5, 0.05), 3), f_values=np.arange(10.0, 121.0, 10.0)
    )
    fb = o["first_break"]
    assert fb["q_floor"] < 1.2
    assert fb["band_lo"] <= target <= fb["band_hi"], fb["band"]
    assert 116.0 > fb["band_hi"]
    i = int(np.argmin(np.abs(fb["f"] - 110.0)))
    assert not np.isfinite(fb["q_min"][i]) or fb["q_min"][i] > fb["q_floor"] + 0.3


def test_two_leg_band_sits_below_four_leg_band() -> None:
    q, f = np.round(np.arange(0.95, 1.5, 0.05), 3), np.arange(10.0, 121.0, 10.0)
    c2 = an.optimal_takeoff_frequency(2, q_values=q, f_values=f)["first_break"]["band_centre"]
    c4 = an.optimal_takeoff_frequency(4, q_values=q, f_values=f)["first_break"]["band_centre"]
    assert c2 < c4


def test_takeoff_map_definitions() -> None:
    m = an.takeoff_map("r", [2.0, 3.0, 4.5, 6.5], [0.0, 0.15, 0.5], legs=4, horizon_s=0.3)
    fb, tto = m["first_break"], m["t_to"]
    both = np.isfinite(fb) & np.isfinite(tto)
    assert np.all(tto[both] >= fb[both])
    assert np.all(np.isfinite(tto) <= np.isfinite(fb))
    assert np.all(fb[np.isfinite(fb)] <= 0.3)
    assert fb[3, 1] * 116.0 < 2.0, "q = 6.5 at the default r = 0.15 breaks at once"
    assert np.isnan(tto[0]).all(), "q = 2 (mean lift 0.54 m g) never stays airborne"


def test_drag_helper_matches_the_core_and_the_paper() -> None:
    d = an.drag_curves(check_speeds=(0.3, 1.0))
    assert d["core_check"]["max_rel_err"] < 1e-5
    a = d["at_0p3_uN"]
    assert a["air"] == pytest.approx(6.1, abs=0.05)
    assert a["capillary"] == pytest.approx(36.1, abs=0.1)
    assert d["crossover_speed"] == pytest.approx(1.5, abs=0.03)
    below = d["speed"] < d["c_min"]
    assert np.all(d["capillary"][below] == 0.0) and np.all(d["capillary"][~below][1:] > 0)
    assert np.all(d["interfacial"] >= d["airborne"])


def test_fig7c_force_is_not_q_1p48() -> None:
    q = 137e-6 / skimmer.constants()["weight"]
    assert q == pytest.approx(6.35, abs=0.01)
    r = skimmer.simulate(q, 0.0, 3)
    assert r["takeoff_times"] and r["takeoff_times"][0] * 116.0 < 2.0


def test_figures_quick_write_png_and_json(tmp_path: Path) -> None:
    assert figures.main(["all", "--quick", "--out", str(tmp_path)]) == 0
    for name in figures.FIGURES:
        png = (tmp_path / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000, name
        data = json.loads((tmp_path / f"{name}.json").read_text())
        assert isinstance(data, dict) and data, name
    md = (tmp_path / "table.md").read_text()
    assert "| claim | paper | skimmer | agreement | command | note |" in md
    rows = json.loads((tmp_path / "table.json").read_text())["rows"]
    assert len(rows) >= 25 and md.count("\n| ") >= len(rows)
    for row in rows:
        assert set(row) == {"claim", "paper", "skimmer", "agreement", "command", "note"}
        assert row["claim"] and row["paper"] and row["skimmer"] and row["agreement"] and row["command"]
    claims = " ".join(r["claim"] for r in rows)
    for key in (
        "H_claw",
        "L_max",
        "2 legs",
        "4 legs",
        "air drag equals capillary drag",
        "c_min",
        "Period-3",
        "Chaotic belt",
        "Frequency minimising the lift needed to take off, 2 legs",
        "Frequency minimising the lift needed to take off, 4 legs",
        "oscillation amplitude",
        "Horizontal displacement",
        "Mean horizontal speed",
        "L = 137 µN",
        "Lyapunov",
    ):
        assert key in claims, key
    bif = json.loads((tmp_path / "bifurcation.json").read_text())
    assert bif["benchmark"]["n_q"] >= 40 and bif["summary"]["counts"]["chaotic"] > 0


def test_single_figure_command(tmp_path: Path) -> None:
    assert figures.main(["drag", "--quick", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "drag.png").exists() and (tmp_path / "drag.json").exists()
    assert not (tmp_path / "table.md").exists()


def test_paper_values_are_data_with_one_claim_function_each() -> None:
    """Every entry of paper_values.toml has a claim function and the fields the table needs."""
    from skimmer.analysis.claims import CLAIMS

    values = an.paper_values()
    assert set(values) == set(CLAIMS)
    for key, e in values.items():
        assert e["claim"] and e["paper"] and e["source"] and e["command"], key


def test_figures_default_out_is_runs_figures(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert figures.main(["drag", "--quick"]) == 0
    assert (tmp_path / "runs" / "figures" / "drag.json").exists()
