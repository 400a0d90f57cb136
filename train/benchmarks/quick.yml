# The quick suite (python -m train.benchmark --quick): real training and real aggregation in a few
# minutes on 2 cores; 2 seeds, small budgets, the two default levels, a cheap planner.
name: quick
description: PPO and SAC on Takeoff-v1 and Skim-v1, 2 seeds, small budgets
levels: [skimmer/Takeoff-v1, skimmer/Skim-v1]
seeds: 2
budget:
  takeoff: 20480
  skim: 20480
eval_episodes: 200
algorithms:
  ppo:
    algo: ppo
    config: train/configs/{task}_ppo.yml
    hyperparameters: {eval_freq: 10240, n_eval_episodes: 50}
  sac:
    algo: sac
    config: train/configs/{task}_sac.yml
    budget: {takeoff: 4000, skim: 4000}
    hyperparameters: {learning_starts: 1000, eval_freq: 4000, n_eval_episodes: 50}
references:
  names: [random, constant, feedback, planner]
  episodes:
    baselines: 200
    planner: {takeoff: 2, skim: 1}
planner:
  takeoff: {horizon: 8, samples: 64, iters: 2, elites: 8}
  skim: {horizon: 8, samples: 64, iters: 2, elites: 8}
