"""benches/mutmut_package.py: the tree it builds lets mutmut switch the package's mutants on.

mutmut names a mutant by its file's path and switches it on where that name's module is the
function's ``__module__``; in the repository's layout (``python/skimmer``) the two never agree,
so the script moves the package to the tree's root."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest
import tomllib

ROOT = Path(__file__).resolve().parents[1]


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("mutmut_package", ROOT / "benches" / "mutmut_package.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_tree_has_the_package_at_its_root_and_imports_it_from_there(tmp_path: Path) -> None:
    mp = _script()
    if not sorted((ROOT / "python" / "skimmer").glob("_core*.so")):
        pytest.skip("no built _core (make build)")
    tree = tmp_path / "tree"
    mp.build_tree(tree)
    mp.write_pyproject(tree, ["skimmer/rollout.py"], [])
    assert (tree / "skimmer" / "rollout.py").read_bytes() == (ROOT / "python/skimmer/rollout.py").read_bytes()
    assert sorted(p.name for p in (tree / "skimmer").glob("_core*.so"))
    assert (tree / "python" / "skimmer").resolve() == (tree / "skimmer").resolve()
    cfg = tomllib.loads((tree / "pyproject.toml").read_text())
    mm = cfg["tool"]["mutmut"]
    assert mm["source_paths"] == ["skimmer/"] and mm["only_mutate"] == ["skimmer/rollout.py"]
    for path in mm["also_copy"]:
        assert (tree / path).exists(), path
    # the rest of the project's configuration is the repository's
    repo = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert cfg["project"] == repo["project"]
    assert mm["pytest_add_cli_args"] == repo["tool"]["mutmut"]["pytest_add_cli_args"]
    # run from the tree's root with mutmut's path order (the tree first), skimmer is the tree's:
    # the module path mutmut names a mutant by is the module the tests import
    code = "import skimmer.rollout as r; print(r.__file__, r.__name__)"
    out = subprocess.run([sys.executable, "-c", code], cwd=tree, capture_output=True, text=True, check=True)
    path, name = out.stdout.split()
    assert Path(path) == tree / "skimmer" / "rollout.py" and name == "skimmer.rollout"


def test_a_file_outside_the_package_is_refused(tmp_path: Path) -> None:
    mp = _script()
    with pytest.raises(SystemExit):
        mp.main([str(tmp_path), "train/train.py"])
    with pytest.raises(SystemExit):
        mp.main([str(tmp_path), "skimmer/no_such_module.py"])
    assert not (tmp_path / "tree").exists()
