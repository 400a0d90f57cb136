# The two README commands: `make demo` (the main job) and `make test` (every test).
# Each bootstraps .venv at the repository root and the release build of the extension.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
PYDEPS := maturin numpy gymnasium stable-baselines3 matplotlib scipy pytest hypothesis tqdm rich pyyaml moviepy tensorboard ruff mypy types-PyYAML minari h5py pygame mkdocs rliable sb3-contrib 'pandas<3'
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(abspath $(VENV))/bin:$(PATH)

.PHONY: demo test build cargo-test pytest pytest-rllib rllib-train bench lint clean train evaluate figures baseline-demo

# Ray RLlib (optional, `pip install "skimmer[rllib]"`) pins gymnasium 1.2.2, so it gets its own
# venv: .venv-rllib overlays .venv (torch, SB3 and the skimmer build are shared through a .pth
# file) and adds Ray and RLlib's gymnasium; .venv itself keeps the newest gymnasium.
RLLIB_VENV := .venv-rllib
RLLIB_PY := $(RLLIB_VENV)/bin/python
# the requirements of the `rllib` extra in pyproject.toml, installed as `pip install "skimmer[rllib]"` would
# (tomllib from Python 3.11, else the tomli that pip vendors)
RLLIB_DEPS = $(PY) -c "import importlib, shlex, sys; t = importlib.import_module('tomllib' if sys.version_info >= (3, 11) else 'pip._vendor.tomli'); print(' '.join(shlex.quote(d) for d in t.load(open('pyproject.toml', 'rb'))['project']['optional-dependencies']['rllib']))"
PURELIB := import sysconfig; print(sysconfig.get_paths()['purelib'])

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

$(RLLIB_VENV)/.deps: $(VENV)/.deps Makefile pyproject.toml
	python3 -m venv $(RLLIB_VENV)
	base=$$($(PY) -c "$(PURELIB)") && own=$$($(RLLIB_PY) -c "$(PURELIB)") && \
	  echo "import site; site.addsitedir('$$base')" > "$$own/_skimmer_base_venv.pth"
	eval $(RLLIB_PY) -m pip install -q $$($(RLLIB_DEPS))
	touch $@

# The main job: train a take-off policy (PPO, ~1 min on 2 cores), evaluate it against the
# baselines on 1000 held-out episodes, and draw the pictures (learning curve, trajectory, video).
# Runs write into runs/ (ignored by git); results/ holds the committed reference results, which
# change only through `python -m train.promote runs/<what>` (README: "Promoting a run").
demo: build
	$(PY) -m train.train --env skimmer/Takeoff-v0 --algo ppo --no-progress --out runs/takeoff_ppo
	$(PY) -m train.evaluate --env skimmer/Takeoff-v0 --policy runs/takeoff_ppo/best_model.zip feedback constant beetle random --json runs/eval_takeoff.json
	$(PY) -m train.plots --out runs

# The hand-written controllers alone (no learning): table + trajectory plot in runs/demo/.
baseline-demo: build
	$(PY) -m skimmer.demo --out runs/demo

train: build
	$(PY) -m train.train --env skimmer/Takeoff-v0 --algo ppo --out runs/takeoff_ppo
	$(PY) -m train.train --env skimmer/Skim-v0 --algo ppo --out runs/skim_ppo

# The models of MODELS (default: the committed results/; `make evaluate MODELS=runs` after `make train`).
MODELS ?= results
evaluate: build
	$(PY) -m train.evaluate --env skimmer/Takeoff-v0 --policy $(MODELS)/takeoff_ppo/best_model.zip feedback constant beetle random --json runs/eval_takeoff.json
	$(PY) -m train.evaluate --env skimmer/Skim-v0 --policy $(MODELS)/skim_ppo/best_model.zip $(wildcard $(MODELS)/skim_sac/best_model.zip) feedback constant beetle random --json runs/eval_skim.json

figures: build
	$(PY) -m train.plots --out runs
	$(PY) -m skimmer.figures all --out runs/figures

cargo-test:
	cargo test -q

# tests/test_wheel.py and tests/test_zoo.py run in wheel-test (they need the built wheel and the zoo extra).
pytest: build
	$(PY) -m pytest tests --ignore=tests/test_wheel.py --ignore=tests/test_zoo.py

