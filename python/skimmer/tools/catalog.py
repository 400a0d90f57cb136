"""The catalog of registered tasks and levels, as Markdown env cards, from the core's registry.

``python -m skimmer.tools.catalog [--write docs/tasks.md] [--gifs docs/img/cards]`` renders one card per
task: a GIF of an episode (made by the renderer, ``--gifs``), a header table (action and
observation spaces, the import line, max episode steps = the horizon, the reward threshold and
why it is None, the version), per-index observation and action tables (min, max, unit), the
description the core keeps next to the task's rules (rewards, starting state, episode end), the
arguments table (every config key, its type, its default from the resolved config, its meaning
from the TOMLs and the core's docs), and the task's levels with the config keys each changes;
then the env ids' version history (CHANGELOG.md). With
``--write`` it replaces the part of the file between the markers below, so the hand-written
rest of the page stays; ``tests/test_docs.py`` checks the committed page is up to date.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

from .. import _core

BEGIN = "<!-- BEGIN GENERATED: python -m skimmer.tools.catalog --write docs/tasks.md -->"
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


ROOT = Path(__file__).resolve().parents[3]
"""The checkout (``envs/``, ``src/``, ``CHANGELOG.md``); an installed package has none of them,
and its cards leave out what only they give (meanings from the Rust docs, the version history)."""

GIF_DIR = "img/cards"
"""Where the cards' GIFs live, relative to docs/ (``--gifs docs/img/cards`` makes them)."""

OBSERVATION = (
    ("claw height y", "H", "0 at the undisturbed water level; the meniscus breaks above +H"),
    ("claw vertical velocity ẏ", "2πfH", "upwards positive"),
    ("forward speed ẋ", "c_min", "wave drag acts above c_min"),
    ("attached", "", "1: the claw is pinned in the meniscus, 0: airborne"),
)
"""Per index of the observation (``src/env/obs.rs``): what, the unit it is scaled by (a constant of
the env), a note. Its bounds come from the env's observation space."""

ACTION = (
    ("lift amplitude q = L / (m g)", "q_min", "q_max"),
    ("thrust-to-lift ratio p = T / L", "p_min", "p_max"),
)
"""Per index of the action: what it sets and its ``[action]`` range keys (mapped linearly from
[-1, 1])."""

REWARD_THRESHOLD = (
    'None: a task is solved per episode (`info["success"]`), which evaluations report as a '
    "rate; no fixed return marks it for every config (the return's weights are config keys)."
)

_UNIT_VALUES = {
    "H": lambda c: f"H = {1e6 * c['H']:.1f} µm",
    "2πfH": lambda c: f"2πfH = {c['ydot_scale']:.3f} m/s",
    "c_min": lambda c: f"c_min = {c['c_min']:g} m/s",
}


def _toml_comments(text: str) -> dict[str, str]:
    """``section.key`` -> the inline comment of its line in a TOML text (``key`` alone outside a
    section)."""
    out, section = {}, ""
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("["):
            section = line.strip("[]")
        elif "=" in line and "#" in line and not line.startswith("#"):
            key = line.split("=", 1)[0].strip()
            out[f"{section}.{key}" if section else key] = line.split("#", 1)[1].strip()
    return out


def _rust_docs() -> dict[str, str]:
    """Field name -> its doc comment, from the config structs of ``src/`` (a field with none takes
    the doc of the field it follows, as ``q_max`` after ``q_min``)."""
    out: dict[str, str] = {}
    for path in sorted((ROOT / "src").rglob("*.rs")):
        doc: list[str] = []
        last = ""
        for raw in path.read_text().splitlines():
            line = raw.strip()
            m = re.fullmatch(r"(?:\$\(#\[\$key_attr\]\)\* )?pub (\w+): [\w:$]+(?:::\w+)*,", line)
            if line.startswith("///"):
                doc.append(line[3:].strip())
            elif m:
                text = " ".join(doc) or last
                if text:
                    out.setdefault(m.group(1), text)
                last, doc = text, []
            else:
                doc, last = [], ""
    return out


