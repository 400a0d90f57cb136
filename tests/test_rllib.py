"""Ray RLlib path: env creator and per-runner seeds (no Ray needed), and a one-iteration smoke test.

The Ray tests need ``pip install "skimmer-gym[rllib]"``; they are skipped without it unless
``SKIMMER_REQUIRE_RLLIB=1`` (set by ``make pytest-rllib``, part of ``make test``), which turns a
missing Ray into a failure.
"""

from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path
from typing import Any, cast

import numpy as np
import pytest

import skimmer
from skimmer.rllib import EnvCreator, WorkerSeeds, is_checkpoint, registered_name

HAVE_RAY = importlib.util.find_spec("ray") is not None and importlib.util.find_spec("ray.rllib") is not None
REQUIRE = os.environ.get("SKIMMER_REQUIRE_RLLIB") == "1"
needs_ray = pytest.mark.skipif(
    not HAVE_RAY and not REQUIRE, reason="ray[rllib] not installed (pip install skimmer-gym[rllib])"
)


# --- no Ray runtime ---------------------------------------------------------------------------
def test_env_creator_gives_native_batch_or_single_env() -> None:
    import gymnasium as gym

    creator = EnvCreator("skimmer/Takeoff-v1")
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
    assert registered_name("skimmer/Skim-v1") == "skimmer-native/Skim-v1"


def test_env_creator_is_picklable() -> None:
    import pickle

    c = pickle.loads(pickle.dumps(EnvCreator("skimmer/Skim-v1")))
    assert c.env_id == "skimmer/Skim-v1"


def test_worker_seeds_give_disjoint_blocks() -> None:
    """Runner w, reset by RLlib with seed s + w, steps envs seeded s + w·N + i: the same states as
    a plain batch reset with s + w·N, and no two runners share a stream."""
    n, s = 4, 10
    blocks = []
    for w in range(3):
        wrapped = WorkerSeeds(skimmer.make_vec("skimmer/Takeoff-v1", n, threads=1), worker_index=w)
        obs, info = wrapped.reset(seed=s + w)
        plain = skimmer.make_vec("skimmer/Takeoff-v1", n, threads=1)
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


class _Scripted:
    """Per-env scripted rewards and episode ends, for SB3's VecNormalize and RunningReturnStd alike."""

    def __init__(self, n_envs: int, steps: int, seed: int) -> None:
        rng = np.random.default_rng(seed)
        self.rewards = rng.normal(0.5, 2.0, size=(steps, n_envs)).astype(np.float32)
        self.dones = rng.random((steps, n_envs)) < 0.08

    def vecnormalize(self, gamma: float) -> Any:
        """SB3's VecNormalize(norm_obs=False, norm_reward=True) after stepping the script."""
        import gymnasium as gym
        from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

        script = self

        class Env(gym.Env):  # type: ignore[type-arg]
            observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
            action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

            def __init__(self, i: int) -> None:
                self.i, self.t = i, 0

            def reset(self, *, seed: Any = None, options: Any = None) -> Any:
                return np.zeros(1, np.float32), {}

            def step(self, action: Any) -> Any:
                t, self.t = self.t, self.t + 1
                return (
                    np.zeros(1, np.float32),
                    float(script.rewards[t, self.i]),
                    bool(script.dones[t, self.i]),
                    False,
                    {},
                )

        n = self.rewards.shape[1]
        vn = VecNormalize(
            DummyVecEnv([lambda i=i: Env(i) for i in range(n)]), norm_obs=False, norm_reward=True, gamma=gamma
        )
        vn.reset()
        for _ in range(len(self.rewards)):
            vn.step(np.zeros((n, 1), np.float32))
        return vn

    def chunks(self, start: int, stop: int) -> list[tuple[str, bool, bool, Any]]:
        """Steps start..stop as RLlib episode chunks ``(id, continues, done, rewards)``; ids count
        the episodes of env i (``i.k``)."""
        out = []
        for i in range(self.rewards.shape[1]):
            k = int(self.dones[:start, i].sum())
            t0 = start
            for t in range(start, stop):
                if self.dones[t, i] or t == stop - 1:
                    continued = t0 > 0 and not self.dones[t0 - 1, i]
                    out.append(
                        (f"{i}.{k}", continued, bool(self.dones[t, i]), self.rewards[t0 : t + 1, i].astype(np.float64))
                    )
                    k, t0 = k + int(self.dones[t, i]), t + 1
        return out


