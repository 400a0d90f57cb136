# The two README commands: `make demo` (the main job) and `make test` (every test).
# Each bootstraps .venv at the repository root and the release build of the extension.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
PYDEPS := maturin numpy gymnasium stable-baselines3 matplotlib scipy pytest hypothesis
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(abspath $(VENV))/bin:$(PATH)

.PHONY: demo test build cargo-test pytest bench lint clean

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

demo: build
	$(PY) -m skimmer.demo --out results/demo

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
