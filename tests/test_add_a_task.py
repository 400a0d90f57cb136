"""docs/architecture.md's "Adding a task", followed literally in a scratch copy of the checkout.

The fixture copies the checkout (its tracked and unignored files) into a pytest temporary folder,
adds a throwaway task ``hover`` the way the recipe says, in its three files and nothing else
(``src/env/tasks/hover.rs``, ``envs/hover.toml``, the ``tasks!`` line of
``src/env/tasks/mod.rs``), and builds the copy's extension with maturin (as ``make build`` does,
but into a wheel, installed nowhere). The tests then run, in subprocesses of this interpreter
whose ``import skimmer`` and ``import train`` resolve to the copy, what the recipe promises: the
registry, gymnasium's checks, the vector env and the rollout on the new id; the core's own checks
of every registered task (``cargo test --test tasks --test fuzz_corpus``); and the downstream
tools (:data:`DOWNSTREAM`), of which :data:`XFAIL` names those that still branch on the task
names today (none: every tool reads the task from the registry).

Nothing leaks into the checkout: the copy builds in its own target folder, seeded with copies
of the checkout's compiled dependencies (so only the copy's crate compiles). Building the copy in
the checkout's target folder would not do: cargo names a workspace crate's artifacts by its path
relative to the workspace, so the copy's crate has the checkout's artifact names, and after it
the checkout's own next build (``make wheel``) would find the copy's library fresh and ship it.
"""

from __future__ import annotations

import filecmp
import json
import os
import shutil
import subprocess
import sys
import textwrap
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Optional

import pytest

from hover_task import HOVER_KEYS, HOVER_METRICS, HOVER_TOML, ID, RECIPE_FILES, TASKS_LINE, hover_rs  # tests/

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.timeout(1500)

# --- the downstream tools -------------------------------------------------------------------

BENCH_SUITE: dict[str, Any] = {
    "name": "hover-tiny",
    "levels": [ID],
    "seeds": 1,
    "budget": {"hover": 1024},
    "eval_episodes": 8,
    "algorithms": {
        # no config file: train/configs/ has none for the new task, and the recipe adds none
        "ppo": {
            "algo": "ppo",
            "hyperparameters": {
                "policy": "MlpPolicy",
                "n_envs": 4,
                "n_steps": 256,
                "batch_size": 256,
                "eval_freq": 1024,
                "n_eval_episodes": 4,
            },
        }
    },
    "references": {"names": ["random", "constant"], "episodes": {"baselines": 8}},
}
"""The benchmark's tiny suite on the new task (written as ``{out}/suite.json``; YAML reads JSON)."""

DOWNSTREAM: dict[str, list[str]] = {
    "evaluate": ["train.evaluate", "--env", ID, "--policy", "random", "--episodes", "20", "--n-envs", "4"]
    + ["--json", "{out}/eval.json"],
    "planner": ["skimmer.tools.planner", "--env", ID, "--episodes", "1", "--horizon", "4", "--samples", "16"]
    + ["--iters", "1", "--elites", "4", "--json", "{out}/planner.json"],
    "datasets": ["train.datasets", "--tasks", "hover", "--kinds", "random", "--episodes", "4"]
    + ["--out", "{out}/datasets", "--json", "{out}/datasets.json"],
    "plots": ["train.plots", "--env", ID, "--out", "{out}/plots", "--no-video"],
    "benchmark": ["train.benchmark", "--suite", "{out}/suite.json", "--out", "{out}/bench", "--jobs", "1"]
    + ["--no-plots", "--reps", "50"],
}
"""``python -m`` command lines of the tools downstream of the registry, on the new task; ``{out}``
is the tool's own output folder."""


def _evaluated(out: Path, stdout: str) -> None:
    r = json.loads((out / "eval.json").read_text())
    assert {"return_median", "return_median_ci95", "break_rate", "break_ci95", "effort_mean"} <= set(r)
    assert not [k for k in r if k.startswith(("takeoff_", "speed_", "distance_"))], "another task's metrics"
    assert "return_median" in stdout.splitlines()[1]  # the table's header: the task's columns


def _planned(out: Path, stdout: str) -> None:
    assert "return_median" in stdout and "T_to" not in stdout  # the summary's headline is the task's