def _type(v: Any) -> str:
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, list):
        return f"[{_type(v[0])}, {_type(v[-1])}]" if v else "list"
    return type(v).__name__


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return f"{v:g}" if isinstance(v, float) else str(v)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("`", "")


def _arguments(task: dict[str, Any], config: dict[str, Any]) -> list[str]:
    """The arguments table: every config key (``gymnasium.make(id, key=value)``), its type, its
    default (the resolved config) and its meaning (the task's TOML, envs/beetle.toml, the core's
    docs)."""
    comments = _toml_comments(str(task["config"]))
    own_keys = {str(a["key"]): str(a["meaning"]) for a in task["arguments"]}  # the core's, for its section
    beetle = ROOT / "envs" / "beetle.toml"
    physics = _toml_comments(beetle.read_text()) if beetle.exists() else {}
    docs = _rust_docs() if (ROOT / "src").is_dir() else {}
    lines = ["| key | type | default | meaning |", "|---|---|---|---|"]
    order = [task["name"], "action", "physics", "solver", "sensing", "actuation", "disturbance", "domain"]
    for section in order + sorted(set(config) - set(order) - {"task"}):
        for key, v in sorted(dict(config.get(section, {})).items()):
            own = physics.get(key, "") if section == "physics" else ""
            if section == task["name"]:
                meaning = own_keys.get(key, "")
            else:
                meaning = comments.get(f"{section}.{key}") or own or docs.get(key, "")
            lines.append(f"| `{section}.{key}` | {_type(v)} | `{_value(v)}` | {_cell(meaning)} |")
    return lines


def _metrics(task: dict[str, Any]) -> list[str]:
    """The metrics table: what an evaluation reports about the task (the core's ``metrics``)."""
    lines = ["| key | aggregate | of the per-episode | over | unit | meaning |", "|---|---|---|---|---|---|"]
    for m in task["metrics"]:
        name = f"**`{m['name']}`** (headline)" if m["headline"] else f"`{m['name']}`"
        of = (
            f"`{m['of']}`"
            + (f" / {m['per']}" if m["per"] else "")
            + (f" × {m['factor']:g}" if m["factor"] != 1 else "")
        )
        lines.append(f"| {name} | {m['aggregate']} | {of} | {m['over']} | {m['unit']} | {_cell(str(m['meaning']))} |")
    return lines


def _spaces(env: Any) -> tuple[list[str], list[str]]:
    c, lim = dict(env.unwrapped.constants), dict(env.unwrapped.config["action"])
    lo, hi = env.observation_space.low, env.observation_space.high
    obs = ["| index | observation | min | max | unit | note |", "|---:|---|---:|---:|---|---|"]
    for i, (what, unit, note) in enumerate(OBSERVATION):
        u = _UNIT_VALUES[unit](c) if unit else "1 or 0"
        obs.append(f"| {i} | {what} | {lo[i]:g} | {hi[i]:g} | {u} | {note} |")
    act = ["| index | sets | min | max | maps linearly to |", "|---:|---|---:|---:|---|"]
    alo, ahi = env.action_space.low, env.action_space.high
    for i, (what, k0, k1) in enumerate(ACTION):
        act.append(f"| {i} | {what} | {alo[i]:g} | {ahi[i]:g} | [{lim[k0]:g}, {lim[k1]:g}] (`{k0}`, `{k1}`) |")
    return obs, act


def version_history() -> list[str]:
    """The env ids' version history: the table of CHANGELOG.md's section of that name."""
    path = ROOT / "CHANGELOG.md"
    if not path.exists():
        return []
    text = path.read_text().split("## Env ids: version history", 1)
    if len(text) < 2:
        return []
    return [line for line in text[1].splitlines() if line.startswith("|")]


