#!/usr/bin/env bash
# Instructions per wingbeat of the open-loop core under valgrind's callgrind: a count, not a
# time, so it repeats exactly whatever else the shared machine is doing. With a git revision,
# the same count for that revision's build (in a temporary worktree), printed alongside.
#
#   benches/instructions.sh            # this tree
#   benches/instructions.sh 348e9c9    # this tree and 348e9c9
#
# Rows: q = 0.8 (rests on -H), 1.5 and 2.5 (the chaotic belt), rtol 1e-6, p = 1, from y = -H/2,
# 2000 wingbeats. The digest says whether two builds integrate bit-identical trajectories.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "needs valgrind (apt install valgrind)" >&2; exit 2; }
N=${N:-2000}

build() {  # build <source dir> <target dir>: prints the bench binary's path
  (cd "$1" && CARGO_TARGET_DIR="$2" cargo bench --bench core --no-run --message-format=json -q 2>/dev/null) |
    python3 -c 'import json,sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == "core":
        print(m["executable"])'
}

count() {  # count <label> <binary>
  for q in 0.8 1.5 2.5; do
    out=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$2" one "$q" 1e-6 "$N" 2>&1)
    ir=$(echo "$out" | sed -n 's/.*Collected : \([0-9]*\).*/\1/p')
    row=$(echo "$out" | grep '^q ')
    printf '%-10s q %-4s %8d instructions/wingbeat  rhs/wb %s  digest %s\n' "$1" "$q" $((ir / N)) \
      "$(echo "$row" | awk '{for (i=1;i<=NF;i++) if ($i=="rhs/wb") print $(i+1)}')" "${row##* }"
  done
}

here=$(build . "${CARGO_TARGET_DIR:-target}")
if [[ $# -ge 1 ]]; then
  tmp=$(mktemp -d)
  trap 'git worktree remove --force "$tmp/src" >/dev/null 2>&1 || true; rm -rf "$tmp"' EXIT
  git worktree add --detach "$tmp/src" "$1" -q
  # An older revision's bench may not know `one`: give it this tree's bench file.
  cp benches/core.rs "$tmp/src/benches/core.rs"
  base=$(build "$tmp/src" "$tmp/target")
  count "$1" "$base"
fi
count "this tree" "$here"
