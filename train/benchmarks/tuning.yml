# The benchmark's hyperparameter search (python -m train.benchmark.tuning run; see train/benchmark/tuning.py).
# Per algorithm and task, never per level: each trial is the default suite's algorithm entry with
# the values below, trained with the default suite's env-step budget (the same for every
# algorithm) on the task's nominal id, `seeds` times, and scored by its final policy on
# `eval_episodes` episodes seeded eval_seed + k (not the held-out test seeds 2 000 000+).
# Every algorithm gets `trials` configurations: the same search budget. RecurrentPPO takes PPO's
# winners (tuned_as: ppo in the suite): it runs on the partial levels only, and tuning is per task.
name: tuning
base: train/benchmarks/default.yml
seeds: 2
eval_seed: 6000000
eval_episodes: 200
trials: 6
grid:
  ppo:
    learning_rate: [1.0e-4, 3.0e-4, 1.0e-3]
    ent_coef: [0.0, 0.01]
  sac:
    # auto: SB3's target entropy -dim(A); the optimum sits at a corner of the action box, where a
    # fixed small coefficient may keep the policy from being pulled off it (issue 22.2)
    ent_coef: [auto, 0.01, 0.001]
    learning_rate: [3.0e-4, 1.0e-3]
  td3:
    learning_rate: [3.0e-4, 1.0e-3, 3.0e-3]
    tau: [0.005, 0.02]
