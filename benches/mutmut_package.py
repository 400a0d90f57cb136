"""mutmut over the Python package, in a tree where mutmut can reach it.

mutmut names a mutant by its file's path (``python/skimmer/rollout.py`` gives
``python.skimmer.rollout.…``) but switches a mutant on only where that name's module is the
function's ``__module__`` (``skimmer.rollout``); it strips a ``src.`` prefix and nothing else.
In the repository's layout (``python/skimmer``, ``src/`` being the Rust core) no mutant of the
package would ever be switched on, and every one would pass. So this copies the tracked tree
into ``OUT/tree`` with the package at its root (``skimmer/``, the built ``_core`` beside it;
``python/skimmer`` stays a link to it for the tests that read the package's files), writes the
``[tool.mutmut]`` section for it, and runs mutmut there. mutmut puts its ``mutants/`` copy first
on the path, ahead of the editable install's entry, so the tests import the mutated package.

    .venv/bin/python benches/mutmut_package.py OUT skimmer/rollout.py skimmer/registry.py
    .venv/bin/python benches/mutmut_package.py OUT skimmer/rollout.py --tests tests/test_task_metrics.py

mutmut is not in the lock: put it on PYTHONPATH (``uv pip install --target DIR mutmut``). A second
run into the same OUT reuses the tree's mutants and results (mutmut resumes); OUT/results.txt is
``mutmut results`` after the run. Run after ``make build``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parents[1]


def _tracked() -> list[str]:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True).stdout
    return [p for p in out.decode().split("\0") if p]


def build_tree(tree: Path) -> None:
    """The tracked files, with ``python/skimmer/…`` moved to ``skimmer/…`` (and the built
    ``_core`` with it), and ``python/skimmer`` a link to the moved package."""
    core = sorted((ROOT / "python" / "skimmer").glob("_core*.so"))
    if not core:
        raise SystemExit("no built python/skimmer/_core*.so: make build first")
    for rel in _tracked():
        src = ROOT / rel
        if not src.is_file():
            continue
        dest = tree / (rel[len("python/") :] if rel.startswith("python/skimmer/") else rel)
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dest)
    for so in core:
        shutil.copy2(so, tree / "skimmer" / so.name)
    (tree / "python").mkdir(exist_ok=True)
    os.symlink("../skimmer", tree / "python" / "skimmer")


def mutmut_section(files: list[str], tests: list[str]) -> str:
    """The repository's ``[tool.mutmut]`` with the package as its source and only ``files``
    mutated; ``tests`` (if any) narrow the test selection."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mutmut"]
    section = {
        "source_paths": ["skimmer/"],
        "only_mutate": files,
        "also_copy": sorted(set(cfg["also_copy"]) | {"python/", "train/", "src/", "Cargo.toml"}),
        "pytest_add_cli_args_test_selection": tests or cfg["pytest_add_cli_args_test_selection"],
        "pytest_add_cli_args": cfg["pytest_add_cli_args"],
    }
    # TOML arrays of strings are JSON arrays of strings
    return "[tool.mutmut]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in section.items())


def write_pyproject(tree: Path, files: list[str], tests: list[str]) -> None:
    text = (ROOT / "pyproject.toml").read_text()
    start = text.index("[tool.mutmut]")
    nxt = text.find("\n[", start + 1)
    rest = text[nxt + 1 :] if nxt >= 0 else ""
    (tree / "pyproject.toml").write_text(text[:start] + mutmut_section(files, tests) + "\n" + rest)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("files", nargs="+", help="the package's files to mutate, as skimmer/NAME.py")
    ap.add_argument("--tests", nargs="*", default=[], help="narrow the test selection to these")
    ap.add_argument("--max-children", type=int, default=1)
    a = ap.parse_args(argv)
    for f in a.files:
        if not f.startswith("skimmer/") or not (ROOT / "python" / f).is_file():
            ap.error(f"{f!r} is not a file of the package (skimmer/NAME.py, from python/skimmer/NAME.py)")
    tree = a.out.resolve() / "tree"
    if not tree.exists():
        build_tree(tree)
    write_pyproject(tree, a.files, a.tests)
    names = [f[: -len(".py")].replace("/", ".").removesuffix(".__init__") + ".*" for f in a.files]
    mutmut = [sys.executable, "-m", "mutmut"]
    rc = subprocess.run([*mutmut, "run", "--max-children", str(a.max_children), *names], cwd=tree).returncode
    res = subprocess.run([*mutmut, "results", "--all", "true"], cwd=tree, capture_output=True, text=True)
    (a.out / "results.txt").write_text(res.stdout + res.stderr)
    return rc


if __name__ == "__main__":
    sys.exit(main())
