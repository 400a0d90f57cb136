"""Ray RLlib path: env creator and per-runner seeds (no Ray needed), and a one-iteration smoke test.

The Ray tests need ``pip install "skimmer[rllib]"``; they are skipped without it unless
``SKIMMER_REQUIRE_RLLIB=1`` (set by ``make pytest-rllib``, part of ``make test``), which turns a
missing Ray into a failure.
"""

from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path
from typing import Any, Iterator, cast

import numpy as np
import pytest

import skimmer
from skimmer.rllib import EnvCreator, WorkerSeeds, is_checkpoint, registered_name

HAVE_RAY = importlib.util.find_spec("ray") is not None and importlib.util.find_spec("ray.rllib") is not None
REQUIRE = os.environ.get("SKIMMER_REQUIRE_RLLIB") == "1"
needs_ray = pytest.mark.skipif(not HAVE_RAY and not REQUIRE, reason="ray[rllib] not installed (pip install skimmer[rllib])")


# --- no Ray runtime ---------------------------------------------------------------------------
def test_env_creator_gives_native_batch_or_single_env() -> None:
    import gymnasium as gym

    creator = EnvCreator("skimmer/Takeoff-v0")
    venv = creator({"num_envs": 3, "threads": 1, "horizon": 7})
    assert isinstance(venv, WorkerSeeds)
    assert type(venv.unwrapped).__name__ == "SkimmerVectorEnv"
    assert venv.num_envs == 3 and venv.unwrapped.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert cast(Any, venv.unwrapped).config["takeoff"]["horizon"] == 7
    venv.close()
    env = creator({"horizon": 7})
    assert isinstance(env.unwrapped, skimmer.SkimmerEnv) and env.unwrapped.task == "takeoff"
    env.close()
    with pytest.raises(ValueError, match="Nope-v0"):
        EnvCreator("skimmer/Nope-v0")
    with pytest.raises(ValueError, match="horizon"):
        creator({"num_envs": 2, "horizon": -1})
    assert registered_name("skimmer/Skim-v0") == "skimmer-native/Skim-v0"


def test_env_creator_is_picklable() -> None:
    import pickle

    c = pickle.loads(pickle.dumps(EnvCreator("skimmer/Skim-v0")))
    assert c.env_id == "skimmer/Skim-v0"


def test_worker_seeds_give_disjoint_blocks() -> None:
    """Runner w, reset by RLlib with seed s + w, steps envs seeded s + w·N + i: the same states as
    a plain batch reset with s + w·N, and no two runners share a stream."""
    n, s = 4, 10
    blocks = []
    for w in range(3):
        wrapped = WorkerSeeds(skimmer.make_vec("skimmer/Takeoff-v0", n, threads=1), worker_index=w)
        obs, info = wrapped.reset(seed=s + w)
        plain = skimmer.make_vec("skimmer/Takeoff-v0", n, threads=1)
        obs_ref, info_ref = plain.reset(seed=s + w * n)
        np.testing.assert_array_equal(obs, obs_ref)
        np.testing.assert_array_equal(info["y"], info_ref["y"])
        blocks.append(np.asarray(info["y"]).copy())
        # unseeded resets pass through unchanged
        wrapped.reset()
        wrapped.close()
        plain.close()
    ys = np.concatenate(blocks)
    assert len(np.unique(ys)) == ys.size


def test_is_checkpoint(tmp_path: Path) -> None:
    assert not is_checkpoint(tmp_path)
    (tmp_path / "rllib_checkpoint.json").write_text("{}")
    assert is_checkpoint(tmp_path)
    assert not is_checkpoint(tmp_path / "missing")


# --- with Ray: one training iteration, evaluation of the checkpoint ---------------------------
@pytest.fixture(scope="module")
def ray_local() -> Iterator[Any]:
    if not HAVE_RAY:
        pytest.fail("SKIMMER_REQUIRE_RLLIB=1 but ray[rllib] is not installed")
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


SMALL = {"num_envs_per_env_runner": 8, "rollout_fragment_length": "auto", "train_batch_size_per_learner": 256,
         "minibatch_size": 128, "num_epochs": 2, "n_eval_episodes": 8, "eval_freq": 0, "threads": 2}


def _takeoff_algo(seed: int, **hp_over: Any) -> Any:
    """An RLlib PPO algorithm from the Takeoff config, SMALL and ``hp_over``."""
    from train.rllib_train import build_config, default_config_path, load_config

    hp = load_config(default_config_path("skimmer/Takeoff-v0"), "skimmer/Takeoff-v0")
    hp.update(SMALL, **hp_over)
    return build_config("skimmer/Takeoff-v0", hp, seed=seed).build_algo()


