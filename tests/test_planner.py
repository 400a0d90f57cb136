"""The planning reference (skimmer.tools.planner): better than the baselines on a tiny budget, deterministic."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import skimmer
from never_done import NeverDone
from skimmer import controllers
from skimmer.rollout import rollout
from skimmer.tools.planner import Planner, _with_stream

# The state bytes' layout (src/env/snapshot.rs, "SKS3"): the ChaCha8 stream word (u64) follows
# magic, fingerprint, 7 f64, mode/fast, beat, phase, two f64 and the 32-byte seed.
_STATE_LEN = 215
_STREAM_AT = 4 + 8 + 9 * 8 + 2 + 8 + 1 + 2 * 8 + 32

SEED = 2_000_000  # train.EVAL_SEED: the held-out episodes


def test_planner_beats_random_and_best_constant_on_skim() -> None:
    pl = Planner("skimmer/Skim-v1", horizon=8, samples=48, iters=2, elites=8, seed=0, threads=1)
    ep, recs = pl.episodes(2, SEED)
    pl.close()
    am = skimmer.action_map("skimmer/Skim-v1")
    best_constant = controllers.Constant(2.5, 2.0, am)  # results/baselines.json: q = 2.5, p = 2
    const = rollout("skimmer/Skim-v1", best_constant, 2, SEED, threads=1)
    rand = rollout("skimmer/Skim-v1", controllers.Random(0), 2, SEED, threads=1)
    assert ep.success.all() and not ep.broke.any()
    assert ep.ret.min() > const.ret.max() + 10.0 and const.ret.min() > rand.ret.max()
    assert all(r["decisions"] == 200 and r["ms_per_decision"] > 0 and r["fallbacks"] == 0 for r in recs)


def test_planner_takes_off_and_is_deterministic_for_a_seed() -> None:
    a = Planner("skimmer/Takeoff-v1", horizon=6, samples=32, iters=2, elites=6, seed=3, threads=1)
    b = Planner("skimmer/Takeoff-v1", horizon=6, samples=32, iters=2, elites=6, seed=3, threads=2)
    ra, rb = a.episode(SEED), b.episode(SEED)
    assert ra["success"] and ra["ret"] > 10.0  # random: about -28, the best constant 9.4
    for k in ("ret", "length", "effort", "last_break_time", "x"):
        assert ra[k] == rb[k]  # the same for any thread count
    again = a.episode(SEED)
    assert again["ret"] == ra["ret"]
    a.close()
    b.close()


def test_act_on_an_env_and_the_terminal_value() -> None:
    pl = Planner("skimmer/Takeoff-v1", horizon=4, samples=16, iters=1, elites=4, seed=0, threads=1)
    assert pl.value == "shaped" and not pl.nominal
    env = gym.make("skimmer/Takeoff-v1")
    env.reset(seed=SEED)
    a = pl.act(env)
    assert a.shape == (2,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
    skim = Planner("skimmer/Skim-v1", horizon=2, samples=4, iters=1, elites=2)
    assert skim.value == "survival" and skim.noise_samples == 1
    shaky = Planner("skimmer/Skim-Shaky-v1", horizon=2, samples=4, iters=1, elites=2)
    assert shaky.noise_samples == 4 and not shaky.nominal  # actuation noise: 4 draws per candidate
    assert Planner("skimmer/Skim-Noisy-v1", horizon=2, samples=4, iters=1, elites=2).noise_samples == 4
    assert Planner("skimmer/Skim-Partial-v1", horizon=2, samples=4, iters=1, elites=2).noise_samples == 1
    with pytest.raises(ValueError):
        Planner("skimmer/Skim-v1", samples=4, elites=8)


def test_nominal_model_on_partial_levels() -> None:
    pl = Planner("skimmer/Takeoff-Partial-v1", horizon=4, samples=16, iters=1, elites=4, seed=0, threads=1)
    assert pl.nominal and pl.plan_id == "skimmer/Takeoff-v1"
    env = gym.make("skimmer/Takeoff-Partial-v1")
    obs, _ = env.reset(seed=SEED)
    with pytest.raises(ValueError, match="obs="):
        pl.act(env)
    assert pl.act(env, obs).shape == (2,)
    assert not Planner("skimmer/Takeoff-Shaky-v1", horizon=2, samples=4, iters=1, elites=2).nominal


def test_candidates_get_independent_random_streams() -> None:
    env = gym.make("skimmer/Takeoff-Shaky-v1")
    env.reset(seed=SEED)
    s = skimmer.get_state(env)
    assert len(s) == _STATE_LEN and s[:4] == b"SKS3"
    t = _with_stream(s, 12345)
    assert t != s and t[:_STREAM_AT] == s[:_STREAM_AT] and t[_STREAM_AT + 8 :] == s[_STREAM_AT + 8 :]
    vec = skimmer.make_vec("skimmer/Takeoff-Shaky-v1", 2, seed=0, threads=1)
    vec.reset(seed=0)
    vec.set_state([s, t])  # the core accepts the new stream
    act = np.full((2, 2), 0.5)
    q = [vec.step(act)[4]["q"] for _ in range(3)]
    assert any(row[0] != row[1] for row in q)  # actuation noise drawn from different streams
    assert _with_stream(b"not a state", 1) == b"not a state"


# --- episode loops that never end raise instead of hanging ------------------------------------
class _NeverDoneVec:
    """A native vector env whose done flags never come (the batch mutant that used to hang)."""

    def __init__(self, venv: Any) -> None:
        self._venv = venv

    def __getattr__(self, name: str) -> Any:
        return getattr(self._venv, name)

    def step(self, actions: Any) -> Any:
        obs, rew, term, trunc, info = self._venv.step(actions)
        return obs, rew, np.zeros_like(term), np.zeros_like(trunc), info


def test_a_rollout_whose_batch_never_ends_raises_naming_the_env_and_the_cap(monkeypatch: pytest.MonkeyPatch) -> None:
    const = controllers.Constant(2.5, 1.0, skimmer.action_map("skimmer/Skim-v1"))
    import skimmer.rollout as rollout_module

    make_vec = skimmer.make_vec
    monkeypatch.setattr(rollout_module, "make_vec", lambda *a, **k: _NeverDoneVec(make_vec(*a, **k)))
    with pytest.raises(RuntimeError, match=r"skimmer/Skim-v1: an episode ran 27 steps .* cap of 26"):
        rollout("skimmer/Skim-v1", const, episodes=3, seed=0, env_kwargs={"horizon": 10})


def test_a_planner_episode_that_never_ends_raises(monkeypatch: pytest.MonkeyPatch) -> None:
    planner = Planner("skimmer/Skim-v1", 2, 4, 1, 2, threads=1, env_kwargs={"horizon": 4})
    make = gym.make
    monkeypatch.setattr(gym, "make", lambda *a, **k: NeverDone(make(*a, **k)))
    with pytest.raises(RuntimeError, match=r"skimmer/Skim-v1: an episode ran 21 steps .* cap of 20"):
        planner.episode(0)
