# The two README commands: `make demo` (the main job) and `make test` (every test).
# Each sets itself up from the committed lock and nothing else: uv (pinned with its hashes in
# uv-bootstrap.txt) installs exactly what uv.lock says into .venv (and .venv-rllib for the RLlib
# tests), and cargo builds exactly what Cargo.lock says (--locked). `make lock` changes the lock.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
# uv lives in its own small venv, made by the interpreter that also makes .venv.
TOOLS := .tools
UV := $(TOOLS)/bin/uv
PYTHON ?= python3
export UV_PYTHON := $(PYTHON)
# uv may not fetch an interpreter of its own: the venvs are made from $(PYTHON).
export UV_PYTHON_DOWNLOADS := never
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(abspath $(VENV))/bin:$(abspath $(TOOLS))/bin:$(PATH)

.PHONY: demo test build cargo-test pytest pytest-rllib rllib-train bench lint clean train evaluate figures baseline-demo \
	lock lock-check uv-pin

# Ray RLlib (optional, `pip install "skimmer-gym[rllib]"`) pins gymnasium 1.2.2, so it gets its own
# venv, .venv-rllib: the rllib, test and bench extras of the same lock (pyproject.toml declares rllib to
# conflict with the dev group, so uv resolves the two apart and .venv keeps the newest gymnasium).
# It imports the checkout's python/ (with the extension `build` puts there) through a .pth file.
RLLIB_VENV := .venv-rllib
RLLIB_PY := $(RLLIB_VENV)/bin/python
PURELIB := import sysconfig; print(sysconfig.get_paths()['purelib'])
define checkout_pth
	echo "$(abspath python)" > "$$($(1) -c "$(PURELIB)")/_skimmer_checkout.pth"
endef

$(UV): uv-bootstrap.txt
	$(PYTHON) -m venv --clear $(TOOLS)
	$(TOOLS)/bin/python -m pip install -q --disable-pip-version-check --no-deps --require-hashes -r uv-bootstrap.txt
	touch $@

# .venv: every extra but rllib, and the dev group (maturin, linters, mkdocs); exactly the lock
# (`--locked` fails when pyproject.toml and uv.lock disagree; the sync removes what the lock lacks).
$(VENV)/.deps: uv.lock pyproject.toml $(UV)
	$(UV) sync --locked --no-install-project --all-extras --no-extra rllib
	touch $@

# Release build of the extension, installed into .venv (rebuilt when sources change).
# An editable install (the extension lands in python/skimmer/) whose requirements the lock already
# met, so uv installs nothing beside it; `uv sync` removes it as not in the lock, and this rule,
# which follows every sync, puts it back.
$(VENV)/.built: $(VENV)/.deps Cargo.toml Cargo.lock pyproject.toml $(shell find src envs python -type f -not -name '*.pyc' -not -name '*.so')
	maturin develop --release --locked --uv -q
	touch $@

build: $(VENV)/.built

$(RLLIB_VENV)/.deps: uv.lock pyproject.toml $(UV)
	UV_PROJECT_ENVIRONMENT=$(RLLIB_VENV) VIRTUAL_ENV=$(abspath $(RLLIB_VENV)) \
	  $(UV) sync --locked --no-install-project --no-dev --extra rllib --extra test --extra bench
	touch $@

$(RLLIB_VENV)/.built: $(RLLIB_VENV)/.deps
	$(call checkout_pth,$(RLLIB_PY))
	touch $@

# The lock: `make lock` re-resolves what pyproject.toml changed and keeps every other pin;
# `make lock UPGRADE=1` moves every package to its newest allowed version. Commit uv.lock alone.
lock: $(UV)
	$(UV) lock $(if $(UPGRADE),--upgrade)

lock-check: $(UV)
	$(UV) lock --check

# uv's own pin (uv-bootstrap.txt), with the hashes of its wheels for every Linux platform.
UV_VERSION ?= $(shell sed -n 's/^uv==\([^ ;]*\).*/\1/p' uv-bootstrap.txt)
uv-pin: $(UV)
	{ sed -n '1,2p' uv-bootstrap.txt; echo "uv==$(UV_VERSION)" | $(UV) pip compile - --generate-hashes --no-header --universal -q; } > uv-bootstrap.txt.tmp
	mv uv-bootstrap.txt.tmp uv-bootstrap.txt

# The main job: train a take-off policy (PPO, ~1 min on 2 cores), evaluate it against the
# baselines on 1000 held-out episodes, and draw the pictures (learning curve, trajectory, video).
# Runs write into runs/ (ignored by git); results/ holds the committed reference results, which
# change only through `python -m train.promote runs/<what>` (README: "Promoting a run").
demo: build
	$(PY) -m train.train --env skimmer/Takeoff-v1 --algo ppo --no-progress --out runs/takeoff_ppo
	$(PY) -m train.evaluate --env skimmer/Takeoff-v1 --policy runs/takeoff_ppo/best_model.zip feedback constant beetle random --json runs/eval_takeoff.json
	$(PY) -m train.plots --out runs

# The hand-written controllers alone (no learning): table + trajectory plot in runs/demo/.
baseline-demo: build
	$(PY) -m skimmer.tools.demo --out runs/demo

train: build
	$(PY) -m train.train --env skimmer/Takeoff-v1 --algo ppo --out runs/takeoff_ppo
	$(PY) -m train.train --env skimmer/Skim-v1 --algo ppo --out runs/skim_ppo

