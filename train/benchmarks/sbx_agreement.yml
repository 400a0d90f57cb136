# Do sbx-rl's JAX learners agree with SB3's? The default suite's PPO and SAC on its two 10-seed
# levels, each run evaluated on the same 1000 held-out episodes: once with --lib sb3 (SB3's seed
# spread), once as it is (lib: sbx), then each (level, algorithm) IQM of sbx checked against
# SB3's interval (docs/benchmark.md, "The learner library: sbx"):
#   python -m train.benchmark --suite train/benchmarks/sbx_agreement.yml --lib sb3 --out runs/benchmark_agree_sb3
#   python -m train.benchmark --suite train/benchmarks/sbx_agreement.yml --out runs/benchmark_agree_sbx \
#       --check-against runs/benchmark_agree_sb3
# (40 runs and 8 references each; SB3's committed records of the same 40 runs, on v0, took 0.81
# CPU-hours. Run part-way so far: results/bench/sbx_agreement_partial.txt. SB3 stays the
# leaderboard's reference until this is run and sbx's cells fall inside SB3's intervals, or their
# differences are understood.)
name: sbx_agreement
description: PPO and SAC with sbx-rl (JAX) on Takeoff-v1 and Skim-v1, 10 seeds, the default suite's settings
lib: sbx
levels: [skimmer/Takeoff-v1, skimmer/Skim-v1]
seeds: 10
budget:                  # env steps per run (per task), the same for every algorithm (the default suite's)
  takeoff: 100000
  skim: 200000
eval_episodes: 1000
algorithms:
  ppo:
    algo: ppo
    config: train/configs/{task}_ppo.yml
  sac:
    algo: sac
    config: train/configs/{task}_sac.yml
    cost_per_step: 5.0
references:
  names: [random, constant, feedback, planner]
  episodes:
    baselines: 1000
    planner: {takeoff: 20, skim: 4}
planner:
  takeoff: {horizon: 8, samples: 128, iters: 3, elites: 16}
  skim: {horizon: 16, samples: 256, iters: 3, elites: 16, risk: min}
