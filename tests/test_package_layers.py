"""The Python package is a house of layers: every import points down, nothing reaches the checkout.

The imports of every module of ``python/skimmer`` (top-level and inside functions, read from the
source with ``ast``) are drawn as arrows between the package's top-level modules and subpackages;
each must point to a lower layer of :data:`LAYERS`. The front door (``skimmer/__init__.py``) is
the roof: it only re-exports, and no module imports a name from it. Nothing in the package imports
``train`` or ``tests`` (or puts a folder on ``sys.path``): both are the checkout's, not the wheel's.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "skimmer"

LAYERS: list[set[str]] = [
    {"_core"},
    {"registry", "_adapter", "cli", "learners", "render"},
    {"simulate", "env", "vector", "sb3"},
    {"make", "analysis"},
    {"controllers", "rllib", "rollout", "figures"},
    {"policy"},
    {"tools"},
]
"""Bottom first. A module (or subpackage, as one unit) may import from the layers below its own."""


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _unit(module: str) -> str:
    """The house's unit of a module: ``skimmer.tools.play`` -> ``tools``, ``skimmer`` -> ``skimmer``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def _stub_modules() -> set[str]:
    return {_module_name(p.with_suffix(".py")) for p in PACKAGE.rglob("*.pyi")}


def imports(module: str) -> set[str]:
    """The modules ``module`` imports (absolute names), anywhere in its source. ``from pkg import
    name`` counts as an import of ``pkg.name`` when that is a module, else of ``pkg`` itself."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    known = set(MODULES) | _stub_modules()
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for a in node.names:
                sub = f"{source}.{a.name}"
                out.add(sub if sub in known else source)
    return out


def _rank(unit: str) -> int:
    for i, layer in enumerate(LAYERS):
        if unit in layer:
            return i
    return len(LAYERS)  # the front door, above every layer


def test_every_module_has_a_layer() -> None:
    units = {_unit(m) for m in MODULES} | {_unit(m) for m in _stub_modules()}
    placed = set().union(*LAYERS) | {"skimmer"}
    assert units <= placed, f"modules with no layer in LAYERS: {sorted(units - placed)}"
    assert placed <= units, f"LAYERS names modules that do not exist: {sorted(placed - units)}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_point_down(module: str) -> None:
    unit = _unit(module)
    up = []
    for target in sorted(imports(module)):
        if target.split(".")[0] != "skimmer":
            continue
        other = _unit(target)
        if other == unit and target != "skimmer":
            continue  # within one module or subpackage
        if target == "skimmer" or _rank(other) >= _rank(unit):
            up.append(target)
    assert not up, f"{module} imports upwards or sideways: {up} (layers: tests/test_package_layers.py)"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_nothing_reaches_into_the_checkout(module: str) -> None:
    reach = sorted(t for t in imports(module) if t.split(".")[0] in ("train", "tests", "oracle", "never_done"))
    assert not reach, f"{module} imports the checkout's {reach}: the wheel has no train/ or tests/"
    assert "sys.path" not in MODULES[module].read_text(), f"{module} edits sys.path"


def test_the_rule_catches_an_arrow_up() -> None:
    """The checks above see what they are meant to: an arrow up, one to the front door, one out."""
    ranks = {u: _rank(u) for u in ("_core", "env", "tools", "skimmer")}
    assert ranks["_core"] < ranks["env"] < ranks["tools"] < ranks["skimmer"]
    assert "skimmer._adapter" in imports("skimmer.env")  # a relative import, resolved
    assert "skimmer._core" in imports("skimmer.env")  # `from . import _core`: the module, not the door
    assert "skimmer.policy" in imports("skimmer.tools.play")  # `from ..policy import load`
