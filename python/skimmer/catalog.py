"""The catalog of registered tasks and levels, as Markdown, from the core's registry.

``python -m skimmer.catalog [--write docs/tasks.md]`` renders one section per env id: its
description (action and observation spaces, rewards, starting state, episode end — the text the
core keeps next to the task's rules) and, for a level, the config keys it changes. With
``--write`` it replaces the part of the file between the markers below, so the hand-written
rest of the page stays; ``tests/test_docs.py`` checks the committed page is up to date.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from . import _core

BEGIN = "<!-- BEGIN GENERATED: python -m skimmer.catalog --write docs/tasks.md -->"
END = "<!-- END GENERATED -->"


def _level_changes(config: str) -> list[str]:
    """The `section.key = value` lines of a level file (its changes)."""
    out, section = [], ""
    for raw in config.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line or line.startswith(("task", "description")):
            continue
        if line.startswith("["):
            section = line.strip("[]")
        else:
            out.append(f"`{section}.{line}`")
    return out


def render() -> str:
    """Markdown for every registered task and level."""
    specs: list[dict[str, Any]] = [dict(s) for s in _core.tasks()]
    lines: list[str] = [BEGIN, ""]
    for task in (s for s in specs if not s["level"]):
        doc = str(task["doc"]).split("\n\n")
        lines += [f"### {task['id']}", "", f"*{doc[0]}*", ""]
        for para in doc[1:]:
            head, _, rest = para.partition(":")
            lines += [f"- **{head}**:{rest}".replace("\n", " "), ""]
        levels = [s for s in specs if s["level"] and s["task"] == task["name"]]
        if levels:
            lines += [
                f"Levels of {task['id']} (each as above except for what it changes):",
                "",
                "| id | what changes | config keys |",
                "|---|---|---|",
            ]
            for lv in levels:
                desc = str(lv["doc"]).split(f"Level {lv['id']}: ", 1)[-1]
                lines.append(f"| `{lv['id']}` | {desc} | {', '.join(_level_changes(str(lv['config'])))} |")
            lines.append("")
    lines.append(END)
    return "\n".join(lines)


def spliced(page: str) -> str:
    """``page`` with its generated part replaced by :func:`render`."""
    if BEGIN not in page or END not in page:
        raise ValueError("the page has no generated part (the BEGIN/END markers)")
    head, rest = page.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + render() + tail


def main(argv: "list[str] | None" = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", type=Path, help="replace the generated part of this Markdown file")
    args = ap.parse_args(argv)
    if args.write is None:
        sys.stdout.write(render() + "\n")
        return
    args.write.write_text(spliced(args.write.read_text()))
    print(f"updated {args.write}")


if __name__ == "__main__":
    main()
