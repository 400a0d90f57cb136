site_name: skimmer
site_description: The interfacial flight of the water-lily beetle as reinforcement-learning environments
docs_dir: docs
site_dir: runs/site
strict: true
nav:
  - Home: index.md
  - Tasks and levels: tasks.md
  - Training, datasets, watching: training.md
  - Benchmark: benchmark.md
  - Physics and integrator: physics.md
  - The model: model.md
  - The paper's analyses: analyses.md
  - Performance: performance.md
  - Reliability: reliability.md
  - Architecture: architecture.md
  - Notes:
      - Integrator experiments: notes/integrator.md
      - Benchmark runs: notes/benchmark_runs.md
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
