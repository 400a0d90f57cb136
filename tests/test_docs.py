"""The docs pages that are generated stay current."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import skimmer
from skimmer.tools import catalog

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_the_task_catalog_is_current() -> None:
    page = (DOCS / "tasks.md").read_text()
    assert catalog.spliced(page) == page, "run: python -m skimmer.tools.catalog --write docs/tasks.md"
    for spec in __import__("skimmer").tasks():
        assert f"`{spec['id']}`" in page or f"### {spec['id']}" in page


def test_the_env_cards_carry_the_registry_and_the_configs() -> None:
    """Each task's card: the header (spaces, import line, max episode steps, reward threshold),
    the per-index tables, every config key with its resolved default, its GIF, the history."""
    import gymnasium as gym

    page = (DOCS / "tasks.md").read_text()
    for spec in (dict(s) for s in skimmer.tasks() if not dict(s)["level"]):
        card = page.split(f"### {spec['id']}\n", 1)[1].split("\n### ", 1)[0]
        env = gym.make(str(spec["id"]))
        assert f"| Action space | `{env.action_space}` |" in card
        assert f"| Observation space | `{env.observation_space}` |" in card
        assert f'gymnasium.make("{spec["id"]}")' in card
        assert f"| Max episode steps | {env.spec.max_episode_steps} wingbeats" in card
        assert "| Reward threshold | None: " in card and env.spec.reward_threshold is None
        for section, keys in env.unwrapped.config.items():
            for key, value in keys.items() if isinstance(keys, dict) else ():
                assert f"| `{section}.{key}` | " in card, f"{section}.{key}"
        for a in spec["arguments"]:  # the task's keys mean what the core says they mean
            assert f"| `{spec['name']}.{a['key']}` | " in card and f"| {a['meaning']} |" in card, a["key"]
        for m in spec["metrics"]:  # the metrics table: every metric, the headline marked
            mark = f"| **`{m['name']}`** (headline) |" if m["headline"] else f"| `{m['name']}` |"
            assert f"{mark} {m['aggregate']} | `{m['of']}`" in card, m["name"]
        gif = card.split("](img/cards/", 1)[1].split(")", 1)[0]
        assert (DOCS / "img" / "cards" / gif).stat().st_size < 300_000
        env.close()
    assert "### Version history" in page and "| `skimmer/Takeoff-v0` | v0 |" in page


ROOT = DOCS.parent


def _python_block(page: str, heading: str) -> str:
    """The first ```python block after ``heading`` in ``page``."""
    rest = page[page.index(heading) :]
    start = rest.index("```python\n") + len("```python\n")
    return rest[start : rest.index("```\n", start)]


def test_the_quick_start_runs_an_episode(capsys: pytest.CaptureFixture[str]) -> None:
    """The README's quick start, as written, runs a whole episode and steps the vector env; the
    docs site's home page shows the same block."""
    code = _python_block((ROOT / "README.md").read_text(), "## Quick start")
    assert _python_block((DOCS / "index.md").read_text(), "## Quick start") == code
    scope: dict[str, Any] = {"__name__": "__quick_start__"}
    exec(compile(code, "README.md: Quick start", "exec"), scope)
    env, vec = scope["env"], scope["vec"]
    assert scope["done"] is True  # the while loop ran to the end of the episode
    info = scope["info"]
    assert isinstance(info, dict) and "_y" in info  # the vector env's step info
    assert vec.num_envs == 256 and scope["obs"].shape == (256, 4)
    assert env.spec.max_episode_steps == 200
    out = capsys.readouterr().out
    assert "wingbeats, return" in out and "skimmer/Skim-Ripples-v1" in out


def test_the_docs_home_page_has_install_quick_start_and_the_picture() -> None:
    page = (DOCS / "index.md").read_text()
    for part in ("## Install", "## Quick start", "](img/takeoff_trajectory.png)", "pip install"):
        assert part in page, part
    # the README's opening paragraph, which says in plain words what the agent does
    readme = (ROOT / "README.md").read_text()
    opening = readme[readme.index("A [gymnasium]") : readme.index("\n\n", readme.index("A [gymnasium]"))]
    assert opening in page and "flaps the wings" in opening


def test_the_docs_copies_of_result_figures_are_the_results() -> None:
    """docs/ (the site's root) cannot link results/; its copies must be the same files."""
    copies = {
        "img/benchmark_aggregate.png": "results/benchmark/aggregate.png",
        "img/benchmark_performance_profile.png": "results/benchmark/performance_profile.png",
        "img/takeoff_trajectory.png": "results/demo/takeoff_trajectory.png",
    }
    bench = (DOCS / "benchmark.md").read_text()
    for copy, source in copies.items():
        assert (DOCS / copy).read_bytes() == (ROOT / source).read_bytes(), f"cp {source} docs/{copy}"
    for copy in ("img/benchmark_aggregate.png", "img/benchmark_performance_profile.png"):
        assert f"]({copy})" in bench
