"""rl-zoo3 trains ``train/configs/*.yml`` as they are (``pip install "skimmer-gym[zoo]"``).

Each config's env-id section holds only what rl-zoo3 understands; for the same seed, rl-zoo3 and
``python -m train.train`` train the same policy (bit-identical parameters and reward statistics:
rl-zoo3 steps a DummyVecEnv of ``gymnasium.make`` envs, train.train the native batch, and the two
give the same transitions); rl-zoo3's ``enjoy`` and the project's ``train.evaluate`` load what
rl-zoo3 wrote.

The rl-zoo3 tests skip without it unless ``SKIMMER_REQUIRE_ZOO=1`` (``make wheel-test``, part of
``make test``, sets it; the lock puts the ``zoo`` extra into .venv).
"""

from __future__ import annotations

import importlib.util
import inspect
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the repository root: `train` package

from train import evaluate, hyperparameters  # noqa: E402
from train import train as train_mod  # noqa: E402

HAVE_ZOO = importlib.util.find_spec("rl_zoo3") is not None
REQUIRE = os.environ.get("SKIMMER_REQUIRE_ZOO") == "1"
needs_zoo = pytest.mark.skipif(
    not HAVE_ZOO and not REQUIRE, reason='rl_zoo3 not installed (pip install "skimmer-gym[zoo]")'
)

TAKEOFF, SKIM = "skimmer/Takeoff-v1", "skimmer/Skim-v1"
CONFIGS = sorted(p for p in hyperparameters.CONFIG_DIR.glob("*.yml") if "rllib" not in p.name)
# the hyperparameters rl-zoo3's ExperimentManager takes out before the algorithm's constructor
ZOO_KEYS = {
    "n_timesteps",
    "n_envs",
    "policy",
    "normalize",
    "env_kwargs",
    "callback",
    "env_wrapper",
    "vec_env_wrapper",
    "frame_stack",
    "monitor_kwargs",
    "noise_type",
    "noise_std",
}


def _zoo() -> Any:
    if not HAVE_ZOO:
        pytest.fail("SKIMMER_REQUIRE_ZOO=1 but rl_zoo3 is not installed")
    import rl_zoo3

    return rl_zoo3


def _env_id(path: Path) -> str:
    return TAKEOFF if path.name.startswith("takeoff") else SKIM


@needs_zoo
@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_config_sections_are_rl_zoo3_hyperparameters(path: Path) -> None:
    """The env id's section: rl-zoo3's keys and the algorithm's constructor arguments, nothing
    else; its callbacks build as rl-zoo3 builds them; the ``train.train`` section rl-zoo3 ignores."""
    zoo = _zoo()
    from rl_zoo3.utils import get_callback_list
    from stable_baselines3.common.callbacks import BaseCallback

    algo = path.stem.split("_")[-1]
    data = yaml.safe_load(path.read_text())
    assert set(data) == {_env_id(path), hyperparameters.TRAIN_SECTION}, set(data)
    section = data[_env_id(path)]
    ctor = set(inspect.signature(zoo.ALGOS[algo].__init__).parameters)
    assert set(section) - ZOO_KEYS <= ctor, sorted(set(section) - ZOO_KEYS - ctor)
    assert set(data[hyperparameters.TRAIN_SECTION]) <= set(hyperparameters.TRAIN_KEYS)
    callbacks = get_callback_list(section)
    assert [type(c).__name__ for c in callbacks] == ["ActionBiasInit"]
    assert isinstance(callbacks[0], BaseCallback) and len(callbacks[0].bias) == 2
    assert (
        callbacks[0].bias
        == hyperparameters.load_config(path, _env_id(path))["callback"][0][hyperparameters.ACTION_BIAS_INIT]["bias"]
    )


def _params(path: Path, algo: str) -> dict[str, Any]:
    cls = train_mod.algo_classes()[algo]
    return dict(cls.load(str(path), device="cpu").policy.state_dict())


RUNS = [
    # env id, algo, timesteps, the same small settings for both (rl-zoo3 --hyperparams, train.train --hp)
    (TAKEOFF, "ppo", 2048, {"n_envs": 8, "n_steps": 64, "batch_size": 128, "n_epochs": 2}),
    (
        SKIM,
        "sac",
        768,
        {"n_envs": 4, "learning_starts": 256, "buffer_size": 2048, "batch_size": 64, "gradient_steps": 1},
    ),
]


