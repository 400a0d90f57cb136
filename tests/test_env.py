"""gymnasium API of ``skimmer/Takeoff-v1`` and ``skimmer/Skim-v1`` (python/skimmer/env.py)."""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces
from numpy.typing import NDArray

import skimmer
from skimmer import _core
from skimmer.controllers import resonance_pumping

IDS = ["skimmer/Takeoff-v1", "skimmer/Skim-v1"]
ROOT = Path(__file__).resolve().parents[1]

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


def make(env_id: str, **kw: Any) -> Any:
    return gymnasium.make(env_id, **kw)


def act(a0: float, a1: float) -> NDArray[np.float32]:
    return np.array([a0, a1], dtype=np.float32)


takeoff_rule = resonance_pumping  # full lift while rising or airborne, none on the way down


SKIM_ACTION = act(2.5 / 4 * 2 - 1, 1.0)  # q = 2.5, p = 2 on Skim-v1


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
# registration, spaces, checkers


@pytest.mark.parametrize("env_id", IDS)
def test_make_and_spaces(env_id: str) -> None:
    env = make(env_id)
    assert env_id in gymnasium.registry
    assert isinstance(env.unwrapped, skimmer.SkimmerEnv)
    # one class for every task; the task, its id and its description come from the core's registry
    spec = {t["id"]: t for t in skimmer.tasks()}[env_id]
    assert env.unwrapped.task == spec["name"] == skimmer.task_of(env_id)
    assert env.unwrapped.__doc__ == spec["doc"] and "Action space" in spec["doc"] and "Episode end" in spec["doc"]
    assert env.action_space == spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
    obs_space = env.observation_space
    assert isinstance(obs_space, spaces.Box)
    assert obs_space.shape == (4,)
    assert obs_space.dtype == np.float32
    lim = np.float32(_core.OBS_LIMIT)
    np.testing.assert_array_equal(obs_space.low, np.array([-lim, -lim, -lim, 0.0], np.float32))
    np.testing.assert_array_equal(obs_space.high, np.array([lim, lim, lim, 1.0], np.float32))
    assert env.unwrapped.metadata["render_modes"] == ["human", "rgb_array"]
    env.close()


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
@pytest.mark.parametrize("env_id", IDS)
def test_checkers_pass_without_warnings(env_id: str, render_mode: str | None) -> None:
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(make(env_id, render_mode=render_mode).unwrapped)
        sb3_check_env(make(env_id, render_mode=render_mode).unwrapped)
    assert [f"{w.category.__name__}: {w.message}" for w in caught] == []


def test_module_attributes() -> None:
    assert isinstance(skimmer.__version__, str) and skimmer.__version__ == _core.__version__
    assert isinstance(_core.OBS_LIMIT, float) and _core.OBS_LIMIT == 100.0
    assert 'task = "takeoff"' in _core.builtin_config("takeoff")
    assert 'task = "skim"' in _core.builtin_config("skim")
    with pytest.raises(ValueError, match="nope"):
        _core.builtin_config("nope")


# ---------------------------------------------------------------------------------------------
# config keyword overrides


def test_kwargs_overrides_reach_config() -> None:
    env = make("skimmer/Takeoff-v1", n_legs=2, q_max=5.0, rtol=1e-8, **{"takeoff.horizon": 50})
    cfg = env.unwrapped.config
    assert cfg["task"] == "takeoff"
    assert cfg["physics"]["n_legs"] == 2
    assert cfg["action"]["q_max"] == 5.0
    assert cfg["solver"]["rtol"] == 1e-8
    assert cfg["takeoff"]["horizon"] == 50
    # untouched keys keep the built-in values
    assert cfg["physics"]["frequency"] == 116.0
    assert cfg["action"]["force_max"] == 4.0
    assert cfg["takeoff"]["success_beats"] == 20
    # ... and the overrides act: two legs lower the static threshold, q_max rescales q,
    # the horizon truncates after 50 wingbeats.
    assert env.unwrapped.constants["q_static"] == pytest.approx(3.39, abs=5e-3)
    env.reset(seed=0)
    _, _, _, _, info = env.step(act(0.0, -1.0))
    assert info["q"] == pytest.approx(2.5) and info["p"] == 0.0
    n = 1
    while True:
        _, _, term, trunc, info = env.step(act(-1.0, -1.0))  # q = 0: stays on the water
        n += 1
        if term or trunc:
            break
    assert (n, term, trunc, info["success"], info["beat"]) == (50, False, True, False, 50)