@needs_ray
def test_one_rllib_iteration_trains_checkpoints_and_evaluates(ray_local: Any, tmp_path: Path) -> None:
    from train import evaluate as ev
    from train.rllib_train import main

    out = tmp_path / "run"
    hp = [f"{k}={v}" for k, v in SMALL.items()]
    meta = main(["--env", "skimmer/Takeoff-v0", "--iterations", "1", "--out", str(out), "--quiet", "--hp", *hp])
    assert meta["iterations"] == 1
    assert meta["num_timesteps"] >= 256
    assert "SkimmerVectorEnv" in meta["env_runner_envs"]  # the runner steps a native batch
    assert meta["ray"].startswith("already") or meta["ray"].startswith("local")
    for name in ("best_checkpoint", "final_checkpoint"):
        assert is_checkpoint(out / name)
    npz = np.load(out / "evaluations.npz")
    assert npz["results"].shape == (1, 8) and npz["successes"].shape == (1, 8)
    assert json.loads((out / "train_meta.json").read_text())["evaluations"]["last"]["timesteps"] == meta["num_timesteps"]

    # the same evaluation protocol and metrics as the SB3 models
    res = ev.evaluate("skimmer/Takeoff-v0", str(out / "final_checkpoint"), episodes=8, n_envs=8)
    sb3_like = ev.evaluate("skimmer/Takeoff-v0", "constant", episodes=8, n_envs=8)
    assert set(sb3_like) <= set(res)
    # Not `0 <= success_rate <= 1` (true of any ratio): the count is the episodes' own flags, and
    # each flag follows from its episode (a failed take-off runs to the 200-wingbeat horizon
    # unless the integrator fails; a take-off needs a break).
    pe = ev.evaluate("skimmer/Takeoff-v0", str(out / "final_checkpoint"), episodes=8, n_envs=8,
                     per_episode=True)["per_episode"]
    won = np.asarray(pe["success"], dtype=bool)
    assert res["episodes"] == 8 and res["successes"] == int(won.sum()) and res["success_rate"] == won.mean()
    assert np.all(won | (np.asarray(pe["length"]) == 200) | np.asarray(pe["budget_exceeded"], dtype=bool))
    assert np.all(~won | (np.asarray(pe["last_break_time"]) > 0))
    assert res["policy"].endswith("final_checkpoint")
    assert "|" in ev.table([res, sb3_like])

    # deterministic: the same observations give the same actions, inside the box
    pol = ev.load_policy(str(out / "final_checkpoint"), "skimmer/Takeoff-v0")
    obs = np.random.default_rng(0).normal(size=(16, 4)).astype(np.float32)
    a1, a2 = pol(obs), pol(obs)
    np.testing.assert_array_equal(a1, a2)
    assert a1.shape == (16, 2) and np.all(np.abs(a1) <= 1.0)


@needs_ray
def test_action_bias_init_reaches_the_env_runners(ray_local: Any) -> None:
    """The initial policy mean (action_bias_init) is what the runners' modules compute."""
    from train.rllib_train import set_action_bias

    algo = _takeoff_algo(seed=3)
    try:
        set_action_bias(algo, [0.5, -0.5], -1.0)

        def runner_mean(r: Any) -> Any:
            import torch

            if getattr(r, "module", None) is None:
                return None
            with torch.no_grad():
                out = r.module.forward_inference({"obs": torch.zeros((3, 4))})
            return out["action_dist_inputs"].numpy()

        outs = [o for o in algo.env_runner_group.foreach_env_runner(runner_mean) if o is not None]
        assert outs
        for o in outs:
            np.testing.assert_allclose(o[:, :2], 0.5 * np.array([[1.0, -1.0]] * 3), atol=0.05)
            np.testing.assert_allclose(o[:, 2:], -1.0, atol=0.05)
    finally:
        algo.stop()


@needs_ray
def test_two_env_runners_get_disjoint_seed_blocks(ray_local: Any) -> None:
    """Each runner's WorkerSeeds knows its index; their first resets are disjoint blocks."""
    algo = _takeoff_algo(seed=100, num_env_runners=2, num_cpus_per_env_runner=0.5, num_envs_per_env_runner=3,
                         threads=1)
    try:
        def first_reset(r: Any) -> Any:
            if getattr(r, "env", None) is None:
                return None
            _, infos = r.env.reset(seed=r._seed)  # the seed RLlib's first sample() uses
            return int(r.worker_index), [float(i["y"]) for i in infos]  # RLlib lists the infos

        got = sorted(x for x in algo.env_runner_group.foreach_env_runner(first_reset) if x is not None)
    finally:
        algo.stop()
    assert [w for w, _ in got] == [1, 2]
    for w, ys in got:
        ref = skimmer.make_vec("skimmer/Takeoff-v0", 3, threads=1)
        _, info = ref.reset(seed=100 + w * 3)
        assert ys == np.asarray(info["y"]).tolist()
        ref.close()
    assert len(set(got[0][1]) | set(got[1][1])) == 6


def test_rllib_config_files_parse() -> None:
    from train.rllib_train import CONFIG_DIR, load_config

    paths = sorted(CONFIG_DIR.glob("*_rllib_ppo.yml"))
    assert [p.name for p in paths] == ["skim_rllib_ppo.yml", "takeoff_rllib_ppo.yml"]
    for path in paths:
        env_id = "skimmer/Takeoff-v0" if path.name.startswith("takeoff") else "skimmer/Skim-v0"
        hp = load_config(path, env_id)
        assert {"n_timesteps", "num_env_runners", "num_envs_per_env_runner", "action_bias_init"} <= set(hp)


def test_rllib_config_rejects_unknown_keys(tmp_path: Path) -> None:
    from train.rllib_train import load_config

    p = tmp_path / "bad.yml"
    p.write_text("skimmer/Takeoff-v0:\n  lr: 0.001\n  learning_rat: 0.1\n")
    with pytest.raises(ValueError, match="learning_rat"):
        load_config(p, "skimmer/Takeoff-v0")
    with pytest.raises(ValueError, match="Skim-v0"):
        load_config(p, "skimmer/Skim-v0")
