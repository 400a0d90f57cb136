# The quick suite (python -m train.benchmark --quick): real training and real aggregation in a few
# minutes on 2 cores; 2 seeds, small budgets, the two default levels, a cheap planner.
name: quick
description: PPO and SAC on Takeoff-v1 and Skim-v1, 2 seeds, small budgets
levels: [skimmer/Takeoff-v1, skimmer/Skim-v1]
seeds: 2
budget:                  # the same for both algorithms, as in every suite
  takeoff: 8192
  skim: 8192
eval_episodes: 200
algorithms:
  ppo:
    algo: ppo
    config: train/configs/{task}_ppo.yml
    hyperparameters: {eval_freq: 4096, n_eval_episodes: 50}
  sac:
    algo: sac
    config: train/configs/{task}_sac.yml
    hyperparameters: {learning_starts: 1000, eval_freq: 4096, n_eval_episodes: 50}
references:
  names: [random, constant, feedback, planner]
  episodes:
    baselines: 200
    planner: {takeoff: 2, skim: 1}
planner:
  takeoff: {horizon: 8, samples: 64, iters: 2, elites: 8}
  skim: {horizon: 8, samples: 64, iters: 2, elites: 8}
