"""The sbx-rl learner backend (``--lib sbx``): train.train trains PPO and SAC with sbx's JAX
implementations from the same config files, train.evaluate loads what it saved (the library read
from train_meta.json or the zip), skimmer.sb3.ActionBiasInit sets sbx's flax parameters, the
benchmark names the library in its records and never mixes sb3 and sbx records, and asking for sbx
where it is not installed fails with a message that says what to install.

Tiny step budgets (a few hundred steps): these check the plumbing, not what the policies learn. The
tests that need sbx-rl skip where it is not installed; the missing-library ones run everywhere."""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root: `train` package

from skimmer import learners  # noqa: E402
from train import (
    evaluate,  # noqa: E402
    hyperparameters,  # noqa: E402
)
from train import train as train_mod  # noqa: E402

TAKEOFF, SKIM = "skimmer/Takeoff-v1", "skimmer/Skim-v1"
# a few hundred steps of each algorithm (the configs' hyperparameters, smaller batches)
TINY_HP = {
    "ppo": {"n_envs": 8, "n_steps": 16, "batch_size": 64, "n_epochs": 2},
    "sac": {"n_envs": 4, "buffer_size": 1000, "learning_starts": 64, "batch_size": 32, "gradient_steps": 1},
}
RUN_HP = {"eval_freq": 128, "n_eval_episodes": 8, "checkpoint_freq": 0, "threads": 1}


def _hp_argv(hp: dict[str, Any]) -> list[str]:
    return [f"{k}={v}" for k, v in hp.items()]


def _needs_sbx() -> None:
    pytest.importorskip("sbx")


# --- training and evaluation -------------------------------------------------------------------
@pytest.mark.parametrize("algo, env_id", [("ppo", TAKEOFF), ("sac", SKIM)])
def test_sbx_training_saves_a_model_that_evaluate_loads(tmp_path: Path, algo: str, env_id: str) -> None:
    _needs_sbx()
    out = tmp_path / "run"
    argv = ["--env", env_id, "--algo", algo, "--lib", "sbx", "--timesteps", "256", "--out", str(out)]
    meta = train_mod.main([*argv, "--no-progress", "--quiet", "--hp", *_hp_argv({**TINY_HP[algo], **RUN_HP})])
    assert meta["lib"] == "sbx" and meta["algo"] == algo and meta["num_timesteps"] >= 256
    assert meta["versions"]["sbx_rl"] and meta["versions"]["jax"] and meta["versions"]["stable_baselines3"]
    assert "--xla_cpu_multi_thread_eigen=false" in meta["xla_flags"].split()  # torch_threads: 1
    saved = json.loads((out / "train_meta.json").read_text())
    assert saved["lib"] == "sbx" and saved["hyperparameters"]["n_envs"] == TINY_HP[algo]["n_envs"]
    for f in ("best_model.zip", "final_model.zip", "evaluations.npz", "vecnormalize.pkl", "config.yml"):
        assert (out / f).exists(), f
    assert learners.lib_of_model(out / "best_model.zip") == "sbx"
    # the library from train_meta.json
    res = evaluate.evaluate(env_id, str(out / "best_model.zip"), 10)
    assert res["episodes"] == 10 and " (sbx) model " in res["description"]
    # without train_meta.json: from the zip's policy class; deterministic, so the same episodes again
    alone = tmp_path / "alone"
    alone.mkdir()
    for f in ("best_model.zip", "best_model_vecnormalize.pkl"):
        shutil.copy(out / f, alone / f)
    pol = evaluate.ModelPolicy(alone / "best_model.zip", env_id)
    assert pol.lib == "sbx" and type(pol.model).__module__.startswith("sbx.")
    again = evaluate.evaluate(env_id, str(alone / "best_model.zip"), 10)
    assert again["return_mean"] == res["return_mean"] and again["successes"] == res["successes"]
    # the command line, --lib given
    [cli] = evaluate.main(
        ["--env", env_id, "--policy", str(out / "best_model.zip"), "--episodes", "10", "--lib", "sbx"]
    )
    assert cli["return_mean"] == res["return_mean"]


