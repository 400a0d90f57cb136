"""SB3 PPO's env-steps/s on the native batch (a script, not a test): what the pool's spinning
workers cost a trainer whose policy, not the env, takes most of a step.

Run: ``.venv/bin/python benches/sb3_ppo_fps.py`` (alternate it with another build's to compare).
Takeoff-v1, 32 envs on 2 threads, torch on its default threads, PPO with 128-step rollouts and 4
epochs: a warm-up of 4096 steps, then 32 768 timed steps.
"""

from __future__ import annotations

import time

import torch
from stable_baselines3 import PPO

import skimmer


def main() -> None:
    vec = skimmer.make_vec("skimmer/Takeoff-v1", 32, seed=0, backend="sb3", threads=2)
    model = PPO("MlpPolicy", vec, n_steps=128, batch_size=1024, n_epochs=4, seed=0, verbose=0, device="cpu")
    model.learn(4096)
    steps = 32 * 128 * 8
    t0 = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    dt = time.perf_counter() - t0
    print(f"{steps / dt:.0f} env-steps/s (torch threads {torch.get_num_threads()})")


if __name__ == "__main__":
    main()