def test_kwargs_overrides_skim_and_numpy_values() -> None:
    env = make("skimmer/Skim-v1", **{"skim.horizon": 7, "physics.n_legs": np.int64(2)}, p_max=np.float64(1.5))
    cfg = env.unwrapped.config
    assert (cfg["skim"]["horizon"], cfg["physics"]["n_legs"], cfg["action"]["p_max"]) == (7, 2, 1.5)
    assert "takeoff" not in cfg
    obs, _ = env.reset(seed=1)
    for k in range(7):
        obs, _, term, trunc, info = env.step(act(-0.5, 0.0))
        assert term is False and trunc is (k == 6)
    assert info["success"] is True and info["p"] == pytest.approx(0.75)


@pytest.mark.parametrize(
    ("kwargs", "key", "exc"),
    [
        ({"foo": 1}, "foo", ValueError),
        ({"takeoff.foo": 1}, "foo", ValueError),
        ({"n_legs": 3}, "n_legs", ValueError),
        ({"r": 2.0}, "`r`", ValueError),
        ({"frequency": 0}, "frequency", ValueError),
        ({"mass": -1}, "mass", ValueError),
        ({"n_legs": "four"}, "n_legs", (ValueError, TypeError)),
        ({"n_legs": None}, "n_legs", (ValueError, TypeError)),
        ({"n_legs": object()}, "n_legs", (ValueError, TypeError)),
        ({"horizon": 1.5}, "horizon", (ValueError, TypeError)),
        ({"horizon": 0}, "horizon", ValueError),
        ({"rtol": 0.5}, "rtol", ValueError),
        ({"q_max": -1.0}, "q_max", ValueError),
        ({"start_y": [1.0, 0.0]}, "start_y", ValueError),
        ({"meniscus": "curvy"}, "meniscus", (ValueError, TypeError)),
    ],
)
def test_bad_kwargs_name_the_key(kwargs: dict[str, Any], key: str, exc: Any) -> None:
    with pytest.raises(exc) as ei:
        make("skimmer/Takeoff-v1", **kwargs)
    assert key in str(ei.value)


def test_config_path_and_task_mismatch(tmp_path: Path) -> None:
    env = make("skimmer/Skim-v1", config_path=str(ROOT / "envs" / "skim.toml"), horizon=3)
    assert env.unwrapped.config["skim"]["horizon"] == 3
    with pytest.raises(ValueError, match="task"):
        make("skimmer/Takeoff-v1", config_path=str(ROOT / "envs" / "skim.toml"))
    with pytest.raises(ValueError, match="nonexistent"):
        make("skimmer/Takeoff-v1", config_path=str(tmp_path / "nonexistent.toml"))
    with pytest.raises(ValueError, match="render_mode"):
        skimmer.SkimmerEnv("takeoff", render_mode="ansi")  # "human" is a render mode now (tests/test_play.py)


def test_batch_config_path_must_match_task() -> None:
    """The native batch checks the file's task as the single env does."""
    from skimmer.vector import SkimmerVectorEnv

    skim = str(ROOT / "envs" / "skim.toml")
    v = SkimmerVectorEnv(2, "skim", config_path=skim)
    assert v.config["task"] == "skim"
    v.close()
    with pytest.raises(ValueError, match="task"):
        SkimmerVectorEnv(2, "takeoff", config_path=skim)


