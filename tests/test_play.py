"""render_mode="human" (skimmer.render.window) and python -m skimmer.tools.play, headless (SDL's dummy video driver)."""

from __future__ import annotations

import copy
import os
import pickle
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.error import DependencyNotInstalled

import skimmer
from skimmer.controllers import resonance_pumping
from skimmer.tools import play

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
pygame = pytest.importorskip("pygame")  # importing it opens nothing: the display starts with the first window

ROOT = Path(__file__).resolve().parents[1]
IDS = ["skimmer/Takeoff-v1", "skimmer/Skim-v1"]


@pytest.fixture(autouse=True)
def dummy_display(monkeypatch: pytest.MonkeyPatch) -> Any:
    """Headless: SDL's dummy video driver, set before each test opens (initialises) a display."""
    pygame.display.quit()
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    yield
    pygame.display.quit()  # whatever a test left open


def fast(env: Any, fps: float = 1000.0) -> Any:
    """``env`` with its window's frame rate set on this instance only."""
    env.unwrapped.metadata = {**env.unwrapped.metadata, "render_fps": fps}
    return env


@pytest.mark.parametrize("env_id", IDS)
def test_human_mode_shows_the_rgb_array_frames(env_id: str) -> None:
    human = fast(gymnasium.make(env_id, render_mode="human"))
    rgb = gymnasium.make(env_id, render_mode="rgb_array")
    assert human.unwrapped.metadata["render_modes"] == ["human", "rgb_array"]
    window = human.unwrapped.window
    assert window is not None and not window.is_open  # opens on the first frame
    obs, _ = human.reset(seed=3)
    rgb.reset(seed=3)
    assert window.is_open and pygame.display.get_surface().get_size() == (480, 320)
    assert pygame.display.get_driver() == "dummy"
    shown = [window.screen_pixels()]
    frames = [rgb.render()]
    for _ in range(4):
        a = resonance_pumping(obs)
        obs, *_ = human.step(a)
        rgb.step(a)
        shown.append(window.screen_pixels())
        frames.append(rgb.render())
    for s, f in zip(shown, frames):  # step and reset show the frame themselves, pixel for pixel
        assert isinstance(s, np.ndarray) and s.dtype == np.uint8 and s.shape == (320, 480, 3)
        assert np.array_equal(s, f)
    assert len({f.tobytes() for f in frames}) > 1
    assert human.render() is None  # human mode returns nothing
    assert np.array_equal(window.screen_pixels(), frames[-1])
    human.close()
    assert not window.is_open and not pygame.display.get_init()
    human.close()  # again: nothing
    rgb.close()


def test_frames_come_at_render_fps() -> None:
    env = gymnasium.make("skimmer/Takeoff-v1", render_mode="human")
    assert env.unwrapped.metadata["render_fps"] == 30
    fast(env, 50.0)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(10):
        env.step(np.zeros(2, dtype=np.float32))
    dt = time.perf_counter() - t0
    env.close()
    assert dt >= 0.8 * 10 / 50  # pygame's Clock.tick(fps) waits between frames
    assert skimmer.SkimmerEnv.metadata["render_fps"] == 30  # the class metadata is untouched


def test_env_usable_after_close_and_copies_get_their_own_window() -> None:
    env = fast(gymnasium.make("skimmer/Skim-v1", render_mode="human"))
    env.reset(seed=1)
    base = env.unwrapped
    twin = copy.deepcopy(base)
    assert twin.window is not base.window and not twin.window.is_open and base.window.is_open
    again = pickle.loads(pickle.dumps(base))
    assert again.render_mode == "human" and not again.window.is_open
    env.close()
    env.step(np.zeros(2, dtype=np.float32))  # the next frame opens a new window
    assert base.window.is_open
    env.close()
    assert gymnasium.make("skimmer/Skim-v1").unwrapped.window is None  # no window without human mode


def test_closing_the_window_by_hand_stops_showing() -> None:
    env = fast(gymnasium.make("skimmer/Takeoff-v1", render_mode="human"))
    env.reset(seed=0)
    window = env.unwrapped.window
    pygame.event.post(pygame.event.Event(pygame.QUIT))
    env.step(np.zeros(2, dtype=np.float32))
    assert window.quit_requested and not window.is_open
    env.step(np.zeros(2, dtype=np.float32))  # later frames are dropped, the env goes on
    assert not window.is_open
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_checkers_pass_in_human_mode(env_id: str) -> None:
    """gymnasium's checker renders every declared mode (also from a rgb_array or plain env)."""
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(gymnasium.make(env_id, render_mode="human").unwrapped)
        check_env(gymnasium.make(env_id, render_mode="rgb_array").unwrapped)
    assert [f"{w.category.__name__}: {w.message}" for w in caught] == []


def test_missing_pygame_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    env = gymnasium.make("skimmer/Takeoff-v1", render_mode="human")  # making it needs no pygame
    monkeypatch.setitem(sys.modules, "pygame", None)  # import pygame -> ImportError
    with pytest.raises(DependencyNotInstalled, match=r"skimmer-gym\[human\]"):
        env.reset(seed=0)
    env.close()


