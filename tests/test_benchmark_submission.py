"""A submitted agent (``--agent module:factory``, train.benchmark.submission) run under the
benchmark's protocol, and one past its budget or its rules failing its run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

pytest.importorskip("rliable")
pytest.importorskip("tqdm")

from benchmark_helpers import TINY, _records  # noqa: E402  (pytest puts tests/ on sys.path)
from train import benchmark, provenance  # noqa: E402
from train.benchmark import run as bench_run  # noqa: E402

# every test reads the fixed constants (conftest.py), not the committed file
pytestmark = pytest.mark.usefixtures("fixed_constants")


# --- a submitted agent (train.benchmark.submission) -------------------------------------------------------
def _overspending_agent(env_id: str, *, make_env: Any, budget: int, seed: int) -> Any:
    venv = make_env(4)
    venv.reset()
    while True:  # never stops by itself: the budget stops it
        venv.step(np.zeros((4, 2), np.float32))


def _peeking_agent(env_id: str, *, make_env: Any, budget: int, seed: int) -> Any:
    venv = make_env(2)
    venv.reset()
    venv.get_state()  # privileged: refused
    return lambda obs: np.zeros((len(obs), 2), np.float32)


def test_a_submitted_agent_runs_under_the_protocol(tmp_path: Path) -> None:
    """Issue 22: ``--agent module:factory`` runs any agent with train.benchmark.submission's interface on
    the suite's levels, seeds, budget, held-out episodes and references, in place of the suite's
    algorithms; its records are scored and resumed like every run's."""
    suite = tmp_path / "tiny.yml"
    suite.write_text(yaml.safe_dump(TINY))
    out = tmp_path / "bench"
    argv = ["--suite", str(suite), "--out", str(out), "--jobs", "1", "--no-plots", "--reps", "50"]
    agent = ["--agent", "examples.submission_agent:constant_search"]
    agg = benchmark.main(argv + agent + ["--verify"])
    assert agg["counts"] == {"done": 6, "skipped": 0, "failed": 0}
    recs = _records(out)
    assert sorted(recs) == ["constant_search__takeoff__s0.json", "constant_search__takeoff__s1.json"]
    for r in recs.values():
        assert r["lib"] == "agent" and r["agent"] == "examples.submission_agent:constant_search"
        assert r["training_steps"] == (2048 // (25 * 16)) * 25 * 16 <= r["budget_steps"] == 2048
        assert r["metrics"]["episodes"] == 40 and r["metrics"]["seeds"] == [2_000_000, 2_000_039]
        assert r["seeds"] == bench_run.record_seeds(
            provenance.run_seeds("constant_search", r["level"], r["seed"]), {"n_envs": 16}
        )
    assert "constant_search" in agg["per_level"]["skimmer/Takeoff-v1"]
    assert benchmark.main(argv + agent)["counts"] == {"done": 0, "skipped": 6, "failed": 0}  # resumed


@pytest.mark.parametrize(
    "agent, why",
    [("_overspending_agent", "BudgetExceeded: the agent asked for env steps"), ("_peeking_agent", "get_state")],
)
def test_an_agent_past_its_budget_or_its_rules_fails_its_run(
    agent: str, why: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A step past the budget, or a privileged call (the exact state), fails the run, naming it."""
    suite = tmp_path / "tiny.yml"
    suite.write_text(yaml.safe_dump({**TINY, "seeds": 1, "references": {"names": ["random"]}}))
    argv = ["--suite", str(suite), "--out", str(tmp_path / "b"), "--jobs", "1", "--no-report"]
    with pytest.raises(SystemExit, match="1 of 2 runs failed"):
        benchmark.main(argv + ["--agent", f"test_benchmark_submission:{agent}"])
    printed = capsys.readouterr()
    assert why in printed.out + printed.err
    assert not list((tmp_path / "b" / "runs").glob("*.json"))
    with pytest.raises(ValueError, match="module:factory"):
        benchmark.main(argv + ["--agent", "no_colon"])
