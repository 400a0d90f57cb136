"""train/: evaluation statistics and rollouts on policies with known answers, baselines, and
end-to-end smoke training (a few thousand steps per task: train, save, reload, evaluate)."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root: `train` package

import skimmer  # noqa: E402,F401
from skimmer import controllers  # noqa: E402
from skimmer.rollout import perturbed_starts, reintegrate, rollout  # noqa: E402
from train import (  # noqa: E402
    baselines,
    evaluate,
    hyperparameters,  # noqa: E402
    plots,
    promote,
    sensitivity,
)
from train import train as train_mod  # noqa: E402

TAKEOFF, SKIM = "skimmer/Takeoff-v1", "skimmer/Skim-v1"


# --- statistics -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "k, n, lo, hi",
    [
        (0, 10, 0.0, 0.27753),  # upper = z^2 / (n + z^2)
        (10, 10, 0.72247, 1.0),
        (5, 10, 0.23659, 0.76341),
        (0, 50, 0.0, 0.07135),
        (81, 263, 0.25529, 0.36621),  # scipy.stats.binomtest(81, 263).proportion_ci(method="wilson")
    ],
)
def test_wilson_interval_known_values(k: int, n: int, lo: float, hi: float) -> None:
    a, b = evaluate.wilson_interval(k, n)
    assert a == pytest.approx(lo, abs=2e-5) and b == pytest.approx(hi, abs=2e-5)


def test_mean_and_quantile_intervals() -> None:
    x = np.arange(1000, dtype=float)
    m, ci = evaluate.mean_ci(x)
    half = 1.959963984540054 * x.std(ddof=1) / math.sqrt(x.size)
    assert m == pytest.approx(499.5) and ci == pytest.approx([499.5 - half, 499.5 + half])
    med, mci = evaluate.quantile_ci(x, 0.5)
    assert med is not None and mci is not None
    assert med == pytest.approx(499.5) and mci[0] < med < mci[1] and mci[1] - mci[0] < 100
    assert evaluate.mean_ci(np.array([])) == (None, None)
    assert evaluate.quantile_ci(np.array([]), 0.9) == (None, None)


# --- rollouts with known answers --------------------------------------------------------------
def test_no_lift_never_takes_off() -> None:
    r = evaluate.evaluate(TAKEOFF, controllers.make("constant", TAKEOFF, q=0.0, p=0.0), 50, seed=123)
    assert r["success_rate"] == 0.0 and r["successes"] == 0
    assert r["success_ci95"][0] == 0.0 and r["success_ci95"][1] < 0.075
    assert r["takeoff_ms_median"] is None and r["effort_mean"] == 0.0
    assert r["length_mean"] == 200 and r["return_mean"] == pytest.approx(-20.0, abs=1e-5)


def _oracle_takeoff_times(env_id: str, seeds: list[int], last_breaks: np.ndarray) -> np.ndarray:
    """The resonance-pumping rule run in the independent oracle (tests/oracle.py, at rtol 1e-10)
    from the starts of ``env_id``'s resets with ``seeds``: the time of its last break up to the
    end of the wingbeat in which the env's episode had its last break (``last_breaks``); NaN
    where the oracle has no break by then."""
    from oracle import OracleEnv  # tests/ is on sys.path under pytest

    env = gym.make(env_id).unwrapped
    phys, act = env.config["physics"], env.config["action"]
    legs, men, wet = phys["n_legs"], phys["meniscus"], phys["wetted"]
    ref = OracleEnv(legs=legs, meniscus=men, wetted=wet).M
    assert (ref.f, ref.r, act["p_min"]) == (phys["frequency"], phys["r"], 0.0)
    out = []
    for seed, t_core in zip(seeds, last_breaks):
        _, info = env.reset(seed=seed)
        o = OracleEnv(legs=legs, rtol=1e-10, meniscus=men, wetted=wet)
        o.reset(info["y"], info["ydot"], info["xdot"])
        s = o.state()  # y, ydot, xdot, attached
        for _ in range(math.floor(t_core * phys["frequency"]) + 1):
            up = s[1] > 0.0 or s[3] < 0.5  # controllers.ResonancePumping on the oracle's state
            s = o.step(act["q_max"] if up else act["q_min"], 0.0)
        assert o.sim is not None
        out.append(o.sim.takeoff_times[-1] if o.sim.takeoff_times else math.nan)  # NaN: no break
    return np.asarray(out)


def test_resonance_pumping_always_takes_off() -> None:
    r = evaluate.evaluate(TAKEOFF, "feedback", 50, per_episode=True)
    assert r["success_rate"] == 1.0 and r["success_ci95"][1] == 1.0 and r["success_ci95"][0] > 0.9
    # Each episode's take-off time against the independent oracle from the same start. The env
    # integrates at its rtol: an event time starts off by about rtol wingbeats (rtol·T) and the
    # error grows through the bounces of the pumping (the longest take-offs are off the most),
    # so the bound is 1e3 rtol·T, checked for every episode; the median of the 50 is then
    # within it of the oracle's median (a median moves by at most the largest change).
    t_core = np.asarray(r["per_episode"]["last_break_time"])
    seeds = [evaluate.EVAL_SEED + k for k in range(50)]
    t_ref = _oracle_takeoff_times(TAKEOFF, seeds, t_core)
    cfg = gym.make(TAKEOFF).unwrapped
    tol = 1e3 * cfg.config["solver"]["rtol"] * cfg.constants["period"]
    np.testing.assert_allclose(t_core, t_ref, rtol=0, atol=tol)
    assert r["takeoff_ms_median"] == pytest.approx(1e3 * np.median(t_ref), abs=1e3 * tol)
    assert r["takeoff_ms_median_ci95"][0] <= r["takeoff_ms_median"] <= r["takeoff_ms_median_ci95"][1]
    assert r["takeoff_beats_median"] == pytest.approx(r["takeoff_ms_median"] * 116.0 / 1e3)
    assert r["takeoff_ms_p90"] >= r["takeoff_ms_median"]
    assert 25.0 < r["effort_mean"] < 45.0  # README: 33.3
    assert r["wing_energy_uj_mean"] == pytest.approx(1e6 * r["wing_energy_j_mean"])


def test_episodes_are_seeded_one_by_one_and_batch_size_free() -> None:
    pol = controllers.ResonancePumping()
    a = rollout(TAKEOFF, pol, 9, seed=777, n_envs=4)
    b = rollout(TAKEOFF, pol, 9, seed=777, n_envs=9)
    for key in ("ret", "length", "effort", "last_break_time", "success"):
        np.testing.assert_array_equal(a[key], b[key])
    env = gym.make(TAKEOFF)
    for k in (0, 5, 8):  # episode k == a single env reset with seed 777 + k
        obs, _ = env.reset(seed=777 + k)
        ret, n = 0.0, 0
        while True:
            obs, rew, term, trunc, info = env.step(pol(obs[None])[0])
            ret += float(rew)
            n += 1
            if term or trunc:
                break
        assert n == a["length"][k] and ret == pytest.approx(a["ret"][k], rel=1e-12)
        assert info["last_break_time"] == a["last_break_time"][k]


def test_skim_metrics_of_best_skimming_constant() -> None:
    r = evaluate.evaluate(SKIM, controllers.make("constant", SKIM, q=2.5, p=2.0), 20)
    assert r["success_rate"] == 1.0 and r["break_rate"] == 0.0
    # Regression value (pinned from an earlier run; README: 0.259 m/s), not a correctness claim;
    # the independent reason for it (the oracle's speed for the same gait and start) is
    # tests/test_properties.py::test_skim_constant_gait_speed_agrees_with_the_oracle.
    assert r["speed_ms_mean"] == pytest.approx(0.259, abs=0.002)
    assert r["speed_cmin_mean"] == pytest.approx(r["speed_ms_mean"] / skimmer.constants()["c_min"])
    assert r["distance_mm_mean"] == pytest.approx(1e3 * r["speed_ms_mean"] * 200 / 116.0, rel=1e-6)
    assert "takeoff_ms_median" not in r


def test_skim_distance_stops_before_the_break() -> None:
    ep = rollout(SKIM, controllers.make("constant", SKIM, q=4.0, p=0.0), 5, seed=5)  # breaks at once
    assert ep["broke"].all() and not ep["success"].any()
    assert (ep["x_before_break"] <= ep["x"]).all()


def test_perturbed_starts_are_deterministic_and_in_range() -> None:
    c = skimmer.constants()
    s1 = perturbed_starts([1, 2, 3], c, 1.0)
    s2 = perturbed_starts([1, 2, 3], c, 1.0)
    for k in s1:
        np.testing.assert_array_equal(s1[k], s2[k])
    assert np.all((s1["y"] >= -c["H"]) & (s1["y"] <= 0.0)) and np.all(s1["xdot"] >= 0.0)
    r = evaluate.evaluate(TAKEOFF, "feedback", 20, perturb_start=1.0, env_kwargs={"n_legs": 2})
    assert r["success_rate"] == 1.0 and r["env_kwargs"] == {"n_legs": 2}


# --- baselines --------------------------------------------------------------------------------
def test_baselines_map_to_their_q_and_p(tmp_path: Path) -> None:
    cache = tmp_path / "baselines.json"
    cache.write_text(json.dumps({TAKEOFF: {"q": 4.0, "p": 0.0}}))
    c = baselines.make("constant", TAKEOFF, cache=cache)
    env = gym.make(TAKEOFF)
    obs, _ = env.reset(seed=0)
    _, _, _, _, info = env.step(c(obs[None])[0])
    assert info["q"] == pytest.approx(4.0) and info["p"] == pytest.approx(0.0)
    b = baselines.make("beetle", SKIM)
    env = gym.make(SKIM)
    obs, _ = env.reset(seed=0)
    _, _, _, _, info = env.step(b(obs[None])[0])
    assert info["q"] == pytest.approx(2.5) and info["p"] == pytest.approx(2.0)
    fb = baselines.make("feedback", SKIM)
    a = fb(np.array([[0.0, 1.0, 1.0, 1.0], [0.0, -1.0, 1.0, 1.0]], dtype=np.float32))
    np.testing.assert_allclose(a, [[0.0, 1.0], [1.0, 1.0]])  # q = 2 going up, 4 going down; p = 2
    r1 = baselines.make("random", TAKEOFF, seed=3)(np.zeros((5, 4), np.float32))
    r2 = baselines.make("random", TAKEOFF, seed=3)(np.zeros((5, 4), np.float32))
    np.testing.assert_array_equal(r1, r2)
    assert r1.shape == (5, 2) and np.all(np.abs(r1) <= 1)
    with pytest.raises(ValueError):
        baselines.make("nope", TAKEOFF)


def test_controllers_are_batch_policies_through_the_env_action_map() -> None:
    obs = np.array([[0.0, 1.0, 0.0, 1.0], [0.0, -1.0, 0.0, 1.0], [5.0, -1.0, 0.0, 0.0]], dtype=np.float32)
    for env_id in (TAKEOFF, SKIM):
        am = skimmer.action_map(env_id)
        for name in controllers.NAMES:
            kw: dict[str, Any] = {"q": 1.5, "p": 0.5} if name == "constant" else {}
            c = controllers.make(name, env_id, seed=1, **kw)
            assert c.name and c.description, name
            batch = c(obs)
            assert batch.shape == (3, 2) and batch.dtype == np.float32, name
            if name != "random":  # one observation is a batch of 1 and gives one action
                np.testing.assert_array_equal(c(obs[1]), batch[1])
                assert c(obs[1]).shape == (2,)
        q, p = am.to_qp(controllers.make("constant", env_id, q=1.5, p=0.5)(obs).astype(np.float64))
        np.testing.assert_allclose(q, 1.5)
        np.testing.assert_allclose(p, 0.5)
        q, p = am.to_qp(controllers.make("beetle", env_id)(obs[:1]).astype(np.float64))
        assert (float(q[0]), float(p[0])) == pytest.approx(controllers.BEETLE[skimmer.task_of(env_id)], abs=1e-6)
    # the action map of the env it runs on: other limits, other actions for the same (q, p)
    wide = controllers.make("constant", TAKEOFF, q=2.0, p=0.0, env_kwargs={"q_max": 8.0})
    np.testing.assert_allclose(wide(obs[0]), [-0.5, -1.0])
    np.testing.assert_array_equal(controllers.resonance_pumping(obs[2]), [1.0, -1.0])  # airborne: full lift
    with pytest.raises(ValueError):
        controllers.make("constant", TAKEOFF)  # no (q, p)
    with pytest.raises(ValueError):
        controllers.make("beetle", TAKEOFF, q=1.0)  # not its parameter


def test_recorded_rollout_is_the_single_env_episode() -> None:
    pol = controllers.make("feedback", SKIM)
    ep = rollout(SKIM, pol, 3, seed=41, n_envs=2, record=True)
    assert ep.trajectories is not None and len(ep.trajectories) == 3 and ep["ret"] is ep.ret
    env = gym.make(SKIM)
    for k, traj in enumerate(ep.trajectories):
        obs, info = env.reset(seed=41 + k)
        assert traj.seed == 41 + k and traj.start == {key: float(info[key]) for key in traj.start}
        for i in range(traj.length):
            obs, rew, term, trunc, info = env.step(pol(obs))
            assert rew == traj.rewards[i] and info["y"] == traj.info["y"][i] and info["q"] == traj.q[i]
        assert term or trunc
        assert traj.length == ep.length[k] and float(np.sum(traj.rewards)) == pytest.approx(ep.ret[k], rel=1e-12)
    assert set(ep.arrays()) == set(ep.PER_EPISODE)


def test_baselines_and_evaluate_do_not_import_each_other() -> None:
    import subprocess

    code = "import sys; import train.baselines; assert 'train.evaluate' not in sys.modules, sorted(sys.modules)"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).resolve().parents[1])
    src = Path(baselines.__file__).read_text()
    assert "_LIMITS" not in src and "to_action(" not in src  # no copied action limits


def test_runs_go_to_runs_and_promote_copies_into_results(tmp_path: Path) -> None:
    import train

    assert train.RUNS.name == "runs" and train.RESULTS.name == "results"
    assert promote.target_of(train.RUNS / "takeoff_ppo") == train.RESULTS / "takeoff_ppo"
    with pytest.raises(ValueError):
        promote.target_of(train.RESULTS / "takeoff_ppo")  # only runs are promoted
    runs, results = tmp_path / "runs", tmp_path / "results"
    (runs / "takeoff_ppo" / "checkpoints").mkdir(parents=True)
    (runs / "takeoff_ppo" / "best_model.zip").write_text("new")
    (runs / "takeoff_ppo" / "checkpoints" / "ppo_1.zip").write_text("ckpt")
    (runs / "eval_takeoff.json").write_text("{}")
    (results / "takeoff_ppo").mkdir(parents=True)
    (results / "takeoff_ppo" / "stale.txt").write_text("old")
    dst = promote.promote(runs / "takeoff_ppo", runs=runs, results=results)
    assert dst == results / "takeoff_ppo" and (dst / "best_model.zip").read_text() == "new"
    assert not (dst / "stale.txt").exists() and not (dst / "checkpoints").exists()
    assert (
        promote.promote(runs / "eval_takeoff.json", runs=runs, results=results, dry_run=True)
        == results / "eval_takeoff.json"
    )
    assert not (results / "eval_takeoff.json").exists()


def test_sensitivity_table_runs() -> None:
    res = sensitivity.run(
        TAKEOFF, ["feedback"], episodes=8, scenarios=[("default", {}, 0.0), ("wetted", {"wetted": True}, 0.0)]
    )
    assert [r["success_rate"] for r in res] == [1.0, 0.0]  # a wetted claw never takes off
    assert "wetted" in sensitivity.table(res)


def test_reintegration_matches_the_env() -> None:
    ep = plots.run_episode(TAKEOFF, controllers.ResonancePumping(), seed=2_000_000)
    tr = reintegrate(ep, dense_per_beat=8)
    assert tr["max_dev_H"] < 1e-6 and len(tr["takeoff_times"]) >= 1


# --- end-to-end smoke training ----------------------------------------------------------------
SMOKE = [
    "n_envs=8",
    "n_steps=64",
    "batch_size=128",
    "n_epochs=2",
    "eval_freq=1024",
    "n_eval_episodes=8",
    "checkpoint_freq=1024",
]


@pytest.mark.parametrize(
    "env_id, algo, extra",
    [
        (TAKEOFF, "ppo", []),
        (SKIM, "ppo", []),
        (SKIM, "sac", ["learning_starts=256", "buffer_size=4096", "batch_size=64", "gradient_steps=1"]),
    ],
)
def test_smoke_train_save_reload_evaluate(tmp_path: Path, env_id: str, algo: str, extra: list[str]) -> None:
    hp = [h for h in SMOKE if not (algo == "sac" and h.split("=")[0] in ("n_steps", "n_epochs", "batch_size"))] + extra
    meta = train_mod.main(
        [
            "--env",
            env_id,
            "--algo",
            algo,
            "--out",
            str(tmp_path),
            "--timesteps",
            "2048",
            "--no-progress",
            "--quiet",
            "--hp",
            *hp,
        ]
    )
    assert meta["num_timesteps"] >= 2048 and meta["algo"] == algo
    for f in (
        "best_model.zip",
        "final_model.zip",
        "evaluations.npz",
        "train_meta.json",
        "config.yml",
        "vecnormalize.pkl",
    ):
        assert (tmp_path / f).exists(), f
    assert any((tmp_path / "checkpoints").glob("*.zip"))
    ev = np.load(tmp_path / "evaluations.npz")
    assert ev["results"].shape[1] == 8 and "successes" in ev
    res = evaluate.evaluate(env_id, str(tmp_path / "best_model.zip"), 20)
    # Not `0 <= success_rate <= 1` (true of any ratio): the count is the episodes' own flags, and
    # each flag follows from its episode (rewards and length), whatever the smoke model learned.
    ep = evaluate.evaluate(env_id, str(tmp_path / "best_model.zip"), 20, per_episode=True)["per_episode"]
    won = np.asarray(ep["success"], dtype=bool)
    length, ret, effort = (np.asarray(ep[k], dtype=np.float64) for k in ("length", "ret", "effort"))
    budget = np.asarray(ep["budget_exceeded"], dtype=bool)
    assert res["episodes"] == 20 and res["successes"] == int(won.sum()) and res["success_rate"] == won.mean()
    cfg = gym.make(env_id).unwrapped.config
    if env_id == TAKEOFF:
        t = cfg["takeoff"]
        # the return is −beat_cost·length − energy_cost·effort + success_bonus·success
        np.testing.assert_allclose(
            ret, -t["beat_cost"] * length - t["energy_cost"] * effort + t["success_bonus"] * won, rtol=1e-9, atol=1e-9
        )
        assert np.all(won | (length == t["horizon"]) | budget)  # only a take-off ends early
        assert np.all(~won | (np.asarray(ep["last_break_time"]) > 0))  # a take-off needs a break
    else:
        broke = np.asarray(ep["broke"], dtype=bool)
        # the survival task's success: the horizon reached with no break and no integrator failure
        assert np.array_equal(won, (length == cfg["skim"]["horizon"]) & ~broke & ~budget)
    assert res["description"].startswith(type(evaluate.ModelPolicy(tmp_path / "best_model.zip", env_id).model).__name__)
    again = evaluate.evaluate(env_id, str(tmp_path / "best_model.zip"), 20)
    assert again["return_mean"] == res["return_mean"]  # deterministic


def test_a_missing_config_is_named_with_what_to_do(tmp_path: Path) -> None:
    """A task or algorithm with no file in train/configs/ (a new task) is refused before
    anything is built, naming the file to write."""
    from train import train as tr

    with pytest.raises(SystemExit, match=r"no hyperparameter file .*skim_a2c\.yml.*--config"):
        tr.main(["--env", "skimmer/Skim-v1", "--algo", "a2c", "--out", str(tmp_path / "run")])
    assert not (tmp_path / "run").exists()


def test_config_files_parse() -> None:
    for path in sorted((Path(train_mod.__file__).parent / "configs").glob("*.yml")):
        if "rllib" in path.name:  # RLlib configs: tests/test_rllib.py
            continue
        env_id = TAKEOFF if path.name.startswith("takeoff") else SKIM
        hp = hyperparameters.load_config(path, env_id)
        assert {"n_timesteps", "n_envs", "policy"} <= set(hp), path
        hyperparameters.policy_kwargs(hp.get("policy_kwargs"))
        hyperparameters.normalize_kwargs(hp.get("normalize"))


def test_one_accumulator_counts_every_episode_loop_and_no_break_is_nan() -> None:
    """Issue 25.3: rollout and the planner's episodes share skimmer.rollout.EpisodeAccumulator;
    an episode without a break reports last_break_time NaN (the env's −1 is not a time)."""
    from skimmer.rollout import EpisodeAccumulator

    acc = EpisodeAccumulator(2, [0.0, 1.0])
    base = {"effort": [1.0, 2.0], "wing_energy": [0.5, 0.25], "t": [0.1, 0.1], "success": [False, False]}
    acc.add([1.0, -1.0], {**base, "breaks": [0, 1], "x": [0.3, 1.5]}, np.array([True, True]))
    info = {
        **base,
        "breaks": [1, 0],
        "x": [0.7, 9.0],
        "last_break_time": [0.05, -1.0],
        "budget_exceeded": [False, False],
    }
    acc.add([2.0, 5.0], info, np.array([True, False]))  # env 1 has ended: not counted
    a, b = acc.result(0, info), acc.result(1, info)
    assert (a["ret"], a["length"], a["effort"], a["energy"]) == (3.0, 2, 2.0, 1.0)
    assert a["broke"] and a["x_before_break"] == 0.3 and a["last_break_time"] == 0.05
    assert (b["ret"], b["length"], b["effort"]) == (-1.0, 1, 2.0)
    assert b["broke"] and b["x_before_break"] == 1.0  # its break came in its first wingbeat, from x0
    assert math.isnan(b["last_break_time"])  # -1 from the env: no time
    # a take-off policy that never lifts: no break, NaN, x_before_break is the end's x
    ep = rollout(TAKEOFF, controllers.Constant(0.0, 0.0, skimmer.action_map(TAKEOFF)), 3, seed=5, threads=1)
    assert not ep.broke.any() and np.isnan(ep.last_break_time).all()
    np.testing.assert_array_equal(ep.x_before_break, ep.x)