def test_keyboard_policy_moves_q_and_p() -> None:
    kb = play.load("keyboard", "skimmer/Takeoff-v1")
    assert isinstance(kb, play.KeyboardPolicy)
    am = skimmer.action_map("skimmer/Takeoff-v1")
    obs = np.zeros(4, dtype=np.float32)

    def qp() -> tuple[float, float]:
        q, p = am.to_qp(kb(obs)[None, :].astype(np.float64))
        return float(np.asarray(q).ravel()[0]), float(np.asarray(p).ravel()[0])

    assert qp() == pytest.approx((0.0, 0.0), abs=1e-5)  # starts at the minimum: no flapping
    key = lambda k: pygame.event.Event(pygame.KEYDOWN, key=k)  # noqa: E731
    kb.handle([key(pygame.K_UP)] * 3 + [key(pygame.K_RIGHT)] * 2 + [pygame.event.Event(pygame.KEYUP, key=pygame.K_UP)])
    assert qp() == pytest.approx((0.75, 0.2), abs=1e-5)  # q range [0, 4] / 16, p range [0, 1] / 10
    kb.handle([key(pygame.K_DOWN)] * 10 + [key(pygame.K_LEFT)])
    assert qp() == pytest.approx((0.0, 0.1), abs=1e-5)  # clipped at q_min
    kb.handle([key(pygame.K_UP)] * 40)
    assert kb.q == 4.0
    assert kb(np.zeros((3, 4), np.float32)).shape == (3, 2)


def test_play_a_controller_headless(capsys: pytest.CaptureFixture[str]) -> None:
    out = play.main(
        ["--env", "skimmer/Takeoff-v1", "--policy", "feedback", "--episodes", "2", "--seed", "5", "--fps", "1000"]
    )
    assert [s["seed"] for s in out] == [5, 6] and all(s["done"] and s["success"] for s in out)
    assert "episode 1 (seed 6)" in capsys.readouterr().out
    assert not pygame.display.get_init()  # closed at the end


def test_play_counts_the_episodes_breaks() -> None:
    """A take-off printed "breaks 0": the last wingbeat's counter, not the episode's."""
    out = play.play("skimmer/Takeoff-v1", "feedback", episodes=2, seed=5, fps=1000)
    for s in out:
        env = gymnasium.make("skimmer/Takeoff-v1")
        pol = skimmer.controllers.make("feedback", "skimmer/Takeoff-v1")
        obs, _ = env.reset(seed=s["seed"])
        breaks = 0
        for _ in range(s["wingbeats"]):
            obs, _, _, _, info = env.step(np.asarray(pol(obs[None, :]), dtype=np.float32).reshape(2))
            breaks += int(info["breaks"])
        assert s["success"] and s["breaks"] == breaks >= 1


def test_play_max_steps_and_keyboard() -> None:
    out = play.play("skimmer/Skim-v1", "keyboard", episodes=3, fps=1000, max_steps=5)
    assert len(out) == 1 and out[0]["wingbeats"] == 5 and not out[0]["done"]


def test_play_the_committed_policy() -> None:
    pytest.importorskip("stable_baselines3")
    model = ROOT / "results" / "takeoff_ppo" / "best_model.zip"
    out = play.main(["--env", "skimmer/Takeoff-v1", "--policy", str(model), "--fps", "1000", "--max-steps", "200"])
    assert out[0]["done"] and out[0]["success"]


def test_module_runs(tmp_path: Path) -> None:
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy"}
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "skimmer.tools.play",
            "--env",
            "skimmer/Skim-v1",
            "--policy",
            "feedback",
            "--max-steps",
            "3",
            "--fps",
            "100",
        ],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "episode 0 (seed 0): 3 wingbeats" in r.stdout and "(stopped)" in r.stdout


def test_load_without_the_train_package(monkeypatch: pytest.MonkeyPatch) -> None:
    """An installed skimmer (no repository): the keyboard, controllers, a constant action spelled
    out and saved models all load; the *best* constant (the benchmark's grid search) is refused."""
    monkeypatch.setitem(sys.modules, "train", None)
    monkeypatch.setitem(sys.modules, "train.evaluate", None)
    c = play.load("damped_skim", "skimmer/Skim-v1")
    assert getattr(c, "name", "") == "damped_skim"
    assert isinstance(play.load("keyboard", "skimmer/Skim-v1"), play.KeyboardPolicy)
    model = play.load(str(ROOT / "results" / "skim_ppo" / "best_model.zip"), "skimmer/Skim-v1")
    assert "PPO" in getattr(model, "description", "")
    const = play.load("constant:2.5,2", "skimmer/Skim-v1")
    np.testing.assert_allclose(const(np.zeros((3, 4), np.float32)), np.tile([0.25, 1.0], (3, 1)))
    with pytest.raises(ValueError, match="constant:q,p"):
        play.load("constant", "skimmer/Skim-v1")
    with pytest.raises(ValueError, match="constant:q,p"):
        play.load("constant:2.5", "skimmer/Skim-v1")
