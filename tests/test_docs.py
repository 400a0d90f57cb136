"""The docs pages that are generated stay current."""

from __future__ import annotations

from pathlib import Path

from skimmer import catalog

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_the_task_catalog_is_current() -> None:
    page = (DOCS / "tasks.md").read_text()
    assert catalog.spliced(page) == page, "run: python -m skimmer.catalog --write docs/tasks.md"
    for spec in __import__("skimmer").tasks():
        assert f"`{spec['id']}`" in page or f"### {spec['id']}" in page