def test_integrator_budget_truncates(tmp_path: Path) -> None:
    """A config file may set the solver budget; running out truncates the episode."""
    text = (ROOT / "envs" / "skim.toml").read_text().replace("rtol = 1e-6", "rtol = 1e-6\nmax_steps_per_beat = 3", 1)
    path = tmp_path / "skim_budget.toml"
    path.write_text(text)
    env = make("skimmer/Skim-v1", config_path=str(path))
    assert env.unwrapped.config["solver"]["max_steps_per_beat"] == 3
    env.reset(seed=0)
    _, _, term, trunc, info = env.step(SKIM_ACTION)
    assert (term, trunc, info["budget_exceeded"], info["success"]) == (False, True, True, False)
    assert info["failure"] == 1  # the step budget; 0 on a wingbeat that was integrated
    with pytest.raises(RuntimeError):
        env.step(SKIM_ACTION)
    env = make("skimmer/Skim-v1")
    env.reset(seed=0)
    assert env.step(SKIM_ACTION)[4]["failure"] == 0


def test_solver_keys_shown_in_config_can_be_overridden() -> None:
    env = make(
        "skimmer/Takeoff-v1",
        max_steps_per_beat=1000,
        **{"solver.capture_speed": 2e-4, "max_events_per_beat": 100},
    )
    solver = env.unwrapped.config["solver"]
    assert (solver["max_steps_per_beat"], solver["capture_speed"], solver["max_events_per_beat"]) == (
        1000,
        2e-4,
        100,
    )


def test_numpy_bool_override() -> None:
    env = make("skimmer/Takeoff-v1", wetted=np.True_)
    assert env.unwrapped.config["physics"]["wetted"] is True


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


# ---------------------------------------------------------------------------------------------
# rendering


