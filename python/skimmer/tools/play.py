"""Watch a policy fly an env live, or fly it yourself with the keyboard.

    python -m skimmer.tools.play --env skimmer/Takeoff-v1 --policy results/takeoff_ppo/best_model.zip
    python -m skimmer.tools.play --env skimmer/Skim-v1 --policy feedback --episodes 3 --fps 60
    python -m skimmer.tools.play --env skimmer/Takeoff-v1 --policy keyboard

The env runs with ``render_mode="human"`` (a pygame window, ``pip install "skimmer-gym[human]"``):
one frame per wingbeat at ``--fps`` (default the env's ``metadata["render_fps"]``, 30; the beetle
beats 116 times a second, so 30 fps is about 4x slow motion; a high ``--fps`` runs as fast as it goes).

``--policy`` is ``keyboard`` or what :func:`skimmer.policy.load` takes: a controller name
(:mod:`skimmer.controllers`; ``constant:q,p`` for a constant action), a saved SB3 or sbx-rl model
(``.zip``, with its VecNormalize statistics) or an RLlib checkpoint folder. **Keyboard**: Up / Down raise / lower the
lift amplitude q by 1/16 of its range, Right / Left the thrust-to-lift ratio p by 1/10 of its
range (both start at their minimum: no flapping); the gauges in the frame show the applied
(q, p). Esc or closing the window quits.

Episode k is reset with ``seed + k`` (``--seed``, default 0), ``--episodes`` of them (default 1);
``--max-steps N`` stops after N wingbeats in all (for a quick look, or a headless test with
``SDL_VIDEODRIVER=dummy``). One line per episode: wingbeats, return, success, the episode's meniscus breaks.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Mapping
from typing import Any, Callable, Optional

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from .. import controllers
from ..cli import add_env_kwargs, call
from ..env import SkimmerEnv
from ..policy import load as load_policy
from ..registry import tasks
from ..render.window import import_pygame

__all__ = ["KeyboardPolicy", "load", "play", "main"]

Policy = Callable[[NDArray[np.float32]], Any]


class KeyboardPolicy:
    """(q, p) set with the arrow keys (see the module doc), mapped to an action by the env's
    action map. ``handle(events)`` takes pygame key events; the policy then returns the action of
    the current (q, p) for any observation (one or a batch)."""

    name = "keyboard"
    description = "q: Up / Down, p: Right / Left"

    def __init__(self, action_map: controllers.ActionMap, limits: Mapping[str, Any]) -> None:
        self.action_map = action_map
        self.q_min, self.q_max = float(limits["q_min"]), float(limits["q_max"])
        self.p_min, self.p_max = float(limits["p_min"]), float(limits["p_max"])
        self.dq, self.dp = (self.q_max - self.q_min) / 16, (self.p_max - self.p_min) / 10
        self.q, self.p = self.q_min, self.p_min

    def handle(self, events: Iterable[Any]) -> None:
        pg = import_pygame()
        steps = {
            pg.K_UP: (self.dq, 0.0),
            pg.K_DOWN: (-self.dq, 0.0),
            pg.K_RIGHT: (0.0, self.dp),
            pg.K_LEFT: (0.0, -self.dp),
        }
        for ev in events:
            if ev.type == pg.KEYDOWN and ev.key in steps:
                dq, dp = steps[ev.key]
                self.q = float(np.clip(self.q + dq, self.q_min, self.q_max))
                self.p = float(np.clip(self.p + dp, self.p_min, self.p_max))

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        a = self.action_map.to_action(np.asarray(self.q, dtype=np.float64), np.asarray(self.p, dtype=np.float64))
        action = np.asarray(a, dtype=np.float32).reshape(2)
        o = np.asarray(obs)
        return action if o.ndim == 1 else np.tile(action, (o.shape[0], 1))


def load(policy: str, env_id: str, seed: int = 0, env_kwargs: Optional[dict[str, Any]] = None) -> Policy:
    """The policy ``policy`` for ``env_id``: ``keyboard``, or what :func:`skimmer.policy.load` takes."""
    kw = dict(env_kwargs or {})
    if policy == "keyboard":
        env = gym.make(env_id, **kw)
        try:
            base = env.unwrapped
            assert isinstance(base, SkimmerEnv)
            return KeyboardPolicy(base.action_map, base.config["action"])
        finally:
            env.close()
    loaded: Policy = load_policy(policy, env_id, seed=seed, env_kwargs=kw)
    return loaded


def play(
    env_id: str,
    policy: str = "feedback",
    *,
    episodes: int = 1,
    seed: int = 0,
    fps: Optional[float] = None,
    max_steps: Optional[int] = None,
    env_kwargs: Optional[dict[str, Any]] = None,
    log: Callable[[str], None] = print,
) -> list[dict[str, Any]]:
    """Runs ``episodes`` episodes of ``policy`` in a ``human``-mode env (see the module doc);
    one summary dict per episode played (``seed``, ``wingbeats``, ``return``, ``success``,
    ``breaks`` (the episode's meniscus breaks), ``done``: whether it ended by itself rather than by ``max_steps`` or a quit)."""
    kw = dict(env_kwargs or {})
    pol = load(policy, env_id, seed=seed, env_kwargs=kw)
    env = gym.make(env_id, render_mode="human", **kw)
    base = env.unwrapped
    assert isinstance(base, SkimmerEnv) and base.window is not None
    window = base.window
    if fps is not None:
        if not fps > 0:
            raise ValueError(f"fps must be positive, got {fps}")
        base.metadata = {**base.metadata, "render_fps": fps}  # this env only
    keyboard = pol if isinstance(pol, KeyboardPolicy) else None
    summaries: list[dict[str, Any]] = []
    total = 0
    try:
        for k in range(episodes):
            if window.quit_requested or (max_steps is not None and total >= max_steps):
                break
            obs, info = env.reset(seed=seed + k)
            ret, beats, breaks, done = 0.0, 0, 0, False
            while not window.quit_requested and (max_steps is None or total < max_steps):
                if keyboard is not None:
                    keyboard.handle(window.pop_events())
                action = np.asarray(pol(obs[None, :]), dtype=np.float32).reshape(2)
                obs, reward, terminated, truncated, info = env.step(action)
                ret += float(reward)
                beats += 1
                breaks += int(info["breaks"])  # info["breaks"] counts this wingbeat's only
                total += 1
                window.set_caption(
                    f"{env_id}  episode {k + 1}/{episodes}  beat {beats}  "
                    f"q = {info['q']:.2f}  p = {info['p']:.2f}  return {ret:.2f}"
                )
                if terminated or truncated:
                    done = True
                    break
            s = {
                "seed": seed + k,
                "wingbeats": beats,
                "return": ret,
                "success": bool(info["success"]),
                "breaks": breaks,
                "done": done,
            }
            summaries.append(s)
            log(
                f"episode {k} (seed {s['seed']}): {beats} wingbeats, return {ret:.2f}, success {s['success']}, "
                f"breaks {s['breaks']}" + ("" if done else " (stopped)")
            )
    finally:
        env.close()
    return summaries


def main(argv: Optional[list[str]] = None) -> list[dict[str, Any]]:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--env", default="skimmer/Takeoff-v1", choices=[t["id"] for t in tasks()])
    ap.add_argument(
        "--policy", default="feedback", help=f"keyboard, a controller ({', '.join(controllers.NAMES)}) or a model path"
    )
    ap.add_argument("--episodes", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0, help="episode k is reset with seed + k")
    ap.add_argument(
        "--fps",
        type=float,
        default=None,
        help=f"frames (wingbeats) per second (default {SkimmerEnv.metadata['render_fps']})",
    )
    ap.add_argument("--max-steps", type=int, default=None, help="stop after this many wingbeats in all")
    add_env_kwargs(ap)
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error("--episodes must be at least 1")
    if args.fps is not None and not args.fps > 0:
        ap.error("--fps must be positive")
    return call(play, args, env_id=args.env)


if __name__ == "__main__":
    main()