# The RLlib smoke test (one training iteration) and the env / vector-env tests under RLlib's gymnasium.
pytest-rllib: build $(RLLIB_VENV)/.deps
	SKIMMER_REQUIRE_RLLIB=1 $(RLLIB_PY) -m pytest tests/test_rllib.py tests/test_vector.py tests/test_env.py

test: build lint cargo-test pytest pytest-rllib wheel-test bench-quick

# The benchmark's quick suite: PPO and SAC x 2 seeds on Takeoff-v0 and Skim-v0, small budgets,
# the references, rliable aggregation (27 s on 2 cores at load 1, 67 s at load 5.5).
.PHONY: bench-quick
bench-quick: build
	$(PY) -m train.benchmark --quick --out runs/benchmark_quick

# `pip install skimmer` without a Rust toolchain: `make wheel` builds the abi3 wheel (one for every
# CPython >= 3.9) and the sdist into dist/ (ignored by git). wheel-test installs that wheel into a
# clean venv (no cargo/rustc on PATH, no source tree) and checks it there, and trains the configs
# with rl-zoo3 (the `zoo` extra, installed into .venv): tests/test_wheel.py, tests/test_zoo.py.
.PHONY: wheel wheel-test
WHEEL_SOURCES = Cargo.toml Cargo.lock pyproject.toml \
  $(shell find src envs python -type f -not -name '*.pyc' -not -name '*.so')
# the requirements of extra $(1) of pyproject.toml, as RLLIB_DEPS reads the rllib extra's
EXTRA_DEPS = $(subst ['rllib'],['$(1)'],$(RLLIB_DEPS))

dist/.built: $(VENV)/.deps $(WHEEL_SOURCES)
	rm -f dist/skimmer-*.whl dist/skimmer-*.tar.gz
	maturin build --release --out dist
	maturin sdist --out dist
	touch $@

wheel: dist/.built

$(VENV)/.zoo: $(VENV)/.deps pyproject.toml
	eval $(PY) -m pip install -q $$($(call EXTRA_DEPS,zoo))
	touch $@

wheel-test: build wheel $(VENV)/.zoo
	SKIMMER_WHEEL="$$(ls dist/skimmer-*-abi3-*.whl)" SKIMMER_REQUIRE_WHEEL=1 SKIMMER_REQUIRE_ZOO=1 \
	  $(PY) -m pytest tests/test_wheel.py tests/test_zoo.py

# PPO with Ray RLlib on both tasks (local Ray on all cores), then the shared evaluation protocol.
rllib-train: build $(RLLIB_VENV)/.deps
	$(RLLIB_PY) -m train.rllib_train --env skimmer/Takeoff-v0
	$(RLLIB_PY) -m train.evaluate --env skimmer/Takeoff-v0 --policy results/takeoff_rllib_ppo/best_checkpoint --json results/eval_takeoff_rllib.json
	$(RLLIB_PY) -m train.rllib_train --env skimmer/Skim-v0
	$(RLLIB_PY) -m train.evaluate --env skimmer/Skim-v0 --policy results/skim_rllib_ppo/best_checkpoint --json results/eval_skim_rllib.json

# Benchmarks (scripts, not tests): the core in Rust, one env through Python, the native batch,
# and the work-precision diagram (runs/bench/work_precision.png; README shows results/bench/).
bench: build
	cargo bench --bench core
	$(PY) benches/python_env.py
	$(PY) -m skimmer.bench --json runs/bench/bench.json
	$(PY) benches/work_precision.py --out runs/bench

# Lint what ships: Rust (fmt, clippy with and without the binding), Python (ruff format and
# check, mypy --strict on the package and train/), and the stub _core.pyi against the built
# module (mypy's stubtest: a signature that drifts from src/python/ fails here), and the docs
# site (mkdocs --strict: a broken link or a page missing from the nav fails here).
lint: build
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --all-targets --features python -- -D warnings
	$(PY) -m ruff format --check python train tests benches
	$(PY) -m ruff check python train tests benches
	$(PY) -m mypy --strict python/skimmer train
	$(PY) -m mypy.stubtest skimmer._core
	$(PY) -m mkdocs build --strict -q

clean:
	rm -rf $(VENV) $(RLLIB_VENV) target