@pytest.mark.parametrize("env_id", IDS)
def test_render(env_id: str) -> None:
    plain = make(env_id)
    plain.reset(seed=0)
    assert plain.render() is None  # no render_mode
    env = make(env_id, render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    frames = [env.render()]
    for _ in range(5):
        obs, *_ = env.step(takeoff_rule(obs))
        frames.append(env.render())
    for f in frames:
        assert isinstance(f, np.ndarray) and f.shape == (320, 480, 3) and f.dtype == np.uint8
    assert len({f.tobytes() for f in frames}) > 1  # the picture follows the state


def test_render_collection_wrapper() -> None:
    from gymnasium.wrappers import RenderCollection

    env = RenderCollection(make("skimmer/Skim-v1", render_mode="rgb_array"))
    env.reset(seed=0)
    for _ in range(4):
        env.step(SKIM_ACTION)
    frames = env.render()
    assert isinstance(frames, list) and len(frames) == 5
    assert all(isinstance(f, np.ndarray) and f.shape == (320, 480, 3) and f.dtype == np.uint8 for f in frames)
    env.close()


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


@pytest.mark.filterwarnings("ignore:.*out of date:DeprecationWarning")
@pytest.mark.parametrize("env_id", [t["id"] for t in skimmer.tasks()])
def test_v0_ids_point_to_v1(env_id: str) -> None:
    # The v1 step sequence moved every trajectory: v0 is no longer built, and both entry
    # points say which id replaced it.
    assert env_id.endswith("-v1")
    old = env_id[:-1] + "0"
    with pytest.raises(gymnasium.error.DeprecatedEnv, match=env_id):
        gymnasium.make(old)
    with pytest.raises(ValueError, match=f"old version.*{env_id}"):
        skimmer.make_vec(old, 2)
    with pytest.raises(ValueError, match="unknown env_id"):
        skimmer.make_vec(env_id[:-3] + "Nope-v1", 2)


def test_v0_states_are_refused() -> None:
    env = gymnasium.make("skimmer/Takeoff-v1")
    env.reset(seed=0)
    state = bytearray(skimmer.get_state(env))
    state[:4] = b"SKS2"
    with pytest.raises(ValueError, match="v0 env"):
        skimmer.set_state(env, bytes(state))


# --- the spec: max_episode_steps is the horizon the env truncates at ------------------------------
def _episode_length(env: Any, seed: int = 0) -> tuple[int, bool, bool]:
    env.reset(seed=seed)
    n = 0
    while True:
        n += 1
        _, _, term, trunc, _ = env.step(np.array([-1.0, -1.0], dtype=np.float32))  # q = 0: never takes off
        if term or trunc:
            return n, bool(term), bool(trunc)


@pytest.mark.parametrize("env_id", [t["id"] for t in skimmer.tasks()])
def test_every_spec_gives_the_horizon_as_max_episode_steps(env_id: str) -> None:
    """``env.spec.max_episode_steps`` was None for every id; it is the env's horizon (from its
    TOML through the core's config), for the single env and the native vector env."""
    env = gymnasium.make(env_id)
    horizon = env.unwrapped.config[skimmer.task_of(env_id)]["horizon"]
    assert env.spec is not None and env.spec.max_episode_steps == horizon == 200
    vec = gymnasium.make_vec(env_id, 2, vectorization_mode="vector_entry_point")
    assert vec.spec is not None and vec.spec.max_episode_steps == horizon
    # the registry's is None on purpose: make() would add a TimeLimit at it (docs/tasks.md)
    assert gymnasium.spec(env_id).max_episode_steps is None
    assert gymnasium.spec(env_id).reward_threshold is None


@pytest.mark.parametrize("env_id", IDS)
def test_a_horizon_override_moves_max_episode_steps_and_adds_no_time_limit(env_id: str) -> None:
    """A longer ``horizon=`` is not cut short by a TimeLimit at the default, and the spec says
    where the episode ends."""
    env = gymnasium.make(env_id, horizon=230)
    assert env.spec is not None and env.spec.max_episode_steps == 230
    assert not isinstance(env, gymnasium.wrappers.TimeLimit)
    assert _episode_length(env) == (230, False, True)
    short = gymnasium.make(env_id, horizon=7)
    assert short.spec is not None and short.spec.max_episode_steps == 7
    assert _episode_length(short) == (7, False, True)
    # the spec recreates the same env: its TimeLimit and the env's horizon end the episode together
    again = gymnasium.make(short.spec)
    assert isinstance(again, gymnasium.wrappers.TimeLimit) and again.spec == short.spec
    assert _episode_length(again) == (7, False, True)
    vec = gymnasium.make_vec(env_id, 2, vectorization_mode="vector_entry_point", horizon=9)
    assert vec.spec is not None and vec.spec.max_episode_steps == 9
    again_vec = gymnasium.make_vec(vec.spec)  # gymnasium passes max_episode_steps=9 to the entry point
    assert again_vec.spec is not None and again_vec.spec.max_episode_steps == 9


def test_max_episode_steps_below_the_horizon_is_gymnasiums_time_limit() -> None:
    env = gymnasium.make("skimmer/Takeoff-v1", max_episode_steps=6)
    assert env.spec is not None and env.spec.max_episode_steps == 6
    assert _episode_length(env) == (6, False, True)


def test_a_vector_env_refuses_a_max_episode_steps_that_is_not_its_horizon() -> None:
    """gymnasium.make_vec passes ``max_episode_steps`` to the vector entry point; the native batch
    ends episodes at its horizon, so another value would be a spec that lies."""
    with pytest.raises(ValueError, match=r"max_episode_steps=50 is not the env's horizon \(200 .*horizon=50"):
        gymnasium.make_vec("skimmer/Skim-v1", 2, vectorization_mode="vector_entry_point", max_episode_steps=50)
    vec = gymnasium.make_vec("skimmer/Skim-v1", 2, vectorization_mode="vector_entry_point", max_episode_steps=200)
    assert vec.spec is not None and vec.spec.max_episode_steps == 200


def test_a_spec_whose_max_episode_steps_is_not_the_horizon_is_refused() -> None:
    env = skimmer.SkimmerEnv("takeoff")
    spec = gymnasium.spec("skimmer/Takeoff-v1")
    import dataclasses

    with pytest.raises(ValueError, match=r"max_episode_steps=500 is not the env's horizon \(200"):
        env.spec = dataclasses.replace(spec, max_episode_steps=500)
    assert env.spec is None
    env.spec = dataclasses.replace(spec, max_episode_steps=200)
    assert env.spec is not None and env.spec.max_episode_steps == 200