def _collected(out: Path, stdout: str) -> None:
    (row,) = json.loads((out / "datasets.json").read_text())
    assert row["dataset_id"] == "skimmer/hover/random-v0" and row["ref_max_score"] is None  # no expert


def _plotted(out: Path, stdout: str) -> None:
    assert (out / "plots" / "episode_hover.png").stat().st_size > 0
    assert (out / "plots" / "episode_hover.pdf").stat().st_size > 0


def _benchmarked(out: Path, stdout: str) -> None:
    board = (out / "bench" / "leaderboard.md").read_text()
    assert "return_median" in board and "takeoff_ms" not in board and "speed_ms" not in board


OUTCOMES: dict[str, Callable[[Path, str], None]] = {
    "evaluate": _evaluated,
    "planner": _planned,
    "datasets": _collected,
    "plots": _plotted,
    "benchmark": _benchmarked,
}
"""What each tool of :data:`DOWNSTREAM` must have made of the new task: its own metrics (the
headline ``return_median``, ``break_rate``), never another task's."""

XFAIL: dict[str, str] = {}
"""The tools of :data:`DOWNSTREAM` that do not work on a new task yet, each with a line of what
it prints when it fails today. Such a tool must fail with that line (any other failure fails);
once it works, its test fails until its entry here is removed. Empty it as the tools become
task-agnostic."""


# --- the scratch copy ---------------------------------------------------------------------


def _files(root: Path) -> list[str]:
    """The checkout's files as a developer has them: tracked (as in the working tree) and
    untracked but not ignored."""
    out = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=root,
        capture_output=True,
        check=True,
    ).stdout.decode()
    return sorted({f for f in out.split("\0") if f and (root / f).is_file() and not (root / f).is_symlink()})


def changed_files(original: Path, copy: Path, files: list[str]) -> set[str]:
    """The files in which ``copy`` differs from ``original`` (``files``, its listing): changed,
    added or removed."""
    listed = set(files)
    out = {f for f in files if not (copy / f).is_file() or not filecmp.cmp(original / f, copy / f, shallow=False)}
    for p in copy.rglob("*"):
        rel = p.relative_to(copy).as_posix()
        if p.is_file() and rel not in listed:
            out.add(rel)
    return out


def _ours(folder: str, names: list[str]) -> set[str]:
    """Of a target folder's entries, the checkout crate's own (its library, tests, benches and
    examples): the copy compiles its own; only the dependencies are worth copying."""
    mine = {n for n in names if n.startswith(("skimmer-", "libskimmer-"))}
    if Path(folder).name == "deps":  # and the executables: the crate's tests, benches, examples
        mine |= {n for n in names if "." not in n}
    return mine


def seed_target(source: Path, target: Path) -> None:
    """Copies the compiled dependencies of the checkout's target folder ``source`` (both
    profiles: the release build of the extension, the test profile of ``cargo test``) into
    ``target``; what is missing is compiled there."""
    for profile in ("release", "debug"):
        for sub in ("deps", "build", ".fingerprint"):
            if (source / profile / sub).is_dir():
                shutil.copytree(source / profile / sub, target / profile / sub, symlinks=True, ignore=_ours)


def _tool(name: str) -> Optional[str]:
    here = Path(sys.executable).with_name(name)
    return str(here) if here.exists() else shutil.which(name)


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def _tail(r: subprocess.CompletedProcess[str], n: int = 4000) -> str:
    return f"exit {r.returncode}\n--- stdout\n{r.stdout[-n:]}\n--- stderr\n{r.stderr[-n:]}"


@dataclass
class Scratch:
    """The scratch copy with the new task, built."""

    repo: Path
    target: Path
    files: list[str]
    diff: set[str]
    env: dict[str, str]
    cargo: str
    times: dict[str, float] = field(default_factory=dict)

    def python(self, args: list[str], timeout: float = 600) -> subprocess.CompletedProcess[str]:
        """``args`` run by this interpreter in the copy, importing the copy's packages."""
        return _run([sys.executable, *args], self.repo, self.env, timeout)