def _model(lib: str, algo: str, env_id: str, **kw: Any) -> Any:
    import skimmer

    env = skimmer.make_vec(env_id, 2, seed=0, backend="sb3", threads=1)
    return train_mod.algo_classes(lib)[algo]("MlpPolicy", env, seed=0, device="cpu", **kw)


@pytest.mark.parametrize(
    "algo, bias, kw",
    [
        ("ppo", [1.0, -1.0], {"n_steps": 8, "batch_size": 16}),
        ("sac", [0.95, -0.95], {"learning_starts": 8, "batch_size": 8}),
        ("td3", [0.25, 1.0], {"learning_starts": 8, "batch_size": 8}),
    ],
)
def test_action_bias_init_sets_the_mean_action_of_an_sbx_policy(algo: str, bias: list[float], kw: Any) -> None:
    _needs_sbx()
    from skimmer.sb3 import ActionBiasInit, _has_trained, set_action_bias

    model = _model("sbx", algo, TAKEOFF, **kw)
    obs = np.random.default_rng(0).uniform(-1, 1, (64, 4)).astype(np.float32)
    before, _ = model.predict(obs, deterministic=True)
    set_action_bias(model, bias)
    after, _ = model.predict(obs, deterministic=True)
    assert np.abs(after - np.asarray(bias)).max() < 0.05 < np.abs(before - np.asarray(bias)).max()
    if algo == "td3":  # the target actor follows
        import jax

        state = model.policy.actor_state
        same = jax.tree_util.tree_map(lambda a, b: bool((a == b).all()), state.params, state.target_params)
        assert all(jax.tree_util.tree_leaves(same))
    # as the config's callback: applied before the first action, and not to a trained model
    assert not _has_trained(model)
    model.learn(32, callback=ActionBiasInit(bias))
    assert _has_trained(model)
    trained, _ = model.predict(obs, deterministic=True)
    model.learn(16, callback=ActionBiasInit([0.0, 0.0]), reset_num_timesteps=False)
    kept, _ = model.predict(obs, deterministic=True)
    assert np.abs(kept - trained).max() < 0.5 and np.abs(kept).min() > 0.1  # not reset to the zero bias


def test_lib_of_model_tells_sb3_from_sbx_zips(tmp_path: Path) -> None:
    _model("sb3", "ppo", TAKEOFF, n_steps=8, batch_size=16).save(str(tmp_path / "sb3.zip"))
    assert learners.lib_of_model(tmp_path / "sb3.zip") == "sb3"
    (tmp_path / "junk.zip").write_bytes(b"not a zip")
    assert learners.lib_of_model(tmp_path / "junk.zip") is None
    assert learners.lib_of_model(tmp_path / "missing.zip") is None


def test_policy_kwargs_nn_is_the_library_s() -> None:
    import torch.nn

    assert hyperparameters.policy_kwargs("dict(activation_fn=nn.ReLU)")["activation_fn"] is torch.nn.ReLU
    pytest.importorskip("flax")
    import flax.linen

    assert hyperparameters.policy_kwargs("dict(activation_fn=nn.relu)", "sbx")["activation_fn"] is flax.linen.relu


