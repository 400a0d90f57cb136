"""pytest set-up shared by every test file."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Iterator

import pytest

try:
    from hypothesis import settings as _hypothesis_settings
except ImportError:  # the test extra is not installed: no property tests to configure
    _hypothesis_settings = None

# gymnasium's env checker renders every declared mode, "human" included: on any machine (a
# desktop too) the tests draw into SDL's dummy video driver instead of opening windows.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

# Hypothesis in CI (``CI`` set, as every CI service does): the same examples on every run
# (``derandomize``), and no example database, so a failure found once cannot make a machine fail
# every later run. Its other files (a cache of the tests' constants) go to a temporary folder
# outside the checkout, removed at exit, unless HYPOTHESIS_STORAGE_DIRECTORY says where. Elsewhere
# hypothesis explores at random and keeps its database in .hypothesis/ (ignored by git).
# ``HYPOTHESIS_PROFILE`` picks a profile explicitly.
if _hypothesis_settings is not None:
    _hypothesis_settings.register_profile("ci", derandomize=True, database=None, print_blob=True, deadline=None)
    _hypothesis_settings.register_profile("dev")
    _profile = os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev")
    _hypothesis_settings.load_profile(_profile)
    if _profile == "ci" and not os.environ.get("HYPOTHESIS_STORAGE_DIRECTORY"):
        from hypothesis.configuration import set_hypothesis_home_dir

        _home = tempfile.mkdtemp(prefix="skimmer-hypothesis-")
        set_hypothesis_home_dir(_home)
        atexit.register(shutil.rmtree, _home, ignore_errors=True)


@pytest.fixture(scope="module")
def ray_session() -> Iterator[Any]:
    """A local Ray for the tests of one file that need one; the only place the tests start Ray.

    A process connects to Ray once: a second ``ray.init`` raises (or, with ``ignore_reinit_error``,
    keeps the first one's settings), so a test that started Ray and left it running made the
    tests of another file fail or pass by which ran first. Every test that needs Ray takes this
    fixture, and the library code it calls joins the running session. Shut down at the end of
    the file, so Ray's threads and idle workers stay out of the other files' tests (forks too)."""
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        yield ray
    finally:
        ray.shutdown()


# --- the benchmark tests' fixtures (tests/test_benchmark_*.py; helpers in tests/benchmark_helpers.py)
@pytest.fixture()
def fixed_constants(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Every suite of these tests reads these constants (0 and 20 on both tasks), not the
    committed file: the tests check the pipeline, not today's constants. Every benchmark test
    takes it (each of those files' ``pytestmark``)."""
    from benchmark_helpers import constants_file
    from train.benchmark import normalization

    path = constants_file(
        tmp_path / "normalization.json", {lv: (0.0, 20.0) for lv in ("skimmer/Takeoff-v1", "skimmer/Skim-v1")}
    )
    monkeypatch.setattr(normalization, "CONSTANTS", path)
    return path


@pytest.fixture()
def fake_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, fixed_constants: Path) -> list[str]:
    """The tiny suite's command line (one job at a time), with every job faked; the suite names
    the test's constants file (so a subprocess reads it too)."""
    import yaml

    from benchmark_helpers import TINY, _fake_reference, _fake_train
    from train.benchmark import jobs

    monkeypatch.setattr(jobs, "train_run", _fake_train)
    monkeypatch.setattr(jobs, "reference_run", _fake_reference)
    suite = tmp_path / "tiny.yml"
    suite.write_text(yaml.safe_dump({**TINY, "normalization": str(fixed_constants)}))
    return ["--suite", str(suite), "--out", str(tmp_path / "bench"), "--jobs", "1", "--no-plots", "--reps", "50"]
