"""The benchmark's hyperparameter search (train.benchmark.tuning, issue 22.2): the same search budget for every
algorithm, per task on the nominal ids, scored off the test seeds, and winners a suite can use."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml

pytest.importorskip("rliable")
pytest.importorskip("tqdm")

from train import (
    EVAL_SEED,  # noqa: E402
    benchmark,  # noqa: E402
)
from train.benchmark import tuning  # noqa: E402


def test_the_grid_gives_every_algorithm_the_same_trials_and_the_suites_budget() -> None:
    grid = yaml.safe_load(tuning.GRID.read_text())
    space = tuning.trials(grid)
    default = benchmark.load_suite(benchmark.DEFAULT_SUITE)
    assert set(space) == {a for a in default["algorithms"] if a != "recurrent_ppo"}
    assert {len(p) for p in space.values()} == {int(grid["trials"])}
    suite = tuning.expand()
    assert suite["budget"] == default["budget"] and suite["levels"] == tuning.NOMINAL_LEVELS
    assert suite["eval_seed"] == tuning.TUNING_SEED and suite["references"] == {"names": []}
    # the default suite: one budget per task for every algorithm (issue 22: equal env-step budgets)
    jobs = benchmark.plan_jobs(default, Path("/nonexistent"), 2)
    budgets = {(j["env_id"].split("-")[0], j["hyperparameters"]["n_timesteps"]) for j in jobs if j["kind"] == "train"}
    assert budgets == {("skimmer/Takeoff", 100_000), ("skimmer/Skim", 200_000)}


def test_a_grid_with_unequal_trials_or_a_tuned_budget_is_refused() -> None:
    grid = {"trials": 4, "grid": {"ppo": {"learning_rate": [1e-4, 3e-4], "ent_coef": [0.0, 0.01]}}}
    assert len(tuning.trials(grid)["ppo"]) == 4
    with pytest.raises(ValueError, match="sac: 3 trials in the grid, every algorithm must have 4"):
        tuning.trials({**grid, "grid": {**grid["grid"], "sac": {"ent_coef": ["auto", 0.01, 0.001]}}})
    with pytest.raises(ValueError, match="the budget is the suite's"):
        tuning.trials({"trials": 2, "grid": {"ppo": {"n_timesteps": [1, 2]}}})


def test_tuning_runs_score_off_the_test_seeds_and_share_no_stream_with_the_suite(tmp_path: Path) -> None:
    jobs = benchmark.plan_jobs(tuning.expand(), tmp_path, 2)
    train = [j for j in jobs if j["kind"] == "train"]
    assert len(train) == 18 * 2 * 2 and all(j["eval_seed"] == tuning.TUNING_SEED for j in train)
    assert tuning.TUNING_SEED >= EVAL_SEED + 1_000_000  # past the held-out block
    from train.provenance import run_seeds

    suite = benchmark.plan_jobs(benchmark.load_suite(benchmark.DEFAULT_SUITE), tmp_path, 2)
    seeds = [
        run_seeds(str(j["algo_name"]), str(j["env_id"]), int(j["seed"])) for j in train + suite if j["kind"] == "train"
    ]
    assert len({s["model_seed"] for s in seeds}) == len(seeds)
    assert len({s["env_seed"] for s in seeds}) == len(seeds)


def _rec(algo: str, level: str, seed: int, ret: float) -> dict[str, Any]:
    return {"algo": algo, "level": level, "seed": seed, "metrics": {"return_mean": ret}}


def test_pick_takes_the_best_mean_over_seeds_and_a_suite_trains_with_it(tmp_path: Path) -> None:
    grid = {
        "seeds": 2,
        "trials": 3,
        "eval_seed": tuning.TUNING_SEED,
        "grid": {"sac": {"ent_coef": ["auto", 0.01, 0.001]}},
    }
    gpath = tmp_path / "grid.yml"
    gpath.write_text(yaml.safe_dump(grid))
    runs = tmp_path / "t" / "runs"
    runs.mkdir(parents=True)
    rets = {  # trial -> (Takeoff returns, Skim returns)
        0: ([1.0, 2.0], [100.0, 100.0]),
        1: ([4.0, -1.0], [250.0, 90.0]),  # best mean on Skim (170), not on Takeoff (1.5)
        2: ([3.0, 3.0], [50.0, 60.0]),  # best on Takeoff (3.0)
    }
    for k, (tk, sk) in rets.items():
        for level, rs in (("skimmer/Takeoff-v1", tk), ("skimmer/Skim-v1", sk)):
            for s, r in enumerate(rs):
                (runs / f"sac__t{k}_{level[8:]}_{s}.json").write_text(json.dumps(_rec(f"sac__t{k}", level, s, r)))
    data = tuning.pick(tmp_path / "t", gpath)
    assert data["tuned"] == {"sac": {"takeoff": {"ent_coef": 0.001}, "skim": {"ent_coef": 0.01}}}
    assert [r["mean"] for r in data["trials"]["sac"]["skim"]] == [100.0, 170.0, 55.0]
    tuned = tmp_path / "tuned.yml"
    tuned.write_text(yaml.safe_dump(data))
    suite = benchmark.load_suite(benchmark.DEFAULT_SUITE)
    suite["tuned"] = str(tuned)
    jobs = {j["id"]: j for j in benchmark.plan_jobs(suite, tmp_path, 2) if j["kind"] == "train"}
    assert jobs["sac__takeoff__s0"]["hyperparameters"]["ent_coef"] == 0.001
    assert jobs["sac__skim-noisy__s0"]["hyperparameters"]["ent_coef"] == 0.01
    assert jobs["ppo__takeoff__s0"]["hyperparameters"]["ent_coef"] == 0.0  # not searched: the config's
    # an incomplete search picks nothing
    next(runs.glob("sac__t1_Skim*_1.json")).unlink()
    with pytest.raises(ValueError, match=r"sac__t1 on skimmer/Skim-v1: 1 of 2 runs recorded"):
        tuning.pick(tmp_path / "t", gpath)
    suite["tuned"] = str(tmp_path / "missing.yml")
    with pytest.raises(ValueError, match="which is not there"):
        benchmark.plan_jobs(suite, tmp_path, 2)


def test_a_tiny_search_runs_as_a_suite_and_scores_on_its_own_seeds(tmp_path: Path) -> None:
    """A real two-trial search of PPO on both tasks with a tiny base suite: records, the scored
    episodes' seeds, and a pick."""
    base = {
        "name": "tinybase",
        "levels": ["skimmer/Takeoff-v1"],
        "budget": {"takeoff": 2048, "skim": 2048},
        "algorithms": {
            "ppo": {
                "algo": "ppo",
                "config": "train/configs/{task}_ppo.yml",
                "hyperparameters": {
                    "eval_freq": 2048,
                    "n_eval_episodes": 8,
                    "n_envs": 8,
                    "n_steps": 64,
                    "batch_size": 256,
                },
            }
        },
    }
    (tmp_path / "base.yml").write_text(yaml.safe_dump(base))
    grid = {
        "base": str(tmp_path / "base.yml"),
        "seeds": 1,
        "eval_episodes": 16,
        "trials": 2,
        "grid": {"ppo": {"learning_rate": [3e-4, 1e-3]}},
    }
    (tmp_path / "grid.yml").write_text(yaml.safe_dump(grid))
    out = tmp_path / "search"
    assert tuning.main(["run", "--out", str(out), "--grid", str(tmp_path / "grid.yml"), "--jobs", "1"]) == 0
    recs = [json.loads(p.read_text()) for p in sorted((out / "runs").glob("*.json"))]
    assert sorted(r["algo"] for r in recs) == ["ppo__t0", "ppo__t0", "ppo__t1", "ppo__t1"]
    assert {tuple(r["metrics"]["seeds"]) for r in recs} == {(tuning.TUNING_SEED, tuning.TUNING_SEED + 15)}
    assert {r["config"]["learning_rate"] for r in recs} == {3e-4, 1e-3}
    to = tmp_path / "tuned.yml"
    assert tuning.main(["pick", str(out), "--grid", str(tmp_path / "grid.yml"), "--to", str(to)]) == 0
    data = yaml.safe_load(to.read_text())
    assert set(data["tuned"]["ppo"]) == {"takeoff", "skim"} and data["eval_seed"] == tuning.TUNING_SEED