def _snapshot(root: Path) -> dict[str, int]:
    """What a scratch build could change in the checkout and must not: its built extension and
    the fingerprints of its crate in its target folder (their modification times). The tools
    write into the copy: the test checks that their modules are the copy's."""
    return {
        str(p): p.stat().st_mtime_ns
        for p in [*root.glob("python/skimmer/_core*"), *root.glob("target/*/.fingerprint/skimmer-*/*")]
        if p.is_file()
    }


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Scratch]:
    cargo, maturin = _tool("cargo"), _tool("maturin")
    if cargo is None or maturin is None or not (ROOT / ".git").exists():
        pytest.skip("needs a git checkout, cargo and maturin (make test's .venv)")
    before = _snapshot(ROOT)
    base = tmp_path_factory.mktemp("add_a_task")
    repo, target, wheels = base / "repo", base / "target", base / "wheels"
    times: dict[str, float] = {}

    t0 = time.perf_counter()
    files = _files(ROOT)
    for f in files:
        (repo / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, repo / f)
    times["copy"] = time.perf_counter() - t0

    # The recipe, step by step.
    skim = (repo / "src/env/tasks/skim.rs").read_text()
    (repo / "src/env/tasks/hover.rs").write_text(hover_rs(skim))  # 1. the task's file: skim.rs, edited
    (repo / "envs/hover.toml").write_text(HOVER_TOML)  # 2. its config
    mod = repo / "src/env/tasks/mod.rs"  # 3. its registration
    text = mod.read_text()
    assert text.count(TASKS_LINE) == 1, f"the recipe's line {TASKS_LINE!r} is not in src/env/tasks/mod.rs"
    mod.write_text(text.replace(TASKS_LINE, "tasks! { takeoff::Takeoff, skim::Skim, hover::Hover }"))
    diff = changed_files(ROOT, repo, files)

    # The checkout's own target folder (CARGO_TARGET_DIR or a config may move it), for its deps.
    meta = subprocess.run(
        [cargo, "metadata", "--format-version", "1", "--no-deps", "--offline"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    t0 = time.perf_counter()
    seed_target(Path(json.loads(meta.stdout)["target_directory"]), target)
    times["seed target"] = time.perf_counter() - t0

    env = {**os.environ, "CARGO_TARGET_DIR": str(target)}
    t0 = time.perf_counter()
    r = _run([maturin, "build", "--release", "--locked", "-i", sys.executable, "--out", str(wheels)], repo, env, 1200)
    times["maturin build"] = time.perf_counter() - t0
    assert r.returncode == 0, _tail(r)
    (wheel,) = wheels.glob("*.whl")
    with zipfile.ZipFile(wheel) as z:
        (ext,) = [n for n in z.namelist() if n.startswith("skimmer/_core") and n.endswith(".so")]
        (repo / "python" / ext).write_bytes(z.read(ext))

    py_env = {
        **env,
        "PYTHONPATH": os.pathsep.join([str(repo / "python"), str(repo)]),
        "MPLBACKEND": "Agg",
        "SDL_VIDEODRIVER": "dummy",
        "MINARI_DATASETS_PATH": str(repo / "runs" / "datasets"),
    }
    py_env.pop("PYTHONHOME", None)
    s = Scratch(repo, target, files, diff, py_env, cargo, times)
    try:
        yield s
    finally:
        print("\nadding a task, seconds:", {k: round(v, 1) for k, v in s.times.items()})
        shutil.rmtree(target, ignore_errors=True)  # ~1 GB of copied dependencies
        after = _snapshot(ROOT)
        assert after == before, "the scratch build changed the checkout"


def test_the_recipe_touches_three_files(scratch: Scratch) -> None:
    assert scratch.diff == RECIPE_FILES, sorted(scratch.diff)


CHECKS = textwrap.dedent(
    """
    import json, math, sys
    from pathlib import Path

    import gymnasium as gym
    import numpy as np
    from gymnasium.utils.env_checker import check_env

    import skimmer
    import train
    from skimmer.rollout import rollout

    ID, repo = sys.argv[1], Path(sys.argv[2]).resolve()
    for module in (skimmer, train):
        assert Path(module.__file__).resolve().is_relative_to(repo), module.__file__
    assert Path(skimmer._core.__file__).resolve().parent == repo / "python" / "skimmer"

    spec = {t["id"]: t for t in skimmer.tasks()}[ID]
    assert (spec["name"], spec["task"], spec["level"], spec["survival"]) == ("hover", "hover", False, False), spec
    assert skimmer.nominal()["hover"] == ID and skimmer.task_of(ID) == "hover"

    env = gym.make(ID)
    check_env(env.unwrapped)
    obs, info = env.reset(seed=0)
    h_cost, e_cost, penalty = (env.unwrapped.config["hover"][k] for k in ("height_cost", "energy_cost", "break_penalty"))
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        # the new task's reward, not another's: from the height y / H and the effort
        u = min(abs(info["y"] / env.unwrapped.constants["H"]), 1e6)
        want = -h_cost * u**2 - e_cost * info["effort"] - penalty * (info["breaks"] > 0)
        assert math.isclose(reward, want, rel_tol=1e-9, abs_tol=1e-12), (reward, want, info)
        if terminated or truncated:
            break
    env.close()

    vec = skimmer.make_vec(ID, 4)
    obs, _ = vec.reset(seed=0)
    for _ in range(5):
        obs, rewards, terminated, truncated, _ = vec.step(vec.action_space.sample())
        assert obs.shape == (4, 4) and np.isfinite(rewards).all()
    vec.close()

    rng = np.random.default_rng(0)
    ep = rollout(ID, lambda o: rng.uniform(-1, 1, (len(o), 2)).astype(np.float32), episodes=8, seed=0)
    assert len(ep.ret) == 8 and np.isfinite(ep.ret).all() and (ep.ret < 0).all(), ep.ret
    print(json.dumps({"metrics": spec["metrics"], "arguments": spec["arguments"], "returns": ep.ret.tolist()}))
    """
)


def test_the_new_task_works_in_python(scratch: Scratch) -> None:
    """The registry, gymnasium.make, gymnasium's env checker, the vector env and the rollout."""
    t0 = time.perf_counter()
    r = scratch.python(["-c", CHECKS, ID, str(scratch.repo)])
    scratch.times["python checks"] = time.perf_counter() - t0
    assert r.returncode == 0, _tail(r)
    got = json.loads(r.stdout.strip().splitlines()[-1])
    metrics = got["metrics"]
    assert [m["name"] for m in metrics] == HOVER_METRICS
    assert [m["name"] for m in metrics if m["headline"]] == ["return_median"]
    args = got["arguments"]
    assert [a["key"] for a in args] == HOVER_KEYS
    assert all(a["meaning"] for a in args)
    assert {a["key"]: a["default"] for a in args}["height_cost"] == 1.0


def test_the_core_checks_every_registered_task(scratch: Scratch) -> None:
    """The recipe's promises on the Rust side: metrics and argument meanings (tests/tasks.rs),
    finite rewards on every restorable state (check_rewards_finite, tests/fuzz_corpus.rs)."""
    t0 = time.perf_counter()
    r = _run(
        [scratch.cargo, "test", "--locked", "-q", "--test", "tasks", "--test", "fuzz_corpus"],
        scratch.repo,
        scratch.env,
        1200,
    )
    scratch.times["cargo test"] = time.perf_counter() - t0
    assert r.returncode == 0, _tail(r)


@pytest.mark.parametrize("tool", list(DOWNSTREAM))
def test_a_downstream_tool_runs_on_the_new_task(scratch: Scratch, tool: str) -> None:
    out = scratch.repo / "runs" / "add_a_task" / tool
    out.mkdir(parents=True)
    (out / "suite.json").write_text(json.dumps(BENCH_SUITE))
    t0 = time.perf_counter()
    r = scratch.python(["-m", *(a.format(out=out) for a in DOWNSTREAM[tool])])
    scratch.times[tool] = time.perf_counter() - t0
    expected = XFAIL.get(tool)
    if expected is None:
        assert r.returncode == 0, _tail(r)
        OUTCOMES[tool](out, r.stdout)
        return
    assert r.returncode != 0, f"{tool} works on a new task now: remove it from XFAIL"
    assert expected in r.stdout + r.stderr, f"{tool} fails otherwise than XFAIL says:\n{_tail(r)}"
    pytest.xfail(f"{tool}: {expected}")
