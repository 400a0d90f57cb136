"""``pip install skimmer-gym`` without a Rust toolchain: the abi3 wheel of ``make wheel`` in clean venvs.

The wheel (``$SKIMMER_WHEEL``, else the newest ``dist/skimmer_gym-*-abi3-*.whl`` if it is newer
than the sources) goes into a fresh ``python -m venv`` in a temporary folder with pip, as a user
installs it, with numpy and gymnasium at the lock's versions (``uv export`` of ``uv.lock`` as pip's
constraints), and is used there from a temporary working folder: PATH is the venv's ``bin`` and
``/usr/bin:/bin`` (no cargo, rustc or maturin on it), no CARGO_HOME, RUSTUP_HOME, PYTHONPATH or user
site, and nothing of this checkout on ``sys.path``. There it makes both envs, passes gymnasium's
``check_env``, steps a ``skimmer.make_vec`` batch, pickles an env (the copy steps identically) and
runs ``skimmer.simulate``. Then each extra is installed alone into a venv of its own (by uv, the
lock's versions as constraints, from the cache ``make test`` filled) and what its documented
commands import is imported there; the ``zoo`` extra trains a config of ``train/configs/`` with
``rl_zoo3.train`` from a folder that holds only that file, and ``train.evaluate`` evaluates the
result. The sdist next to the wheel holds what a build from source needs.

``make wheel-test`` (part of ``make test``) builds the wheel and runs this with
``SKIMMER_REQUIRE_WHEEL=1`` and ``SKIMMER_UV`` (the pinned uv); elsewhere the tests skip when there
is no wheel newer than the sources, or no uv.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path
from typing import Callable, Iterator, Optional

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
REQUIRE = os.environ.get("SKIMMER_REQUIRE_WHEEL") == "1"
# The extras of pyproject.toml; the wheel provides each, and each resolves from it.
EXTRAS = tuple(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])
# The extras the README and the docs pages tell to install (`pip install "skimmer-gym[rllib]"`, …).
_DOC_TEXT = "\n".join(p.read_text() for p in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))])
README_EXTRAS = {e for m in re.findall(r"skimmer-gym\[([\w,-]+)\]", _DOC_TEXT) for e in m.split(",")}
DIST = "skimmer_gym"  # the distribution's name (skimmer-gym) as wheel and sdist file names spell it
RUST_TOOLS = ("cargo", "rustc", "rustup", "maturin")
# What a build from the sdist reads, besides src/ (the Rust core embeds envs/*.toml).
SDIST_NEEDS = (
    "pyproject.toml",
    "Cargo.toml",
    "Cargo.lock",
    "src/lib.rs",
    "python/skimmer/__init__.py",
    "python/skimmer/_core.pyi",
    "python/skimmer/py.typed",
    "README.md",
    "LICENSE",
)


def _sources() -> Iterator[Path]:
    """The files the wheel is built from (those of the Makefile's ``dist/.built`` rule)."""
    for name in ("Cargo.toml", "Cargo.lock", "pyproject.toml", "README.md", "LICENSE"):
        yield ROOT / name
    for top in ("src", "envs", "python"):
        for p in (ROOT / top).rglob("*"):
            if p.is_file() and p.suffix not in (".pyc", ".so") and "__pycache__" not in p.parts:
                yield p


def find_wheel() -> Optional[Path]:
    """``$SKIMMER_WHEEL``, or the newest wheel in ``dist/`` if no source is newer; else None."""
    given = os.environ.get("SKIMMER_WHEEL")
    if given:
        return Path(given).resolve()
    wheels = sorted((ROOT / "dist").glob(f"{DIST}-*-abi3-*.whl"), key=lambda p: p.stat().st_mtime)
    if not wheels:
        return None
    newest = max(p.stat().st_mtime for p in _sources() if p.exists())
    return wheels[-1] if wheels[-1].stat().st_mtime >= newest else None


@pytest.fixture(scope="module")
def wheel() -> Path:
    w = find_wheel()
    if w is None:
        msg = "no wheel in dist/ newer than the sources: run `make wheel` (or `make wheel-test`)"
        if REQUIRE:
            pytest.fail(msg)
        pytest.skip(msg)
    assert w.is_file(), w
    return w


def clean_env(venv: Path) -> dict[str, str]:
    """An environment with the venv first on PATH and no Rust toolchain, Python path or user site.

    Only pip's and uv's settings (index, certificates, proxies, uv's cache) and the locale come from ours."""
    keep = (
        "HOME",
        "LANG",
        "LC_ALL",
        "TMPDIR",
        "SSL_CERT_FILE",
        "SSL_CERT_DIR",
        "REQUESTS_CA_BUNDLE",
        "http_proxy",
        "https_proxy",
        "no_proxy",
        "HTTP_PROXY",
        "HTTPS_PROXY",
        "NO_PROXY",
    )
    env = {k: v for k, v in os.environ.items() if k in keep or k.startswith("PIP_") or k == "UV_CACHE_DIR"}
    system = [d for d in ("/usr/bin", "/bin") if not any((Path(d) / t).exists() for t in RUST_TOOLS)]
    env.update(
        PATH=os.pathsep.join([str(venv / "bin"), *system]),
        VIRTUAL_ENV=str(venv),
        PYTHONNOUSERSITE="1",
        PIP_DISABLE_PIP_VERSION_CHECK="1",
        PIP_NO_INPUT="1",
    )
    return env


def run(args: list[str], env: dict[str, str], cwd: Path, timeout: float = 600, stderr: bool = False) -> str:
    """Runs ``args``; its stdout (and stderr after it, if asked), or a failure with the output."""
    p = subprocess.run(args, env=env, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        pytest.fail(f"{' '.join(args)} failed ({p.returncode}):\n{p.stdout[-4000:]}\n{p.stderr[-4000:]}")
    return p.stdout + (p.stderr if stderr else "")


class Venv:
    def __init__(self, path: Path, cwd: Path) -> None:
        self.path, self.cwd = path, cwd
        self.python = path / "bin" / "python"
        self.env = clean_env(path)

    def run(self, *args: str, timeout: float = 600, stderr: bool = False) -> str:
        return run([str(self.python), *args], self.env, self.cwd, timeout, stderr)


def uv() -> str:
    """The uv that ``make test`` pinned (``$SKIMMER_UV``), else one on PATH; skip or fail without."""
    found = os.environ.get("SKIMMER_UV") or shutil.which("uv")
    if not found:
        if REQUIRE:
            pytest.fail("SKIMMER_REQUIRE_WHEEL=1 but no uv: set SKIMMER_UV (make wheel-test does)")
        pytest.skip("no uv to install the extras with the lock's versions")
    return found


def locked_constraints(path: Path, *selection: str) -> Path:
    """The versions uv.lock gives ``selection`` (``uv export`` arguments), as pip/uv constraints."""
    args = [uv(), "export", "--frozen", "--no-hashes", "--no-emit-project", "--no-header", "-q", *selection]
    path.write_text(subprocess.run(args, cwd=ROOT, check=True, capture_output=True, text=True).stdout)
    return path


@pytest.fixture(scope="module")
def constraints(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Constraints per lock fork: ``dev`` (.venv's: every extra but rllib) and ``rllib`` (.venv-rllib's)."""
    base = tmp_path_factory.mktemp("lock")
    return {
        "dev": locked_constraints(base / "dev.txt", "--all-extras", "--no-extra", "rllib"),
        "rllib": locked_constraints(base / "rllib.txt", "--no-dev", "--extra", "rllib", "--extra", "test"),
    }


def base_python() -> str:
    """The interpreter the clean venvs are made of (not ours: ours may be a venv with skimmer in it)."""
    return str(getattr(sys, "_base_executable", sys.executable))


@pytest.fixture(scope="module")
def venv(wheel: Path, constraints: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Venv:
    """A fresh venv with the wheel (and numpy, gymnasium) installed by pip, used from an empty folder."""
    base = tmp_path_factory.mktemp("clean")
    (base / "work").mkdir()
    subprocess.run(
        [base_python(), "-m", "venv", str(base / "venv")], check=True, cwd=base, env=clean_env(base / "venv")
    )
    v = Venv(base / "venv", base / "work")
    v.run("-m", "pip", "install", "-q", "--only-binary", ":all:", "-c", str(constraints["dev"]), str(wheel))
    return v


# --- the files ---------------------------------------------------------------------------------
def wheel_metadata(wheel: Path) -> str:
    with zipfile.ZipFile(wheel) as z:
        return z.read(next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))).decode()


def wheel_extras(wheel: Path) -> dict[str, set[str]]:
    """``{extra: {project names it requires}}`` from the wheel's METADATA."""
    meta = wheel_metadata(wheel)
    out: dict[str, set[str]] = {e: set() for e in re.findall(r"^Provides-Extra: (\S+)$", meta, re.M)}
    for req, extra in re.findall(r"^Requires-Dist: ([^;\n]+);.*extra == '([^']+)'", meta, re.M):
        out[extra].add(re.split(r"[\[<>=!~ (]", req.strip(), maxsplit=1)[0].lower().replace("_", "-"))
    return out


def test_wheel_is_abi3_for_python_3_9_up_with_the_extras(wheel: Path) -> None:
    tags = wheel.name[: -len(".whl")].split("-")[-3:]
    assert tags[:2] == ["cp39", "abi3"], wheel.name  # one wheel for every CPython >= 3.9
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
    assert "skimmer/_core.abi3.so" in names and "skimmer/py.typed" in names and "skimmer/_core.pyi" in names
    assert not [n for n in names if n.startswith(("train/", "tests/", "results/", "src/"))]
    meta = wheel_metadata(wheel)
    assert re.search(r"^Requires-Python: >=3\.9$", meta, re.M), meta
    provided = set(wheel_extras(wheel))
    assert provided == set(EXTRAS), f"the wheel's extras {sorted(provided)} are not pyproject.toml's: stale wheel?"
    assert {"sb3", "plot", "rllib", "test", "zoo"} <= README_EXTRAS <= provided, README_EXTRAS


def test_wheel_metadata_names_the_free_distribution_with_what_a_user_looks_for(wheel: Path) -> None:
    """The name (``skimmer-gym``: the index's ``skimmer`` is another project), the readme as long
    description, authors, URLs, classifiers and the license file inside the wheel."""
    meta = wheel_metadata(wheel)
    head, _, body = meta.partition("\n\n")
    assert re.search(r"^Name: skimmer-gym$", head, re.M), head
    assert re.search(r"^License-Expression: MIT$", head, re.M), head
    assert re.search(r"^License-File: LICENSE$", head, re.M), head
    assert re.search(r"^Author: .+", head, re.M), head
    assert re.search(r"^Project-URL: Paper, https://doi\.org/10\.1242/jeb\.127829$", head, re.M), head
    assert re.search(r"^Description-Content-Type: text/markdown", head, re.M), head
    assert len(re.findall(r"^Classifier: ", head, re.M)) >= 5, head
    assert body.lstrip().startswith("# skimmer"), body[:200]  # README.md
    with zipfile.ZipFile(wheel) as z:
        licenses = [n for n in z.namelist() if n.endswith("/LICENSE") and ".dist-info/" in n]
        assert licenses and "MIT License" in z.read(licenses[0]).decode()


def test_sdist_has_what_a_build_needs(wheel: Path) -> None:
    sdists = sorted(wheel.parent.glob(f"{DIST}-*.tar.gz"))
    if not sdists:
        if REQUIRE:
            pytest.fail(f"no sdist next to {wheel}")
        pytest.skip(f"no sdist next to {wheel}")
    with tarfile.open(sdists[-1]) as t:
        names = {n.split("/", 1)[1] for n in t.getnames() if "/" in n}
    embedded = set()  # the files the Rust core embeds (include_str!)
    for rs in (ROOT / "src").rglob("*.rs"):
        for rel in re.findall(r'include_(?:str|bytes)!\("([^"]+)"\)', rs.read_text()):
            embedded.add(os.path.relpath(os.path.normpath(rs.parent / rel), ROOT))
    assert embedded and {"envs/beetle.toml"} <= embedded
    missing = sorted(
        (set(SDIST_NEEDS) | embedded | {str(p.relative_to(ROOT)) for p in (ROOT / "src").rglob("*.rs")}) - names
    )
    assert not missing, missing
    assert not [n for n in names if n.startswith("results/")]  # trained models and videos stay out


# --- the clean venv ----------------------------------------------------------------------------
SMOKE = r"""
import os, pickle, sys, sysconfig, warnings
import numpy as np
import gymnasium as gym
from gymnasium.utils.env_checker import check_env

root = os.path.realpath(sys.argv[1])
import skimmer
site = os.path.realpath(sysconfig.get_paths()["platlib"])
assert os.path.realpath(skimmer.__file__).startswith(site + os.sep), (skimmer.__file__, site)
assert not [p for p in sys.path if p and os.path.realpath(p).startswith(root)], sys.path
assert os.path.realpath(os.getcwd()) != root

out = {"skimmer": skimmer.__file__, "gymnasium": gym.__version__, "numpy": np.__version__}
for env_id in ("skimmer/Takeoff-v1", "skimmer/Skim-v1"):
    # check_env's render check opens every render mode, "human" too: a pygame window (the `human`
    # extra); the core install renders rgb_array frames (pure numpy), checked below
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(gym.make(env_id).unwrapped, skip_render_check=True)
    checker = [str(w.message) for w in caught if "gymnasium" in w.filename]
    assert not checker, checker
    frames = gym.make(env_id, render_mode="rgb_array")
    frames.reset(seed=0)
    frame = frames.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3, frame.shape
    env = gym.make(env_id)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs), obs
    a = np.array([0.5, -0.5], dtype=np.float32)
    env.step(a)
    copy = pickle.loads(pickle.dumps(env))
    s1, s2 = env.step(a), copy.step(a)
    assert np.array_equal(s1[0], s2[0]) and s1[1:4] == s2[1:4], (s1, s2)
    env.close(); copy.close()

    vec = skimmer.make_vec(env_id, 8, seed=0, threads=2)
    obs, _ = vec.reset()
    assert obs.shape == (8,) + vec.single_observation_space.shape, obs.shape
    total = np.zeros(8)
    for _ in range(50):
        obs, rew, term, trunc, _ = vec.step(np.tile(a, (8, 1)))
        total += rew
    assert np.all(np.isfinite(total)) and obs.dtype == np.float32
    vec.close()
    out[env_id] = float(total.mean())

res = skimmer.simulate(4.0, 0.0, 20)
out["simulate"] = sorted(res)[:8] if isinstance(res, dict) else type(res).__name__
import json
print(json.dumps(out))
"""


def test_clean_venv_has_no_rust_and_no_checkout(venv: Venv) -> None:
    for tool in RUST_TOOLS:
        assert shutil.which(tool, path=venv.env["PATH"]) is None, tool
    for var in ("CARGO_HOME", "RUSTUP_HOME", "PYTHONPATH", "PYTHONHOME"):
        assert var not in venv.env, var
    frozen = venv.run("-m", "pip", "freeze", "--all")
    assert re.search(r"^skimmer-gym @ file://\S+\.whl", frozen, re.M), frozen  # from the wheel, not editable
    assert not re.search(r"^(maturin|stable.baselines3|torch|ray)==", frozen, re.M | re.I), frozen


def test_installed_wheel_makes_checks_steps_pickles_and_simulates(venv: Venv) -> None:
    out = json.loads(venv.run("-c", SMOKE, str(ROOT)).strip().splitlines()[-1])
    assert Path(out["skimmer"]).resolve().is_relative_to(venv.path.resolve()), out
    assert all(isinstance(out[k], float) for k in ("skimmer/Takeoff-v1", "skimmer/Skim-v1")), out
    assert out["simulate"], out


# --- each extra alone, at the lock's versions ------------------------------------------------------
# What each extra's documented commands import (docs/training.md, "Installing the package"): the
# ``train.*`` tools run from a checkout (the repository root as the working folder, so ``train``
# imports from it and ``skimmer`` from the wheel). Every extra of pyproject.toml has an entry.
EXTRA_IMPORTS = {
    "sb3": ("skimmer.sb3", "train.train", "train.evaluate"),
    "plot": ("skimmer.figures", "skimmer.tools.demo", "matplotlib.pyplot", "moviepy"),
    "rllib": ("skimmer.rllib", "train.rllib_train", "ray.rllib", "train.evaluate"),
    "test": ("pytest", "pytest_timeout", "hypothesis", "scipy.integrate", "pygame", "minari", "yaml"),
    "human": ("pygame", "skimmer.render.window"),
    "minari": ("train.datasets", "minari", "h5py", "train.evaluate"),
    "zoo": ("rl_zoo3.train", "rl_zoo3.enjoy", "train.evaluate", "skimmer.sb3"),
    "bench": (
        "train.benchmark",
        "train.benchmark.stats",
        "train.benchmark.run",
        "rliable.library",
        "sb3_contrib",
        "tqdm",
    ),
    # --lib sbx of train.train / train.evaluate (and benches/learner_fps.py): sbx-rl's JAX stack and SB3
    "sbx": (
        "sbx",
        "jax",
        "jaxlib",
        "flax.linen",
        "optax",
        "tensorflow_probability.substrates.jax",
        "skimmer.learners",
        "train.train",
        "train.evaluate",
        "skimmer.sb3",
    ),
}
# the lock's fork each extra installs from (rllib conflicts with the dev group: uv.lock resolves it apart)
FORK = {"rllib": "rllib"}

IMPORTS = r"""
import importlib, os, sys, sysconfig
import skimmer
site = os.path.realpath(sysconfig.get_paths()["platlib"])
assert os.path.realpath(skimmer.__file__).startswith(site + os.sep), (skimmer.__file__, site)
for name in sys.argv[1:]:
    importlib.import_module(name)
print("imported", len(sys.argv) - 1)
"""


def test_every_extra_has_its_imports_listed() -> None:
    assert set(EXTRA_IMPORTS) == set(EXTRAS), sorted(set(EXTRAS) ^ set(EXTRA_IMPORTS))


@pytest.fixture(scope="module")
def extra_venvs(
    wheel: Path, constraints: dict[str, Path], tmp_path_factory: pytest.TempPathFactory
) -> Callable[[str], Venv]:
    """``extra -> a fresh venv with <wheel>[extra] installed by uv at the lock's versions`` (made once per extra)."""
    made: dict[str, Venv] = {}

    def make(extra: str) -> Venv:
        if extra not in made:
            base = tmp_path_factory.mktemp(f"extra-{extra}")
            (base / "work").mkdir()
            v = Venv(base / "venv", base / "work")
            run([uv(), "venv", "-q", "--python", base_python(), str(v.path)], v.env, base)
            pins = str(constraints[FORK.get(extra, "dev")])
            run([uv(), "pip", "install", "-q", "--python", str(v.python), "-c", pins, f"{wheel}[{extra}]"], v.env, base)
            made[extra] = v
        return made[extra]

    return make


@pytest.mark.parametrize("extra", sorted(EXTRA_IMPORTS))
def test_each_extra_alone_brings_what_its_commands_import(
    extra_venvs: Callable[[str], Venv], tmp_path: Path, extra: str
) -> None:
    v = extra_venvs(extra)
    env = {**v.env, "MPLBACKEND": "Agg", "SDL_VIDEODRIVER": "dummy"}
    out = run([str(v.python), "-c", IMPORTS, *EXTRA_IMPORTS[extra]], env, ROOT)
    assert out.strip().splitlines()[-1] == f"imported {len(EXTRA_IMPORTS[extra])}", out
    frozen = run([uv(), "pip", "freeze", "--python", str(v.python)], v.env, tmp_path)
    assert re.search(r"^skimmer-gym @ file://\S+\.whl", frozen, re.M), frozen


def test_zoo_extra_trains_a_config_with_only_the_wheel_and_evaluates_it(
    extra_venvs: Callable[[str], Venv], tmp_path: Path
) -> None:
    """``rl_zoo3.train`` with the project's Takeoff PPO config, from a folder that holds only that
    file: its callback (``skimmer.sb3.ActionBiasInit``) comes from the wheel. Then the checkout's
    ``train.evaluate`` (the zoo extra brings its scipy) evaluates what rl-zoo3 saved."""
    (tmp_path / "only-the-config").mkdir()
    v = Venv(extra_venvs("zoo").path, tmp_path / "only-the-config")
    config = v.cwd / "takeoff_ppo.yml"
    shutil.copy(ROOT / "train" / "configs" / "takeoff_ppo.yml", config)
    small = {"n_envs": 4, "n_steps": 64, "batch_size": 64, "n_epochs": 1}
    train = ["-m", "rl_zoo3.train", "--algo", "ppo", "--env", "skimmer/Takeoff-v1", "--gym-packages", "skimmer"]
    v.run(
        *train,
        *("-conf", config.name, "-n", "512", "--seed", "0", "--num-threads", "1", "--device", "cpu"),
        *("--eval-freq", "-1", "-f", "logs", "--verbose", "0", "--hyperparams"),
        *[f"{k}:{x}" for k, x in small.items()],
    )
    model = v.cwd / "logs" / "ppo" / "skimmer-Takeoff-v1_1" / "skimmer-Takeoff-v1.zip"
    assert model.is_file(), sorted(str(p.relative_to(v.cwd)) for p in v.cwd.rglob("*"))
    report = tmp_path / "eval.json"
    evaluate = ["-m", "train.evaluate", "--env", "skimmer/Takeoff-v1", "--policy", str(model), "--episodes", "8"]
    run([str(v.python), *evaluate, "--json", str(report)], v.env, ROOT)
    result = json.loads(report.read_text())
    assert result["episodes"] == 8 and 0.0 <= result["success_rate"] <= 1.0, result
