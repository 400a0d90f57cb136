# The two README commands: `make demo` (the main job) and `make test` (every test).
# Each bootstraps .venv at the repository root and the release build of the extension.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
PYDEPS := maturin numpy gymnasium stable-baselines3 matplotlib scipy pytest hypothesis tqdm rich pyyaml moviepy tensorboard
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(abspath $(VENV))/bin:$(PATH)

.PHONY: demo test build cargo-test pytest bench lint clean train evaluate figures baseline-demo

$(VENV)/.deps: pyproject.toml Makefile
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q $(PYDEPS)
	touch $@

# Release build of the extension, installed into .venv (rebuilt when sources change).
$(VENV)/.built: $(VENV)/.deps Cargo.toml pyproject.toml $(shell find src envs python -type f -not -name '*.pyc' -not -name '*.so')
	maturin develop --release -q
	touch $@

build: $(VENV)/.built

# The main job: train a take-off policy (PPO, ~1 min on 2 cores), evaluate it against the
# baselines on 1000 held-out episodes, and draw the pictures (learning curve, trajectory, video).
demo: build
	$(PY) -m train.train --env skimmer/Takeoff-v0 --algo ppo --no-progress
	$(PY) -m train.evaluate --env skimmer/Takeoff-v0 --policy results/takeoff_ppo/best_model.zip feedback constant beetle random --json results/eval_takeoff.json
	$(PY) -m train.plots

# The hand-written controllers alone (no learning): table + trajectory plot in results/demo/.
baseline-demo: build
	$(PY) -m skimmer.demo --out results/demo

train: build
	$(PY) -m train.train --env skimmer/Takeoff-v0 --algo ppo
	$(PY) -m train.train --env skimmer/Skim-v0 --algo ppo

evaluate: build
	$(PY) -m train.evaluate --env skimmer/Takeoff-v0 --policy results/takeoff_ppo/best_model.zip feedback constant beetle random --json results/eval_takeoff.json
	$(PY) -m train.evaluate --env skimmer/Skim-v0 --policy results/skim_ppo/best_model.zip results/skim_sac/best_model.zip feedback constant beetle random --json results/eval_skim.json

figures: build
	$(PY) -m train.plots
	$(PY) -m skimmer.figures all --out results/figures

cargo-test:
	cargo test -q

pytest: build
	$(PY) -m pytest tests

test: build lint cargo-test pytest

bench: build
	cargo bench --bench core
	$(PY) benches/python_env.py
	$(PY) -m skimmer.bench

lint:
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --all-targets --features python -- -D warnings

clean:
	rm -rf $(VENV) target
