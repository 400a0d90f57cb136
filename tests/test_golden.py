"""Every value of the golden file (``tests/golden.py``) comes back bit for bit.

Keys the build adds are allowed; a recorded key must still be there with the same value.
``last_break_time`` / ``last_reattach_time`` before the first event were None (single env) or
NaN (batch) when the file was recorded and are −1 now (one sentinel for both, comparable and of
one type): those three count as the same there.
"""

from __future__ import annotations

import json
import re
from typing import Any

import pytest

import golden  # pytest puts tests/ on sys.path (no __init__.py: rootdir-relative "prepend" import)

NO_EVENT = (None, "nan", (-1.0).hex())


def _same(old: Any, new: Any, where: str) -> None:
    if re.search(r"last_(break|reattach)_time(\[\d+\])?$", where) and old in NO_EVENT and new in NO_EVENT:
        return
    if isinstance(old, dict):
        assert isinstance(new, dict), where
        for k, v in old.items():
            assert k in new, f"{where}: key {k!r} is gone"
            _same(v, new[k], f"{where}.{k}")
        return
    if isinstance(old, list):
        assert isinstance(new, list) and len(new) == len(old), (
            f"{where}: length {len(old)} -> {len(new) if isinstance(new, list) else new!r}"
        )
        for i, (a, b) in enumerate(zip(old, new)):
            _same(a, b, f"{where}[{i}]")
        return
    assert old == new, f"{where}: {old!r} -> {new!r}"


@pytest.mark.parametrize("part", golden.PARTS)
def test_golden(part: str) -> None:
    """A missing file, or a part missing from it, fails (run ``python tests/golden.py``)."""
    assert golden.PATH.exists(), f"{golden.PATH} is missing: record it with `python tests/golden.py`"
    data = json.loads(golden.PATH.read_text())
    assert part in data, f"{golden.PATH} has no {part!r} part: record it with `python tests/golden.py`"
    _same(data[part], json.loads(json.dumps(golden.PARTS[part]())), part)