def render() -> str:
    """Markdown for every registered task (its env card) and level, and the version history."""
    import gymnasium as gym

    specs: list[dict[str, Any]] = [dict(s) for s in _core.tasks()]
    lines: list[str] = [BEGIN, ""]
    for task in (s for s in specs if not s["level"]):
        env = gym.make(str(task["id"]))
        core: Any = env.unwrapped
        config = dict(core.config)
        doc = str(task["doc"]).split("\n\n")
        horizon = config[task["name"]]["horizon"]
        lines += [f"### {task['id']}", "", f"*{doc[0]}*", ""]
        lines += [
            f"![{task['id']}: an episode of the {_gif_policy(str(task['id']))} baseline]({GIF_DIR}/{task['name']}.gif)",
            "",
        ]
        lines += [
            "| | |",
            "|---|---|",
            f"| Action space | `{env.action_space}` |",
            f"| Observation space | `{env.observation_space}` |",
            f'| Import | `import skimmer; gymnasium.make("{task["id"]}")` |',
            f"| Max episode steps | {horizon} wingbeats (`{task['name']}.horizon`; `env.spec.max_episode_steps`) |",
            f"| Reward threshold | {REWARD_THRESHOLD} |",
            f"| Version | v{str(task['id']).rsplit('-v', 1)[1]} (see the version history below) |",
            "",
        ]
        obs, act = _spaces(env)
        env.close()
        lines += ["Observation (float32):", "", *obs, "", "Action (float32, clipped to its bounds):", "", *act, ""]
        for para in doc[1:]:
            head, _, rest = para.partition(":")
            lines += [f"- **{head}**:{rest}".replace("\n", " "), ""]
        lines += [
            f'Arguments: `gymnasium.make("{task["id"]}", key=value)` or `**{{"section.key": value}}`; '
            "the defaults are the core's resolved config (envs/<task>.toml over envs/beetle.toml):",
            "",
            *_arguments(task, config),
            "",
        ]
        lines += [
            "Metrics: what `python -m train.evaluate` reports about the task (each with its 95 % interval; "
            "the per-episode values are `skimmer._core.EPISODE_VALUES`):",
            "",
            *_metrics(task),
            "",
        ]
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
    history = version_history()
    if history:
        lines += ["### Version history", "", "From CHANGELOG.md (`Env ids: version history`):", "", *history, ""]
    lines.append(END)
    return "\n".join(lines)


def _gif_policy(env_id: str) -> str:
    """The controller a card's GIF shows: the task's feedback law, else random actions."""
    from ..controllers import defined_for

    return "feedback" if defined_for("feedback", env_id) else "random"


def write_gifs(folder: Path, width: int = 240, height: int = 160, fps: int = 15, beats: int = 30) -> list[Path]:
    """``<folder>/<task>.gif`` for every task: the feedback baseline's (else random actions') episode of seed 0, at most
    ``beats`` wingbeats, one frame a wingbeat (the renderer's side view, ``width`` x ``height``)."""
    from PIL import Image

    from ..controllers import make
    from ..render import render_side_view, state_of
    from ..rollout import rollout

    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for task in (dict(s) for s in _core.tasks() if not dict(s)["level"]):
        env_id = str(task["id"])
        ep = rollout(env_id, make(_gif_policy(env_id), env_id), 1, 0, record=True)
        assert ep.trajectories is not None
        tr = ep.trajectories[0]
        qs, ps = [0.0, *tr.q], [0.0, *tr.p]
        frames = [
            Image.fromarray(
                render_side_view(state_of(st, tr.constants, qs[k], ps[k], tr.config["action"]), width, height)
            )
            for k, st in enumerate(tr.states())
            if k <= beats
        ]
        path = folder / f"{task['name']}.gif"
        first = frames[0].quantize(colors=48, method=Image.Quantize.MEDIANCUT)
        pal = [f.quantize(palette=first, dither=Image.Dither.NONE) for f in frames]
        pal[0].save(path, save_all=True, append_images=pal[1:], duration=round(1000 / fps), loop=0, optimize=True)
        out.append(path)
    return out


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
    ap.add_argument("--gifs", type=Path, help=f"also write each task's GIF into this folder (docs/{GIF_DIR})")
    args = ap.parse_args(argv)
    for path in write_gifs(args.gifs) if args.gifs is not None else []:
        print(f"wrote {path} ({path.stat().st_size // 1024} KiB)")
    if args.write is None:
        sys.stdout.write(render() + "\n")
        return
    args.write.write_text(spliced(args.write.read_text()))
    print(f"updated {args.write}")


if __name__ == "__main__":
    main()
