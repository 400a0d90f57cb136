"""This tree's `cargo bench --bench core` against another revision's (a script, not a test).

Run: ``python3 benches/core_ab.py REV [--rounds R] [--out FILE]`` or
``python3 benches/core_ab.py REV --instructions [--out FILE]``.

Builds the core bench of this tree and of ``REV`` (in a temporary git worktree, with this tree's
``benches/core.rs`` so both print the same rows). Then either

- runs the two binaries alternately ``R`` times and prints, per row, the best and the median of
  each and their ratios. The machine is shared: a single run drifts by ±20 %, so only
  interleaved best-of and median figures compare; or
- with ``--instructions``, counts the instructions per wingbeat of one open-loop run
  (``cargo bench --bench core -- one Q 1e-6 2000``, q = 0.8, 1.5, 2.5) under valgrind's
  callgrind: a count, not a time, so it repeats exactly whatever else the machine is doing. The
  digest (a hash of every wingbeat's start state) says whether the builds integrate identical
  trajectories.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def build(src: Path, target: Path) -> str:
    out = subprocess.run(
        ["cargo", "bench", "--bench", "core", "--no-run", "--message-format=json", "-q"],
        cwd=src,
        env={**os.environ, "CARGO_TARGET_DIR": str(target)},
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    for line in out.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") and msg["target"]["name"] == "core":
            return str(msg["executable"])
    raise RuntimeError("no core bench executable in cargo's output")


def rows(text: str) -> dict[str, float]:
    """The rate of every row of the bench's three tables, keyed by the row's other columns."""
    out: dict[str, float] = {}
    table = 0
    for line in text.splitlines():
        cols = line.split()
        if not cols:
            table += 1
            continue
        if cols[0] in ("rtol", "task"):
            continue
        if table == 0:  # rtol q wingbeats/s ...
            out[f"simulate rtol {cols[0]} q {cols[1]}"] = float(cols[2])
        elif table == 1:  # task policy... rtol wingbeats/s rhs/wb
            out[f"env {cols[0]} {' '.join(cols[1:-3])}"] = float(cols[-2])
        else:  # task N threads env-steps/s
            out[f"batch {cols[0]} N {cols[1]} threads {cols[2]}"] = float(cols[3])
    return out


def timings(rev: str, base: str, here: str, rounds: int) -> list[str]:
    """Both benches run alternately `rounds` times; best and median per row, and their ratios."""
    runs: dict[str, list[dict[str, float]]] = {"base": [], "this": []}
    for _ in range(rounds):
        for name, exe in (("base", base), ("this", here)):
            runs[name].append(rows(subprocess.run([exe], check=True, capture_output=True, text=True).stdout))
    load = os.getloadavg()
    lines = [
        f"{rev} (base) against this tree, {rounds} interleaved rounds; "
        f"load average after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}",
        f"{'row':<44} {'base best':>10} {'this best':>10} {'ratio':>6} {'base med':>10} {'this med':>10} {'ratio':>6}",
    ]
    for key in runs["base"][0]:
        b = [r[key] for r in runs["base"]]
        t = [r[key] for r in runs["this"]]
        bb, tb, bm, tm = max(b), max(t), statistics.median(b), statistics.median(t)
        lines.append(f"{key:<44} {bb:>10.0f} {tb:>10.0f} {tb / bb:>6.3f} {bm:>10.0f} {tm:>10.0f} {tm / bm:>6.3f}")
    return lines


def instructions(label: str, exe: str, beats: int = 2000) -> list[str]:
    """Instructions per wingbeat (callgrind) of `one Q 1e-6 beats` for q = 0.8, 1.5, 2.5."""
    lines = []
    for q in ("0.8", "1.5", "2.5"):
        out = subprocess.run(
            ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", exe, "one", q, "1e-6", str(beats)],
            check=True,
            capture_output=True,
            text=True,
        )
        total = re.search(r"Collected : (\d+)", out.stderr)
        row = out.stdout.split()
        if total is None or "digest" not in row:
            raise RuntimeError(f"unexpected callgrind output:\n{out.stderr}\n{out.stdout}")
        rhs, digest = row[row.index("rhs/wb") + 1], row[row.index("digest") + 1]
        lines.append(
            f"{label:<10} q {q:<4} {int(total.group(1)) // beats:>8} instructions/wingbeat  rhs/wb {rhs}  digest {digest}"
        )
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev", help="the git revision to compare against")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--out", type=Path, help="also write the table here")
    ap.add_argument("--instructions", action="store_true", help="count instructions (callgrind) instead of timing")
    args = ap.parse_args()
    if args.instructions and shutil.which("valgrind") is None:
        raise SystemExit("--instructions needs valgrind (apt install valgrind)")
    here = build(ROOT, Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")))
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "src"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(src), args.rev], cwd=ROOT, check=True)
        try:
            shutil.copy(ROOT / "benches" / "core.rs", src / "benches" / "core.rs")
            base = build(src, Path(tmp) / "target")
            if args.instructions:
                lines = instructions(args.rev, base) + instructions("this tree", here)
            else:
                lines = timings(args.rev, base, here, args.rounds)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(src)], cwd=ROOT, check=False)
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