@pytest.mark.filterwarnings("ignore:jax.s CPU backend was made")
def test_xla_single_thread_adds_its_flag_and_keeps_the_user_s(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("XLA_FLAGS", raising=False)
    assert learners.xla_single_thread() == "--xla_cpu_multi_thread_eigen=false" == os.environ["XLA_FLAGS"]
    assert learners.xla_single_thread() == "--xla_cpu_multi_thread_eigen=false"  # once
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=true --xla_dump_to=/tmp/x")
    assert learners.xla_single_thread() == "--xla_cpu_multi_thread_eigen=true --xla_dump_to=/tmp/x"
    monkeypatch.setenv("XLA_FLAGS", "--xla_dump_to=/tmp/x")
    assert learners.xla_single_thread() == "--xla_dump_to=/tmp/x --xla_cpu_multi_thread_eigen=false"


# --- sbx missing -------------------------------------------------------------------------------
def test_a_missing_sbx_fails_with_what_to_install(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "sbx", None)  # `import sbx` raises ImportError, find_spec finds none
    hint = 'pip install "skimmer-gym[sbx]"'
    with pytest.raises(learners.LibraryMissing, match="sbx-rl"):
        train_mod.algo_classes("sbx")
    assert hint in str(learners.unavailable("sbx")) and learners.unavailable("sb3") is None
    out = tmp_path / "run"
    with pytest.raises(SystemExit, match=r"train\.train: --lib sbx needs sbx-rl") as e:
        train_mod.main(["--env", TAKEOFF, "--algo", "ppo", "--lib", "sbx", "--timesteps", "64", "--out", str(out)])
    assert hint in str(e.value) and not out.exists()  # nothing written
    model = tmp_path / "m.zip"
    model.write_bytes(b"")
    with pytest.raises(SystemExit, match=r"train\.evaluate: --lib sbx needs sbx-rl"):
        evaluate.main(["--env", TAKEOFF, "--policy", str(model), "--episodes", "2", "--lib", "sbx"])
    pytest.importorskip("rliable")
    from train import benchmark

    suite = tmp_path / "suite.yml"
    suite.write_text(yaml.safe_dump(_tiny_suite()))
    bench = tmp_path / "bench"
    with pytest.raises(SystemExit, match=r"train\.benchmark: --lib sbx needs sbx-rl"):
        benchmark.main(["--suite", str(suite), "--out", str(bench), "--jobs", "1", "--lib", "sbx"])
    assert not list(bench.glob("*/*.json"))  # not one run started


def test_unknown_libraries_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown learner library 'jax'"):
        train_mod.train(TAKEOFF, "ppo", lib="jax", out=tmp_path / "x")
    with pytest.raises(SystemExit):
        train_mod.main(["--lib", "jax"])
    with pytest.raises(ValueError, match="unknown algo 'tqc' for --lib sb3"):
        train_mod.train(TAKEOFF, "tqc", config=hyperparameters.default_config_path(TAKEOFF, "ppo"), out=tmp_path / "y")


# --- the benchmark -----------------------------------------------------------------------------
def _tiny_suite(**top: Any) -> dict[str, Any]:
    return {
        "name": "tiny-sbx",
        "levels": [TAKEOFF],
        "seeds": 1,
        "budget": {"takeoff": 256, "skim": 256},
        "eval_episodes": 20,
        "algorithms": {
            "ppo": {
                "algo": "ppo",
                "config": "train/configs/{task}_ppo.yml",
                "hyperparameters": {**TINY_HP["ppo"], "eval_freq": 128, "n_eval_episodes": 8},
            }
        },
        "references": {"names": ["random", "planner"], "episodes": {"baselines": 20, "planner": {"takeoff": 1}}},
        "planner": {"takeoff": {"horizon": 4, "samples": 16, "iters": 1, "elites": 4}},
        **top,
    }


def test_plan_jobs_takes_the_entry_s_lib_over_the_suite_s(tmp_path: Path) -> None:
    pytest.importorskip("rliable")
    from train import benchmark

    suite = _tiny_suite(lib="sbx")
    suite["algorithms"]["ppo_sb3"] = {**suite["algorithms"]["ppo"], "lib": "sb3"}
    path = tmp_path / "s.yml"
    path.write_text(yaml.safe_dump(suite))
    jobs = benchmark.plan_jobs(benchmark.load_suite(path), tmp_path, 1)
    libs = {j["id"]: j["lib"] for j in jobs if j["kind"] == "train"}
    assert libs == {"ppo__takeoff__s0": "sbx", "ppo_sb3__takeoff__s0": "sb3"}
    path.write_text(yaml.safe_dump(_tiny_suite(lib="torch")))
    with pytest.raises(ValueError, match="unknown learner library 'torch'"):
        benchmark.load_suite(path)


def test_benchmark_with_lib_sbx_names_its_library_and_never_mixes_records(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _needs_sbx()
    pytest.importorskip("rliable")
    pytest.importorskip("tqdm")
    from train import benchmark

    suite = tmp_path / "tiny.yml"
    suite.write_text(yaml.safe_dump(_tiny_suite()))
    out = tmp_path / "bench"
    argv = ["--suite", str(suite), "--out", str(out), "--jobs", "1", "--reps", "100", "--no-plots"]
    agg = benchmark.main([*argv, "--lib", "sbx"])
    assert agg["counts"] == {"done": 3, "skipped": 0, "failed": 0}
    path = out / "runs" / "ppo__takeoff__s0.json"
    rec = json.loads(path.read_text())
    assert rec["lib"] == "sbx" and rec["sb3_algo"] == "ppo" and rec["training_steps"] >= 256
    assert rec["versions"]["sbx_rl"] and rec["versions"]["jax"] and rec["metrics"]["episodes"] == 20
    assert (out / "work" / "ppo__takeoff__s0" / "model" / "train_meta.json").exists()
    board = (out / "leaderboard.md").read_text()
    assert "Learners: ppo: sbx (sbx-rl " in board
    # the same suite and folder: current for sbx, stale for sb3 (the lib is part of the key)
    jobs = {lib: benchmark.plan_jobs({**benchmark.load_suite(suite), "lib": lib}, out, 1) for lib in ("sbx", "sb3")}
    [sbx_job] = [j for j in jobs["sbx"] if j["kind"] == "train"]
    [sb3_job] = [j for j in jobs["sb3"] if j["kind"] == "train"]
    assert benchmark.stale_reason(sbx_job, rec) is None and benchmark.is_current(sbx_job)
    assert benchmark.stale_reason(sb3_job, rec) == "lib changed: sbx -> sb3"
    capsys.readouterr()
    assert not benchmark.is_current(sb3_job)
    assert "re-running ppo__takeoff__s0: lib changed: sbx -> sb3" in capsys.readouterr().err
    # a record made before records named their library is an SB3 one
    old = {k: v for k, v in rec.items() if k != "lib"}
    assert benchmark.stale_reason(sb3_job, old) is None
    assert benchmark.stale_reason(sbx_job, old) == "lib changed: sb3 -> sbx"
    # resuming with --lib sbx skips the run; an sb3 record of the same algorithm beside it is refused
    again = benchmark.main([*argv, "--lib", "sbx", "--no-report"])
    assert again["counts"] == {"done": 0, "skipped": 3, "failed": 0}
    (out / "runs" / "ppo__takeoff__s1.json").write_text(json.dumps({**rec, "seed": 1, "lib": "sb3"}))
    with pytest.raises(SystemExit, match=r"ppo: 1 sb3, 1 sbx"):
        benchmark.main(["--report", str(out), "--no-plots", "--reps", "100"])
    with pytest.raises(benchmark.MixedLibs):
        benchmark.report(out, plots=False, reps=100)


def test_the_agreement_suite_is_the_default_suite_s_ppo_and_sac_with_sbx(tmp_path: Path) -> None:
    """train/benchmarks/sbx_agreement.yml (docs/benchmark.md: the check that sbx agrees with SB3)
    plans the default suite's PPO and SAC runs on its two 10-seed levels, the same hyperparameters,
    budgets and evaluation, with lib sbx, and the same references."""
    pytest.importorskip("rliable")
    from train import benchmark

    agree = benchmark.plan_jobs(benchmark.load_suite(benchmark.SUITES / "sbx_agreement.yml"), tmp_path, 2)
    full = benchmark.plan_jobs(benchmark.load_suite(benchmark.DEFAULT_SUITE), tmp_path, 2)
    levels = {TAKEOFF, SKIM}
    mine = {j["id"]: j for j in agree if j["kind"] == "train"}
    theirs = {
        j["id"]: j for j in full if j["kind"] == "train" and j["env_id"] in levels and j["algo"] in ("ppo", "sac")
    }
    assert sorted(mine) == sorted(theirs) and len(mine) == 40
    for rid, job in mine.items():
        assert job["lib"] == "sbx" and theirs[rid]["lib"] == "sb3"
        for k in ("hyperparameters", "eval_episodes", "seed", "algo", "threads"):
            assert job[k] == theirs[rid][k], (rid, k)
    refs = {j["id"]: (j["episodes"], j["planner"]) for j in agree if j["kind"] == "reference"}
    assert refs == {
        j["id"]: (j["episodes"], j["planner"]) for j in full if j["kind"] == "reference" and j["env_id"] in levels
    }
