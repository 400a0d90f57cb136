"""skimmer.policy.load: every kind of ``--policy`` a user can name, and a clear error otherwise."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skimmer import controllers
from skimmer.policy import ModelPolicy, load

ROOT = Path(__file__).resolve().parents[1]
SKIM = "skimmer/Skim-v1"


def test_a_controller_by_name() -> None:
    pol = load("beetle", SKIM)
    assert isinstance(pol, controllers.Constant) and getattr(pol, "name", "") == "beetle"


@pytest.mark.parametrize(("spec", "q", "p"), [("constant:2.5,2", 2.5, 2.0), ("constant:0,0", 0.0, 0.0)])
def test_a_constant_action_spelled_out(spec: str, q: float, p: float) -> None:
    pol = load(spec, SKIM)
    want = controllers.make("constant", SKIM, q=q, p=p)(np.zeros((2, 4), np.float32))
    np.testing.assert_array_equal(pol(np.zeros((2, 4), np.float32)), want)


@pytest.mark.parametrize("spec", ["constant", "constant:", "constant:1", "constant:a,b", "constant:1,2,3"])
def test_a_constant_without_its_action_is_refused(spec: str) -> None:
    with pytest.raises(ValueError, match=r"constant:q,p"):
        load(spec, SKIM)


def test_a_saved_model_by_path_with_or_without_zip() -> None:
    path = ROOT / "results" / "skim_ppo" / "best_model.zip"
    for spec in (str(path), str(path.with_suffix(""))):
        pol = load(spec, SKIM)
        assert isinstance(pol, ModelPolicy) and "PPO" in pol.description
        assert pol(np.zeros((3, 4), np.float32)).shape == (3, 2)


def test_a_folder_that_is_no_checkpoint_and_an_unknown_name_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="not an RLlib checkpoint"):
        load(str(tmp_path), SKIM)
    with pytest.raises(ValueError, match=r"policy must be one of .*'no-such-policy'"):
        load("no-such-policy", SKIM)
