"""What a dataset of ``python -m train.datasets`` says about itself: Minari's ``author``,
``code_permalink`` and ``requirements`` from the installed package's metadata, the expert model
it names (path and sha256) and the package version and commit that wrote it."""

from __future__ import annotations

import hashlib
import importlib.metadata
from pathlib import Path
from typing import Any

import skimmer
from train import RESULTS

#: the distribution whose metadata gives a dataset's author, code link and requirements
DIST = "skimmer-gym"
#: the ``[project.urls]`` labels of pyproject.toml that name the code, in order of preference
CODE_URL_LABELS = ("Repository", "Source", "Source Code", "Code", "Homepage", "Documentation")


def model_note(path: "str | Path") -> str:
    """What names an expert's model file in a dataset's description: its path in the repository
    (else its file name alone, not where it lies on this machine) and its sha256."""
    p = Path(path)
    try:
        shown = p.resolve().relative_to(RESULTS.parent.resolve()).as_posix()
    except ValueError:
        shown = p.name
    return f"model {shown} (sha256 {hashlib.sha256(p.read_bytes()).hexdigest()})"


def metadata() -> dict[str, Any]:
    """Minari's ``author``, ``code_permalink`` and ``requirements`` of a dataset, from the
    installed package's metadata (pyproject.toml's ``authors``, ``[project.urls]`` and
    ``dependencies``), so that they cannot drift from it:

    - ``author``: the package's authors, a set of names (Minari's type; a str becomes one anyway);
    - ``code_permalink``: the first of :data:`CODE_URL_LABELS` among the project URLs, or None
      while pyproject.toml names no code URL (the dataset's description gives the commit);
    - ``requirements``: the package's own unconditional requirements (numpy, gymnasium), which
      the package index resolves. ``skimmer-gym`` itself is not there: it is not on the package
      index (its wheel is built from the repository, ``make wheel``), so ``pip install
      skimmer-gym==…``, what Minari suggests for a missing requirement, would not resolve; the
      description says how to install it instead."""
    from packaging.requirements import Requirement

    md = importlib.metadata.metadata(DIST)
    authors = {a for a in md.get_all("Author") or [] if a}
    urls = dict(u.split(",", 1) for u in md.get_all("Project-URL") or [])
    urls = {k.strip(): v.strip() for k, v in urls.items()}
    link = next((urls[k] for k in CODE_URL_LABELS if k in urls), None)
    reqs = [Requirement(r) for r in importlib.metadata.requires(DIST) or []]
    return {
        "author": authors,
        "code_permalink": link,
        "requirements": [str(r) for r in reqs if r.marker is None],
    }


def provenance_note() -> str:
    """The package version and the commit that wrote a dataset (for its description)."""
    from train.provenance import commit

    c = commit()
    where = "" if c["commit"] is None else f", commit {c['commit']}" + (" with local changes" if c["dirty"] else "")
    return (
        f"Written by python -m train.datasets (skimmer-gym {skimmer.__version__}{where}); skimmer-gym is "
        "not on the package index: build and install its wheel from the repository (README, Install)."
    )