def test_running_return_std_is_vecnormalize_reward_scaling() -> None:
    """Fed two rollouts as episode chunks (episodes going on across them), RunningReturnStd has
    SB3's VecNormalize statistics after the same steps, and scales rewards as it does."""
    from skimmer.rllib import RunningReturnStd

    script, gamma = _Scripted(n_envs=5, steps=120, seed=4), 0.97
    vn = script.vecnormalize(gamma)
    stats = RunningReturnStd(gamma=gamma)
    for start, stop in ((0, 64), (64, 120)):
        disc = stats.discounted(script.chunks(start, stop))
        stats.update(np.concatenate(disc))
    np.testing.assert_allclose(
        [stats.mean, stats.var, stats.count], [vn.ret_rms.mean, vn.ret_rms.var, vn.ret_rms.count], rtol=1e-10
    )
    r = np.array([-30.0, -1.0, 0.0, 0.25, 3.0, 40.0])
    np.testing.assert_allclose(stats.scale(r), vn.normalize_reward(r), rtol=1e-6)  # SB3 returns float32
    assert stats.scale(np.array([1e6]))[0] == 10.0  # clipped as VecNormalize clips
    state = stats.get_state()
    again = RunningReturnStd(gamma=gamma)
    again.set_state(state)
    assert again.get_state() == state and again.returns  # the episodes going on are carried


def test_rllib_configs_normalise_rewards_like_the_sb3_configs() -> None:
    """Each RLlib config normalises rewards where its SB3 PPO counterpart's VecNormalize does."""
    import yaml

    from train.rllib_train import CONFIG_DIR, _normalize_reward_kwargs, load_config

    for path in sorted(CONFIG_DIR.glob("*_rllib_ppo.yml")):
        env_id = "skimmer/Takeoff-v1" if path.name.startswith("takeoff") else "skimmer/Skim-v1"
        sb3 = yaml.safe_load((CONFIG_DIR / path.name.replace("_rllib", "")).read_text())[env_id]
        sb3_norm = "norm_reward=True" in str(sb3.get("normalize", ""))
        assert (_normalize_reward_kwargs(load_config(path, env_id).get("normalize_reward")) is not None) == sb3_norm
    assert _normalize_reward_kwargs(True) == {} and _normalize_reward_kwargs(False) is None
    assert _normalize_reward_kwargs({"clip_reward": 5}) == {"clip_reward": 5.0}
    with pytest.raises(ValueError, match="normalize_reward"):
        _normalize_reward_kwargs({"clip": 5})


# --- with Ray: one training iteration, evaluation of the checkpoint ---------------------------
@pytest.fixture
def ray_local(request: pytest.FixtureRequest) -> Any:
    """conftest's ray_session, where a missing Ray fails under SKIMMER_REQUIRE_RLLIB=1."""
    if not HAVE_RAY:
        pytest.fail("SKIMMER_REQUIRE_RLLIB=1 but ray[rllib] is not installed")
    return request.getfixturevalue("ray_session")


SMALL = {
    "num_envs_per_env_runner": 8,
    "rollout_fragment_length": "auto",
    "train_batch_size_per_learner": 256,
    "minibatch_size": 128,
    "num_epochs": 2,
    "n_eval_episodes": 8,
    "eval_freq": 0,
    "threads": 2,
}