# The models of MODELS (default: the committed results/; `make evaluate MODELS=runs` after `make train`).
MODELS ?= results
evaluate: build
	$(PY) -m train.evaluate --env skimmer/Takeoff-v1 --policy $(MODELS)/takeoff_ppo/best_model.zip feedback constant beetle random --json runs/eval_takeoff.json
	$(PY) -m train.evaluate --env skimmer/Skim-v1 --policy $(MODELS)/skim_ppo/best_model.zip $(wildcard $(MODELS)/skim_sac/best_model.zip) feedback constant beetle random --json runs/eval_skim.json

figures: build
	$(PY) -m train.plots --out runs
	$(PY) -m skimmer.figures all --out runs/figures

cargo-test:
	cargo test --locked -q

# tests/test_wheel.py and tests/test_zoo.py run in wheel-test (they need the built wheel and the zoo extra).
pytest: build
	$(PY) -m pytest tests --ignore=tests/test_wheel.py --ignore=tests/test_zoo.py --durations=15

# The RLlib smoke test (one training iteration) and the env / vector-env tests under RLlib's gymnasium.
pytest-rllib: build $(RLLIB_VENV)/.built
	SKIMMER_REQUIRE_RLLIB=1 $(RLLIB_PY) -m pytest tests/test_rllib.py tests/test_vector_*.py tests/test_simulate_batch.py \
	  tests/test_env_*.py

test: lock-check build lint cargo-test pytest pytest-rllib wheel-test bench-quick

# The benchmark's quick suite: PPO and SAC x 2 seeds on Takeoff-v1 and Skim-v1, small budgets,
# the references, rliable aggregation, checked against the records (train.benchmark.verify). Its
# folder is this target's scratch, emptied first: --quick trains every run afresh.
.PHONY: bench-quick
bench-quick: build
	rm -rf runs/benchmark_quick
	$(PY) -m train.benchmark --quick --out runs/benchmark_quick

# `pip install skimmer-gym` without a Rust toolchain: `make wheel` builds the abi3 wheel (one for
# every CPython >= 3.9) and the sdist into dist/ (ignored by git); it needs maturin and cargo only
# (the first maturin on PATH: .venv's pinned one when `make test` has made .venv). wheel-test
# installs that wheel into clean venvs (no cargo/rustc on PATH, no source tree), with each extra at
# the lock's versions, and checks it there, and trains the configs with rl-zoo3:
# tests/test_wheel.py, tests/test_zoo.py.
.PHONY: wheel wheel-test
WHEEL_SOURCES = Cargo.toml Cargo.lock pyproject.toml README.md LICENSE \
  $(shell find src envs python -type f -not -name '*.pyc' -not -name '*.so')

# -i: the interpreter `build` compiled for, so cargo reuses that build instead of compiling anew
dist/.built: $(WHEEL_SOURCES)
	rm -f dist/skimmer_gym-*.whl dist/skimmer_gym-*.tar.gz
	maturin build --release --locked --out dist -i "$$( [ -x $(PY) ] && echo $(PY) || command -v $(PYTHON) )"
	maturin sdist --out dist
	touch $@

wheel: dist/.built

wheel-test: build $(UV) wheel
	SKIMMER_WHEEL="$$(ls dist/skimmer_gym-*-abi3-*.whl)" SKIMMER_REQUIRE_WHEEL=1 SKIMMER_REQUIRE_ZOO=1 SKIMMER_UV=$(abspath $(UV)) \
	  $(PY) -m pytest tests/test_wheel.py tests/test_zoo.py

# PPO with Ray RLlib on both tasks (local Ray on all cores), then the shared evaluation protocol.
rllib-train: build $(RLLIB_VENV)/.built
	$(RLLIB_PY) -m train.rllib_train --env skimmer/Takeoff-v1
	$(RLLIB_PY) -m train.evaluate --env skimmer/Takeoff-v1 --policy results/takeoff_rllib_ppo/best_checkpoint --json results/eval_takeoff_rllib.json
	$(RLLIB_PY) -m train.rllib_train --env skimmer/Skim-v1
	$(RLLIB_PY) -m train.evaluate --env skimmer/Skim-v1 --policy results/skim_rllib_ppo/best_checkpoint --json results/eval_skim_rllib.json

# Benchmarks (scripts, not tests): the core in Rust, one env through Python, the native batch,
# and the work-precision diagram (runs/bench/work_precision.png; README shows results/bench/).
bench: build
	cargo bench --locked --bench core
	$(PY) benches/python_env.py
	$(PY) benches/throughput.py --json runs/bench/bench.json
	$(PY) benches/work_precision.py --out runs/bench

# Lint what ships: Rust (fmt, clippy with and without the binding), Python (ruff format and
# check, mypy --strict on the package and train/), and the stub _core.pyi against the built
# module (mypy's stubtest: a signature that drifts from src/python/ fails here), and the docs
# site (mkdocs --strict: a broken link or a page missing from the nav fails here).
lint: build
	cargo fmt --check
	cargo clippy --locked --all-targets -- -D warnings
	cargo clippy --locked --all-targets --features python -- -D warnings
	$(PY) -m ruff format --check python train tests benches
	$(PY) -m ruff check python train tests benches
	$(PY) -m mypy --strict python/skimmer train
	$(PY) -m mypy.stubtest skimmer._core
	$(PY) -m mkdocs build --strict -q

clean:
	rm -rf $(VENV) $(RLLIB_VENV) $(TOOLS) target dist
