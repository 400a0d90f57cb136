"""``pip install skimmer`` without a Rust toolchain: the abi3 wheel of ``make wheel`` in a clean venv.

The wheel (``$SKIMMER_WHEEL``, else the newest ``dist/skimmer-*-abi3-*.whl`` if it is newer than
the sources) goes into a fresh ``python -m venv`` in a temporary folder, with ``numpy`` and
``gymnasium`` from the index, and is used there from a temporary working folder: PATH is the
venv's ``bin`` and ``/usr/bin:/bin`` (no cargo, rustc or maturin on it), no CARGO_HOME,
RUSTUP_HOME, PYTHONPATH or user site, and nothing of this checkout on ``sys.path``. There it makes
both envs, passes gymnasium's ``check_env``, steps a ``skimmer.make_vec`` batch, pickles an env
(the copy steps identically) and runs ``skimmer.simulate``. Each extra the README names resolves
from the wheel (``pip install --dry-run "<wheel>[extra]"``, nothing installed). The sdist next to
the wheel holds what a build from source needs.

``make wheel-test`` (part of ``make test``) builds the wheel and runs this with
``SKIMMER_REQUIRE_WHEEL=1``; elsewhere the tests skip when there is no wheel newer than the sources.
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
from typing import Iterator, Optional

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
REQUIRE = os.environ.get("SKIMMER_REQUIRE_WHEEL") == "1"
# The extras of pyproject.toml; the wheel provides each, and each resolves from it.
EXTRAS = tuple(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])
# The extras the README and the docs pages tell to install (`pip install "skimmer[rllib]"`, …).
_DOC_TEXT = "\n".join(p.read_text() for p in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))])
README_EXTRAS = {e for m in re.findall(r"skimmer\[([\w,-]+)\]", _DOC_TEXT) for e in m.split(",")}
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
)


def _sources() -> Iterator[Path]:
    """The files the wheel is built from (those of the Makefile's ``dist/.built`` rule)."""
    for name in ("Cargo.toml", "Cargo.lock", "pyproject.toml"):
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
    wheels = sorted((ROOT / "dist").glob("skimmer-*-abi3-*.whl"), key=lambda p: p.stat().st_mtime)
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

    Only pip's settings (index, certificates, proxies) and the locale come from ours."""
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
    env = {k: v for k, v in os.environ.items() if k in keep or k.startswith("PIP_")}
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


@pytest.fixture(scope="module")
def venv(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Venv:
    """A fresh venv with the wheel (and numpy, gymnasium) installed, used from an empty folder."""
    base = tmp_path_factory.mktemp("clean")
    (base / "work").mkdir()
    # the interpreter this venv is made of (not ours: ours may be a venv with skimmer in it)
    # --upgrade-deps: a current pip (its resolver is twice as fast as the one venv bundles in 3.11)
    subprocess.run(
        [getattr(sys, "_base_executable", sys.executable), "-m", "venv", "--upgrade-deps", str(base / "venv")],
        check=True,
        cwd=base,
        env=clean_env(base / "venv"),
    )
    v = Venv(base / "venv", base / "work")
    v.run("-m", "pip", "install", "-q", "--only-binary", ":all:", str(wheel))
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


def test_sdist_has_what_a_build_needs(wheel: Path) -> None:
    sdists = sorted(wheel.parent.glob("skimmer-*.tar.gz"))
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
for env_id in ("skimmer/Takeoff-v0", "skimmer/Skim-v0"):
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
    assert re.search(r"^skimmer @ file://\S+\.whl", frozen, re.M), frozen  # from the wheel, not editable
    assert not re.search(r"^(maturin|stable.baselines3|torch|ray)==", frozen, re.M | re.I), frozen


def test_installed_wheel_makes_checks_steps_pickles_and_simulates(venv: Venv) -> None:
    out = json.loads(venv.run("-c", SMOKE, str(ROOT)).strip().splitlines()[-1])
    assert Path(out["skimmer"]).resolve().is_relative_to(venv.path.resolve()), out
    assert all(isinstance(out[k], float) for k in ("skimmer/Takeoff-v0", "skimmer/Skim-v0")), out
    assert out["simulate"], out


def dry_run(venv: Venv, wheel: Path, extras: list[str]) -> tuple[bool, str]:
    """``pip install --dry-run "<wheel>[extras]"``: (resolved, pip's output). Sdists may be candidates
    (rliable's newer releases are sdists only); pip then builds their metadata, installs nothing."""
    args = [str(venv.python), "-m", "pip", "install", "--dry-run", "--use-feature=fast-deps"]
    p = subprocess.run(
        [*args, f"{wheel}[{','.join(extras)}]"], env=venv.env, cwd=venv.cwd, capture_output=True, text=True, timeout=900
    )
    return p.returncode == 0, p.stdout + p.stderr


def test_every_extra_resolves_from_the_wheel(venv: Venv, wheel: Path) -> None:
    """``pip install --dry-run "<wheel>[sb3,plot,…]"`` in the clean venv: all the wheel's extras at once
    (a set of versions that meets them all meets each one), nothing installed; each extra's
    requirements are in what pip would install. If they do not resolve together, each extra is
    tried alone, to name the ones that fail.

    ``fast-deps`` reads each candidate wheel's metadata by HTTP range requests instead of downloading
    it whole (an index without PEP 658 metadata would otherwise send torch's 500 MB wheel)."""
    extras = wheel_extras(wheel)
    ok, out = dry_run(venv, wheel, sorted(extras))
    if not ok:
        alone = {e: dry_run(venv, wheel, [e]) for e in sorted(extras)}
        failed = {e: o.strip().splitlines()[-3:] for e, (ok_e, o) in alone.items() if not ok_e}
        pytest.fail(f"the extras do not resolve together; alone, these fail: {failed or 'none'}\n{out[-3000:]}")
    assert "does not provide the extra" not in out, out[-2000:]
    would = next((ln for ln in out.splitlines() if ln.startswith("Would install")), "")
    names = {re.sub(r"-[^-]+$", "", w).lower().replace("_", "-") for w in would.split()[2:]}
    for extra, wanted in extras.items():
        assert wanted <= names, (extra, sorted(wanted - names), would)