def _takeoff_algo(seed: int, **hp_over: Any) -> Any:
    """An RLlib PPO algorithm from the Takeoff config, SMALL and ``hp_over``."""
    from train.rllib_train import build_config, default_config_path, load_config

    hp = load_config(default_config_path("skimmer/Takeoff-v1"), "skimmer/Takeoff-v1")
    hp.update(SMALL, **hp_over)
    return build_config("skimmer/Takeoff-v1", hp, seed=seed).build_algo()


@needs_ray
def test_one_rllib_iteration_trains_checkpoints_and_evaluates(ray_local: Any, tmp_path: Path) -> None:
    from train import evaluate as ev
    from train.rllib_train import main

    out = tmp_path / "run"
    hp = [f"{k}={v}" for k, v in SMALL.items()]
    meta = main(["--env", "skimmer/Takeoff-v1", "--iterations", "1", "--out", str(out), "--quiet", "--hp", *hp])
    assert meta["iterations"] == 1
    assert meta["num_timesteps"] >= 256
    assert "SkimmerVectorEnv" in meta["env_runner_envs"]  # the runner steps a native batch
    assert meta["ray"].startswith("already") or meta["ray"].startswith("local")
    for name in ("best_checkpoint", "final_checkpoint"):
        assert is_checkpoint(out / name)
    import csv

    with open(out / "progress.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert float(rows[0]["reward_return_std"]) > 0  # the config normalises rewards (normalize_reward)
    npz = np.load(out / "evaluations.npz")
    assert npz["results"].shape == (1, 8) and npz["successes"].shape == (1, 8)
    assert (
        json.loads((out / "train_meta.json").read_text())["evaluations"]["last"]["timesteps"] == meta["num_timesteps"]
    )

    # the same evaluation protocol and metrics as the SB3 models
    res = ev.evaluate("skimmer/Takeoff-v1", str(out / "final_checkpoint"), episodes=8, n_envs=8)
    sb3_like = ev.evaluate("skimmer/Takeoff-v1", "constant", episodes=8, n_envs=8)
    assert set(sb3_like) <= set(res)
    # Not `0 <= success_rate <= 1` (true of any ratio): the count is the episodes' own flags, and
    # each flag follows from its episode (a failed take-off runs to the 200-wingbeat horizon
    # unless the integrator fails; a take-off needs a break).
    pe = ev.evaluate("skimmer/Takeoff-v1", str(out / "final_checkpoint"), episodes=8, n_envs=8, per_episode=True)[
        "per_episode"
    ]
    won = np.asarray(pe["success"], dtype=bool)
    assert res["episodes"] == 8 and res["successes"] == int(won.sum()) and res["success_rate"] == won.mean()
    assert np.all(won | (np.asarray(pe["length"]) == 200) | np.asarray(pe["budget_exceeded"], dtype=bool))
    assert np.all(~won | (np.asarray(pe["last_break_time"]) > 0))
    assert res["policy"].endswith("final_checkpoint")
    assert "|" in ev.table([res, sb3_like])

    # deterministic: the same observations give the same actions, inside the box
    pol = ev.load_policy(str(out / "final_checkpoint"), "skimmer/Takeoff-v1")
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
    algo = _takeoff_algo(seed=100, num_env_runners=2, num_cpus_per_env_runner=0.5, num_envs_per_env_runner=3, threads=1)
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
        ref = skimmer.make_vec("skimmer/Takeoff-v1", 3, threads=1)
        _, info = ref.reset(seed=100 + w * 3)
        assert ys == np.asarray(info["y"]).tolist()
        ref.close()
    assert len(set(got[0][1]) | set(got[1][1])) == 6


@needs_ray
def test_normalize_rewards_connector_scales_episode_chunks_as_vecnormalize(ray_local: Any) -> None:
    """The learner connector piece on RLlib episode chunks (read-only reward arrays, as they come
    from a remote runner; an episode going on into the next call) gives VecNormalize's statistics."""
    from ray.rllib.env.single_agent_episode import SingleAgentEpisode

    from skimmer.rllib import NormalizeRewards

    script, gamma = _Scripted(n_envs=3, steps=50, seed=9), 0.99
    vn = script.vecnormalize(gamma)
    piece = NormalizeRewards(gamma=gamma)
    t_of: dict[str, int] = {}
    for start, stop in ((0, 30), (30, 50)):
        episodes = []
        for eid, continued, done, r in script.chunks(start, stop):
            n = len(r)
            ep = SingleAgentEpisode(
                id_=eid,
                observations=[np.zeros(4, np.float32)] * (n + 1),
                actions=[np.zeros(2, np.float32)] * n,
                rewards=list(r),
                terminated=done,
                len_lookback_buffer=0,
                t_started=t_of.get(eid, 0) if continued else 0,
            )
            ep = ep.to_numpy()
            ep.rewards.data.flags.writeable = False
            t_of[eid] = (t_of.get(eid, 0) if continued else 0) + n
            episodes.append((ep, r))
        piece(rl_module=None, batch={}, episodes=[e for e, _ in episodes])
        for ep, r in episodes:
            np.testing.assert_allclose(ep.get_rewards(), piece.stats.scale(r), rtol=1e-6)
    np.testing.assert_allclose([piece.stats.mean, piece.stats.var], [vn.ret_rms.mean, vn.ret_rms.var], rtol=1e-10)


def _learner_connectors(algo: Any) -> list[str]:
    """The class names of the (first) learner's connector pipeline, in order."""
    return [
        r.get()
        for r in algo.learner_group.foreach_learner(
            lambda learner: [type(c).__name__ for c in learner._learner_connector.connectors]
        )
    ][0]


@needs_ray
def test_normalize_reward_puts_the_piece_first_and_keeps_its_state(ray_local: Any, tmp_path: Path) -> None:
    """normalize_reward: the learner's pipeline starts with NormalizeRewards (before PPO's
    AddOneTsToEpisodesAndTruncate), training updates its statistics, a checkpoint keeps them."""
    from ray.rllib.algorithms.algorithm import Algorithm

    algo = _takeoff_algo(seed=5, normalize_reward=True)
    try:
        names = _learner_connectors(algo)
        assert names[:2] == ["NormalizeRewards", "AddOneTsToEpisodesAndTruncate"], names
        result = algo.train()
        std = result["learners"]["__all_modules__"]["normalize_rewards_return_std"]
        state = algo.learner_group.get_state()["learner"]["normalize_rewards"]
        assert state["count"] >= 256 and std == pytest.approx(np.sqrt(state["var"]))
        algo.save(str(tmp_path / "ckpt"))
    finally:
        algo.stop()
    again = Algorithm.from_checkpoint(str(tmp_path / "ckpt"))
    try:
        assert again.learner_group.get_state()["learner"]["normalize_rewards"] == state
    finally:
        again.stop()
    plain = _takeoff_algo(seed=5, normalize_reward=False)
    try:
        assert "NormalizeRewards" not in _learner_connectors(plain)
    finally:
        plain.stop()


def test_rllib_config_files_parse() -> None:
    from train.rllib_train import CONFIG_DIR, load_config

    paths = sorted(CONFIG_DIR.glob("*_rllib_ppo.yml"))
    assert [p.name for p in paths] == ["skim_rllib_ppo.yml", "takeoff_rllib_ppo.yml"]
    for path in paths:
        env_id = "skimmer/Takeoff-v1" if path.name.startswith("takeoff") else "skimmer/Skim-v1"
        hp = load_config(path, env_id)
        assert {"n_timesteps", "num_env_runners", "num_envs_per_env_runner", "action_bias_init"} <= set(hp)


def test_rllib_config_rejects_unknown_keys(tmp_path: Path) -> None:
    from train.rllib_train import load_config

    p = tmp_path / "bad.yml"
    p.write_text("skimmer/Takeoff-v1:\n  lr: 0.001\n  learning_rat: 0.1\n")
    with pytest.raises(ValueError, match="learning_rat"):
        load_config(p, "skimmer/Takeoff-v1")
    with pytest.raises(ValueError, match="Skim-v1"):
        load_config(p, "skimmer/Skim-v1")