def _run_zoo(script: str, algo: str, env_id: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``python -m rl_zoo3.<script>`` of ``algo`` on ``env_id`` on the CPU, which must succeed."""
    cmd = [sys.executable, "-m", f"rl_zoo3.{script}", "--algo", algo, "--env", env_id, "--gym-packages", "skimmer"]
    p = subprocess.run([*cmd, "--device", "cpu", *args], cwd=cwd, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return p


@needs_zoo
@pytest.mark.parametrize("env_id, algo, steps, small", RUNS, ids=[f"{r[1]}-{r[0].split('/')[1]}" for r in RUNS])
def test_rl_zoo3_trains_what_train_train_trains_and_loads_for_evaluation(
    tmp_path: Path, env_id: str, algo: str, steps: int, small: dict[str, Any]
) -> None:
    _zoo()
    config = hyperparameters.default_config_path(env_id, algo)
    logs = tmp_path / "logs"
    _run_zoo(
        "train",
        algo,
        env_id,
        "-conf",
        str(config.relative_to(ROOT)),
        "-n",
        str(steps),
        "--seed",
        "0",
        "--num-threads",
        "1",
        "--eval-freq",
        str(steps // 2),
        "--eval-episodes",
        "4",
        "-f",
        str(logs),
        "--verbose",
        "0",
        "--hyperparams",
        *[f"{k}:{v}" for k, v in small.items()],
        cwd=ROOT,
    )
    run = logs / algo / f"{env_id.replace('/', '-')}_1"
    name = env_id.replace("/", "-")
    for f in (f"{name}.zip", "best_model.zip", "evaluations.npz", f"{name}/config.yml", f"{name}/vecnormalize.pkl"):
        assert (run / f).exists(), (f, sorted(str(x.relative_to(run)) for x in run.rglob("*")))

    out = tmp_path / "train_train"
    train_mod.main(
        [
            "--env",
            env_id,
            "--algo",
            algo,
            "--out",
            str(out),
            "--timesteps",
            str(steps),
            "--seed",
            "0",
            "--no-progress",
            "--quiet",
            "--hp",
            *[f"{k}={v}" for k, v in small.items()],
            f"eval_freq={10 * steps}",
            "checkpoint_freq=0",
        ]
    )  # no evaluation: it changes nothing

    # the same policy, bit for bit, and the same reward statistics
    zoo_params, ours = _params(run / f"{name}.zip", algo), _params(out / "final_model.zip", algo)
    assert zoo_params.keys() == ours.keys()
    import torch

    differ = [k for k in ours if not torch.equal(zoo_params[k], ours[k])]
    assert not differ, differ
    import pickle

    with open(run / name / "vecnormalize.pkl", "rb") as fh:
        zoo_vn = pickle.load(fh)
    with open(out / "vecnormalize.pkl", "rb") as fh:
        our_vn = pickle.load(fh)
    assert (zoo_vn.ret_rms.mean, zoo_vn.ret_rms.var, zoo_vn.gamma) == (
        our_vn.ret_rms.mean,
        our_vn.ret_rms.var,
        our_vn.gamma,
    )
    assert not zoo_vn.norm_obs and zoo_vn.norm_reward

    # the project's evaluation loads rl-zoo3's model: the same episodes as train.train's model
    a = evaluate.evaluate(env_id, str(run / f"{name}.zip"), 16)
    b = evaluate.evaluate(env_id, str(out / "final_model.zip"), 16)
    assert a["episodes"] == 16 and a["return_mean"] == b["return_mean"] and a["success_rate"] == b["success_rate"]
    assert evaluate.evaluate(env_id, str(run / "best_model.zip"), 4)["episodes"] == 4

    # rl-zoo3's own evaluation, from another folder (it needs no train/ package)
    p = _run_zoo(
        "enjoy",
        algo,
        env_id,
        "-f",
        str(logs),
        "--exp-id",
        "1",
        "-n",
        "400",
        "--no-render",
        "--deterministic",
        cwd=tmp_path,
    )
    assert "Mean reward" in p.stdout or "Episode Reward" in p.stdout, p.stdout[-2000:]

    # rl-zoo3's record_video, by the invocation of docs/training.md (it has no --gym-packages)
    videos = tmp_path / "videos"
    cmd = _documented_record_video(algo, env_id, logs, videos)
    p = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    made = list(videos.glob(f"*{name}*.mp4"))
    assert len(made) == 1 and made[0].stat().st_size > 0, sorted(videos.iterdir())


def _documented_record_video(algo: str, env_id: str, logs: Path, videos: Path) -> list[str]:
    """The record_video line of docs/training.md, run on this interpreter, for ``algo`` on
    ``env_id`` with the logs in ``logs``, a short video into ``videos``."""
    import shlex

    text = (ROOT / "docs" / "training.md").read_text().replace("\\\n", " ")
    line = next(ln for ln in text.splitlines() if 'runpy.run_module("rl_zoo3.record_video"' in ln)
    argv = shlex.split(line, comments=True)
    assert argv[:2] == ["python", "-c"] and "import runpy, skimmer;" in argv[2], argv
    sub = {"--algo": algo, "--env": env_id, "-f": str(logs), "-n": "30", "-o": str(videos)}
    out = [sys.executable, *argv[1:3]]
    rest = argv[3:]
    for i, a in enumerate(rest):
        out.append(sub[rest[i - 1]] if i > 0 and rest[i - 1] in sub else a)
    assert all(k in rest for k in sub), rest
    return out


def test_action_bias_init_leaves_a_trained_model_alone(tmp_path: Path) -> None:
    """Continuing a trained model (rl-zoo3 ``--trained-agent``) keeps its weights: the callback
    biases only a model whose optimizer has not stepped."""
    from stable_baselines3 import PPO

    import skimmer

    env = skimmer.make_vec(TAKEOFF, 2, seed=0, backend="sb3", threads=1)
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    cb = train_mod.ActionBiasInit(bias=[1.0, -1.0])
    model.learn(64, callback=cb)
    bias = model.policy.action_net.bias.detach().clone()
    assert np.allclose(bias.numpy(), [1.0, -1.0], atol=0.2)
    model.save(str(tmp_path / "m"))
    again = PPO.load(str(tmp_path / "m"), env=env, device="cpu")
    again.learn(0, callback=train_mod.ActionBiasInit(bias=[-1.0, 1.0]), reset_num_timesteps=True)
    import torch

    assert torch.equal(again.policy.action_net.bias.detach(), bias)  # not reset to [-1, 1]
    env.close()


def test_train_train_reads_both_sections(tmp_path: Path) -> None:
    """load_config: the env id's section plus the train.train one (unknown keys there are an
    error); split_config undoes it; the old ``action_bias_init`` key becomes the callback's bias."""
    hp = hyperparameters.load_config(hyperparameters.default_config_path(TAKEOFF, "ppo"), TAKEOFF)
    assert hp["eval_freq"] == 20000 and hp["threads"] == 2 and hp["n_envs"] == 32
    assert hp["callback"] == [{hyperparameters.ACTION_BIAS_INIT: {"bias": [1.0, -1.0]}}]
    zoo_hp, train_hp = hyperparameters.split_config(hp)
    assert set(train_hp) == set(hyperparameters.TRAIN_KEYS) and not set(zoo_hp) & set(hyperparameters.TRAIN_KEYS)
    bad = tmp_path / "bad.yml"
    bad.write_text("skimmer/Takeoff-v1:\n  n_timesteps: 10\ntrain.train:\n  eval_frq: 5\n")
    with pytest.raises(ValueError, match="eval_frq"):
        hyperparameters.load_config(bad, TAKEOFF)
    other = {"stable_baselines3.common.callbacks.StopTrainingOnMaxEpisodes": {"max_episodes": 3}}
    got = hyperparameters.with_action_bias(
        [{hyperparameters.ACTION_BIAS_INIT: {"bias": [0.0, 0.0]}}, other], [0.5, -1.0]
    )
    assert got == [{hyperparameters.ACTION_BIAS_INIT: {"bias": [0.5, -1.0]}}, other]
    assert hyperparameters.callback_entries("a.B") == [("a.B", {})]
    with pytest.raises(ValueError, match="callback"):
        hyperparameters.callback_entries([{"a.B": {}, "c.D": {}}])
