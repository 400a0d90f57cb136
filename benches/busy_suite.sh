#!/bin/bash
# The Rust suites and the Python tests most exposed to timing (threads, hypothesis, subprocesses,
# Ctrl-C), N times over, each run while a second process spins on one core (issue 24: no flaky
# test, 20 runs under a busy neighbour). Run from the repository root after `make build`:
#
#     bash benches/busy_suite.sh [N=20] [OUT=runs/busy_suite]
#
# One line per run in OUT/summary.txt (exit codes of cargo test and pytest, seconds); the logs of
# each run beside it.
set -u
n=${1:-20}
out=${2:-runs/busy_suite}
mkdir -p "$out"
python3 -c "while True: pass" &
spin=$!
trap 'kill $spin' EXIT
for i in $(seq 1 "$n"); do
  t0=$(date +%s)
  cargo test --locked -q > "$out/cargo_$i.log" 2>&1; rc1=$?
  .venv/bin/python -m pytest -q -p no:cacheprovider tests/test_properties.py tests/test_limits_*.py \
    tests/test_hardening_*.py tests/test_reliability.py > "$out/pytest_$i.log" 2>&1; rc2=$?
  echo "run $i cargo=$rc1 pytest=$rc2 $(( $(date +%s) - t0 )) s" >> "$out/summary.txt"
done
