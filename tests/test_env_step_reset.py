"""gymnasium API of ``skimmer/Takeoff-v1`` and ``skimmer/Skim-v1`` (python/skimmer/env.py):
actions (bad ones change nothing, huge ones are clipped), steps outside an episode, seeding,
reset options, observations and infos (one table for the single env and the batch)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
import pytest
from numpy.typing import NDArray

import skimmer
from env_helpers import IDS, SKIM_ACTION, act, make, takeoff_rule  # pytest puts tests/ on sys.path
from skimmer import _core

INFO_KEYS = {
    "t",
    "x",
    "xdot",
    "y",
    "ydot",
    "attached",
    "q",
    "p",
    "wing_work",
    "wing_energy",
    "effort",
    "breaks",
    "reattaches",
    "last_break_time",
    "last_reattach_time",
    "airborne_time",
    "success",
    "budget_exceeded",
    "beat",
    "rhs_evals",
    "events",
    "steps",
    "failure",
}
STATE_KEYS = {"t", "x", "xdot", "y", "ydot", "attached"}


def same_step(a: tuple[Any, ...], b: tuple[Any, ...]) -> bool:
    """Bit-identical step/reset results: obs bytes, and == on everything else (infos too)."""
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if isinstance(x, np.ndarray):
            if not (isinstance(y, np.ndarray) and x.dtype == y.dtype and x.tobytes() == y.tobytes()):
                return False
        elif x != y or type(x) is not type(y):
            return False
    return True


def rollout(env: Any, seed: int, actions: list[NDArray[np.float32]]) -> list[tuple[Any, ...]]:
    out: list[tuple[Any, ...]] = [env.reset(seed=seed)]
    for a in actions:
        r = env.step(a)
        out.append(r)
        if r[2] or r[3]:
            break
    return out


# ---------------------------------------------------------------------------------------------
# actions


BAD_ACTIONS = [
    pytest.param(np.zeros(3, np.float32), id="shape3"),
    pytest.param(np.zeros((2, 2), np.float32), id="shape2x2"),
    pytest.param(np.zeros((2, 1), np.float32), id="shape2x1"),
    pytest.param(np.float32(0.0), id="scalar"),
    pytest.param(np.array(["a", "b"]), id="str-array"),
    pytest.param("ab", id="str"),
    pytest.param(np.array([0.1, 0.2], dtype=object), id="object-dtype"),
    pytest.param(None, id="None"),
    pytest.param(act(0.0, math.nan), id="nan"),
    pytest.param(act(math.inf, 0.0), id="+inf"),
    pytest.param(act(0.0, -math.inf), id="-inf"),
    pytest.param(np.array([np.nan, np.nan]), id="nan-f64"),
]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("bad", BAD_ACTIONS)
def test_bad_action_raises_and_changes_nothing(env_id: str, bad: Any) -> None:
    rng = np.random.default_rng(7)
    actions = [rng.uniform(-1, 1, 2).astype(np.float32) for _ in range(6)]
    ref = make(env_id)
    env = make(env_id)
    assert same_step(ref.reset(seed=11), env.reset(seed=11))
    for k, a in enumerate(actions):
        if k in (0, 3):
            with pytest.raises(ValueError):
                env.step(bad)
            state = env.unwrapped._core.state()
            assert state == ref.unwrapped._core.state()
        r_ref, r_env = ref.step(a), env.step(a)
        assert same_step(r_ref, r_env), k
        if r_ref[2] or r_ref[3]:
            break


@pytest.mark.parametrize("env_id", IDS)
def test_huge_finite_actions_are_clipped(env_id: str) -> None:
    for huge, unit in ((1e9, 1.0), (-1e9, -1.0)):
        a, b = make(env_id), make(env_id)
        a.reset(seed=5)
        b.reset(seed=5)
        for _ in range(5):
            ra = a.step(np.array([huge, huge], np.float64))
            rb = b.step(act(unit, unit))
            assert same_step(ra, rb)
            if ra[2] or ra[3]:
                break
        core = a.unwrapped._core
        assert core.action_to_qp(np.array([huge, huge])) == core.action_to_qp(act(unit, unit))
        assert core.action_to_qp([huge, -huge]) == core.action_to_qp([unit, -unit])


def test_action_mapping_and_force_cap() -> None:
    core = make("skimmer/Takeoff-v1").unwrapped._core
    assert core.action_to_qp([-1.0, -1.0]) == (0.0, 0.0)
    assert core.action_to_qp([1.0, -1.0]) == (4.0, 0.0)
    q, p = core.action_to_qp([1.0, 1.0])  # 4·√2 > force_max = 4: q lowered
    assert p == 1.0 and q == pytest.approx(4.0 / math.sqrt(2.0))
    assert make("skimmer/Skim-v1").unwrapped._core.action_to_qp(SKIM_ACTION) == (2.5, 2.0)
    with pytest.raises(ValueError):
        core.action_to_qp([math.nan, 0.0])


@pytest.mark.parametrize("env_id", IDS)
def test_step_before_reset_raises(env_id: str) -> None:
    with pytest.raises(RuntimeError, match="reset"):
        make(env_id).unwrapped.step(act(0.0, 0.0))
    with pytest.raises(gymnasium.error.ResetNeeded):
        make(env_id).step(act(0.0, 0.0))
    raw = _core.Env("takeoff" if "Takeoff" in env_id else "skim")
    with pytest.raises(RuntimeError, match="reset"):
        raw.step([0.0, 0.0])


def test_step_after_episode_end_raises() -> None:
    env = make("skimmer/Takeoff-v1", horizon=3)
    env.reset(seed=0)
    for _ in range(3):
        _, _, term, trunc, _ = env.step(act(-1.0, -1.0))
    assert trunc and not term
    with pytest.raises(RuntimeError, match="ended"):
        env.step(act(-1.0, -1.0))
    with pytest.raises(RuntimeError):  # still refused
        env.step(act(-1.0, -1.0))
    env.reset(seed=0)  # a reset makes it usable again
    env.step(act(-1.0, -1.0))


# ---------------------------------------------------------------------------------------------
# seeding, reset options, observations, infos


@pytest.mark.parametrize("env_id", IDS)
def test_reset_seed_is_bit_reproducible(env_id: str) -> None:
    rng = np.random.default_rng(2024)
    actions = [rng.uniform(-1, 1, 2).astype(np.float32) for _ in range(50)]
    env = make(env_id)
    first = rollout(env, 123, actions)
    second = rollout(env, 123, actions)  # same env, reseeded
    third = rollout(make(env_id), 123, actions)  # fresh env
    assert len(first) == len(second) == len(third)
    assert len(first) > 10
    for k, (a, b, c) in enumerate(zip(first, second, third)):
        assert same_step(a, b), k
        assert same_step(a, c), k
    # another seed starts elsewhere (both tasks draw the start height)
    other = make(env_id).reset(seed=124)
    assert other[1]["y"] != first[0][1]["y"]
    # no seed after a seeded reset continues the env's own stream reproducibly
    e1, e2 = make(env_id), make(env_id)
    e1.reset(seed=9)
    e2.reset(seed=9)
    assert same_step(e1.reset(), e2.reset())


@pytest.mark.parametrize("env_id", IDS)
def test_reset_options_fix_the_start(env_id: str) -> None:
    env = make(env_id)
    c = env.unwrapped.constants
    H, ys, cmin = c["H"], c["ydot_scale"], c["c_min"]
    opts = {"y": -0.5 * H, "ydot": 0.1 * ys, "xdot": 0.2 * cmin}
    obs, info = env.reset(seed=3, options=opts)
    assert set(info) >= STATE_KEYS
    state = env.unwrapped._core.state()
    for k, v in opts.items():
        assert info[k] == v and state[k] == v
    assert info["t"] == 0.0 and info["x"] == 0.0 and info["attached"] is True
    expected = np.array([-0.5 * H / H, 0.1 * ys / ys, 0.2 * cmin / cmin, 1.0]).astype(np.float32)
    np.testing.assert_array_equal(obs, expected)
    obs, info = env.reset(seed=3, options={"x": 1e-3})
    assert info["x"] == 1e-3
    # a partial option set fixes only that variable; the rest is drawn from the seed as usual
    _, free = env.reset(seed=4)
    _, fixed = env.reset(seed=4, options={"xdot": 0.05})
    assert fixed["xdot"] == 0.05 and fixed["y"] == free["y"] and fixed["ydot"] == free["ydot"]
    env.step(act(0.0, 0.0))


@pytest.mark.parametrize(
    "options",
    [{"z": 1.0}, {"Y": 0.0}, {"seed": 1}, {"y": math.nan}, {"ydot": math.inf}, {"y": 1.0}],
)
def test_bad_reset_options_raise(options: dict[str, Any]) -> None:
    env = make("skimmer/Takeoff-v1")
    with pytest.raises(ValueError) as ei:
        env.reset(seed=0, options=options)
    assert next(iter(options)) in str(ei.value) or "start y" in str(ei.value)


@pytest.mark.parametrize("seed", range(8))
def test_takeoff_feedback_rule_succeeds(seed: int) -> None:
    env = make("skimmer/Takeoff-v1")
    space = env.observation_space
    obs, info = env.reset(seed=seed)
    assert obs.dtype == np.float32 and obs.shape == (4,) and obs in space
    assert info["attached"] is True
    total = 0.0
    for k in range(200):
        obs, reward, term, trunc, info = env.step(takeoff_rule(obs))
        total += reward
        assert isinstance(obs, np.ndarray) and obs.dtype == np.float32 and obs in space
        assert isinstance(reward, float) and isinstance(term, bool) and isinstance(trunc, bool)
        assert set(info) >= INFO_KEYS
        assert info["beat"] == k + 1
        assert info["t"] == pytest.approx((k + 1) / 116.0, rel=1e-12)
        assert obs[3] == (1.0 if info["attached"] else 0.0)
        if term or trunc:
            break
    assert term and not trunc, (k, info)
    assert info["success"] is True and info["budget_exceeded"] is False
    assert info["attached"] is False and info["last_break_time"] > 0
    assert info["airborne_time"] >= 20 / 116.0 - 1e-9
    assert k < 200


def test_skim_constant_gait_truncates_with_success() -> None:
    env = make("skimmer/Skim-v1")
    space = env.observation_space
    obs, info = env.reset(seed=0)
    for k in range(200):
        obs, reward, term, trunc, info = env.step(SKIM_ACTION)
        assert obs.dtype == np.float32 and obs in space
        assert (info["q"], info["p"]) == (2.5, 2.0)
        assert info["breaks"] == 0 and info["attached"] is True
        if term or trunc:
            break
    assert k == 199 and trunc and not term
    assert info["success"] is True and info["budget_exceeded"] is False
    assert info["x"] > 0.3
    assert info["last_break_time"] == -1.0 and info["last_reattach_time"] == -1.0  # none yet
    assert {type(info[key]) for key in ("t", "x", "xdot", "y", "ydot", "q", "p", "effort")} == {float}
    assert isinstance(info["breaks"], int) and isinstance(info["beat"], int)


def test_skim_break_terminates_with_penalty() -> None:
    env = make("skimmer/Skim-v1", q_max=8.0, force_max=9.0)
    env.reset(seed=0)
    for _ in range(20):
        _, reward, term, trunc, info = env.step(act(1.0, -1.0))  # q = 8 > q_static
        if term or trunc:
            break
    assert term and not trunc
    assert info["breaks"] >= 1 and info["success"] is False
    assert reward < -40.0  # break_penalty = 50


@pytest.mark.parametrize("env_id", IDS)
def test_single_and_batch_infos_share_one_table(env_id: str) -> None:
    """One table of info fields in the core: the single env (reset and step) and the batch
    emit the same keys with the same types, and env 0 of a batch seeded s equals an env seeded s."""
    env = make(env_id)
    vec = skimmer.make_vec(env_id, 2, seed=5, threads=1)
    _, r_info = env.reset(seed=5)
    _, v_info = vec.reset()
    a = np.array([0.3, -0.2], dtype=np.float32)
    s_step = env.step(a)[4]
    v_step = vec.step(np.stack([a, a]))[4]
    assert set(r_info) == set(s_step) == INFO_KEYS
    for single, batch in ((r_info, v_info), (s_step, v_step)):
        assert {k for k in batch if not k.startswith("_")} == INFO_KEYS
        for k in INFO_KEYS:
            kind = {np.dtype(np.float64): float, np.dtype(np.int64): int, np.dtype(np.bool_): bool}[batch[k].dtype]
            assert type(single[k]) is kind, k
            assert single[k] == batch[k][0], k
