"""The set-up and the package's papers: one lock decides what the two README commands install,
the citation and the changelog say what a user looks for.

- ``uv.lock`` agrees with ``pyproject.toml`` (``uv lock --check``, offline; ``make test`` also runs
  it first), and the Makefile installs Python packages only through ``uv sync --locked`` from it;
- cargo runs ``--locked`` wherever the Makefile builds or tests;
- ``CITATION.cff`` cites the software and the paper (journal, year, DOI);
- ``CHANGELOG.md`` has a version-history row for every registered env id.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest
import yaml

import skimmer

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
MAKEFILE = (ROOT / "Makefile").read_text()
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def _recipe_lines() -> list[str]:
    """The Makefile's recipe lines (those that start with a tab), continuation lines joined."""
    joined = MAKEFILE.replace("\\\n", " ")
    return [ln.strip() for ln in joined.splitlines() if ln.startswith("\t")]


def test_lock_agrees_with_pyproject() -> None:
    uv = os.environ.get("SKIMMER_UV") or shutil.which("uv") or str(ROOT / ".tools" / "bin" / "uv")
    if not Path(uv).exists() and shutil.which(uv) is None:
        pytest.skip("no uv (make test installs it into .tools/)")
    p = subprocess.run([uv, "lock", "--check", "--offline"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr


def test_makefile_installs_python_packages_only_from_the_lock() -> None:
    lines = _recipe_lines()
    installs = [ln for ln in lines if re.search(r"\bpip install\b", ln)]
    # the one pip install: uv itself, pinned with its hashes
    assert installs and all("--require-hashes -r uv-bootstrap.txt" in ln for ln in installs), installs
    syncs = [ln for ln in lines if re.search(r"\buv\)? sync\b|\$\(UV\) sync", ln)]
    assert len(syncs) == 2 and all("--locked" in ln for ln in syncs), syncs
    assert not [ln for ln in lines if re.search(r"\$\(UV\) (pip install|add)", ln)], lines
    assert "PYDEPS" not in MAKEFILE


def test_uv_bootstrap_pins_one_version_with_hashes() -> None:
    text = (ROOT / "uv-bootstrap.txt").read_text()
    pins = re.findall(r"^uv==(\S+?)\s", text, re.M)
    assert len(pins) == 1, pins
    assert len(re.findall(r"--hash=sha256:[0-9a-f]{64}", text)) >= 4


def test_cargo_runs_locked() -> None:
    cargo = [ln for ln in _recipe_lines() if re.match(r"(cargo (test|clippy|bench|build)|maturin (build|develop))", ln)]
    assert cargo and all("--locked" in ln for ln in cargo), cargo


def test_dev_and_rllib_forks_resolve_apart() -> None:
    """rllib (gymnasium 1.2.2) conflicts with the dev group, so .venv keeps a newer gymnasium."""
    conflicts = PYPROJECT["tool"]["uv"]["conflicts"]
    assert [{"extra": "rllib"}, {"group": "dev"}] in conflicts
    lock = (ROOT / "uv.lock").read_text()
    versions = re.findall(r'\[\[package\]\]\nname = "gymnasium"\nversion = "([^"]+)"', lock)
    assert "1.2.2" in versions and len(versions) == 2, versions


def _locked(lock: dict[str, Any], name: str) -> list[dict[str, Any]]:
    return [p for p in lock["package"] if p["name"] == name]


def test_sbx_extra_is_locked_cpu_only_beside_the_one_stable_baselines3() -> None:
    """The sbx extra (sbx-rl, jax, jaxlib) resolves with the lock's one stable-baselines3 (sbx-rl is
    built on it) and gymnasium, and brings CPU-only jax: the index's jaxlib, no CUDA plugin."""
    extra = PYPROJECT["project"]["optional-dependencies"]["sbx"]
    names = {re.split(r"[\[<>=!~ ;]", r, maxsplit=1)[0].lower() for r in extra}
    assert {"sbx-rl", "jax", "jaxlib", "stable-baselines3", "pyyaml", "scipy"} <= names, names
    lock = tomllib.loads((ROOT / "uv.lock").read_text())
    assert [p["version"] for p in _locked(lock, "stable-baselines3")] == ["2.9.2"]
    [sbx] = _locked(lock, "sbx-rl")
    assert sbx["version"].startswith("0.28.")
    cp311 = {p["version"] for p in _locked(lock, "jaxlib") if any("cp311" in w["url"] for w in p.get("wheels", []))}
    assert cp311 == {"0.10.2"}, cp311  # jax < 0.12 (sbx-rl's cap); 0.11 needs CPython >= 3.12
    assert not [p["name"] for p in lock["package"] if "cuda" in p["name"] and p["name"].startswith("jax")]
    project = [p for p in lock["package"] if p["name"] == "skimmer-gym"][0]
    assert {d["name"] for d in project["optional-dependencies"]["sbx"]} >= {"sbx-rl", "jax", "jaxlib"}


def test_citation_cites_the_software_and_the_paper() -> None:
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["version"] == PYPROJECT["project"]["version"] == skimmer.__version__
    assert cff["license"] == PYPROJECT["project"]["license"]
    paper = cff["preferred-citation"]
    assert paper["doi"] == "10.1242/jeb.127829" and paper["journal"] == "Journal of Experimental Biology"
    assert (paper["year"], paper["volume"], paper["start"], paper["end"]) == (2016, 219, 752, 766)
    assert [a["family-names"] for a in paper["authors"]] == ["Mukundarajan", "Bardon", "Kim", "Prakash"]


def test_changelog_has_a_version_history_row_for_every_env_id() -> None:
    text = (ROOT / "CHANGELOG.md").read_text()
    history = text[text.index("## Env ids: version history") :]
    rows = set(re.findall(r"^\| `(skimmer/[\w-]+)` \|", history, re.M))
    registered = {k for k in gym.registry if k.startswith("skimmer/")}
    assert registered <= rows, sorted(registered - rows)


def test_license_file_is_mit_and_named_by_the_metadata() -> None:
    assert PYPROJECT["project"]["license"] == "MIT" and PYPROJECT["project"]["license-files"] == ["LICENSE"]
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    assert PYPROJECT["project"]["name"] == "skimmer-gym"


def _requirement_names(reqs: list[str]) -> list[str]:
    return [re.split(r"[<>=!~\[; ]", r, maxsplit=1)[0] for r in reqs]


def _normal(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_the_docs_lists_of_extras_and_packages_are_pyprojects() -> None:
    """Issue 25.5: the README's list of extras, docs/training.md's table of them (each row's
    packages) and the Makefile's ``--extra`` flags come from pyproject.toml and cannot drift."""
    extras = PYPROJECT["project"]["optional-dependencies"]
    readme = (ROOT / "README.md").read_text()
    listed = re.search(r"# extras: ([a-z0-9, ]+)", readme)
    assert listed is not None, "README's install line lists the extras"
    assert sorted(x.strip() for x in listed.group(1).split(",")) == sorted(extras)
    rows = {
        m.group(1): _normal(m.group(2))
        for m in re.finditer(
            r"^\| `skimmer-gym\[([a-z0-9]+)\]` \|[^|]*\| ([^|]+) \|$", (ROOT / "docs" / "training.md").read_text(), re.M
        )
    }
    assert sorted(rows) == sorted(extras), "docs/training.md has one row per extra"
    for extra, reqs in extras.items():
        missing = [n for n in _requirement_names(reqs) if _normal(n) not in rows[extra]]
        assert not missing, f"docs/training.md's row of [{extra}] does not name {missing} (pyproject.toml's)"
    flags = set(re.findall(r"--extra ([a-z0-9]+)", MAKEFILE)) | set(re.findall(r"--no-extra ([a-z0-9]+)", MAKEFILE))
    assert flags and flags <= set(extras), (
        f"the Makefile names extras pyproject.toml lacks: {sorted(flags - set(extras))}"
    )
