"""The main job runs end to end on a few episodes and writes its outputs."""

from __future__ import annotations

import json
from pathlib import Path

from skimmer.tools import demo


def test_demo_writes_summary_and_plot(tmp_path: Path) -> None:
    demo.main(["--out", str(tmp_path), "--episodes", "8"])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["resonance_pumping"]["success_rate"] == 1.0
    pumping, constant = summary["resonance_pumping"], summary["constant_max_lift"]
    assert pumping["mean_effort_per_episode"] < constant["mean_effort_per_episode"]
    png = (tmp_path / "takeoff_trajectory.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
