"""Minari datasets (train/datasets.py): a small round trip in a temporary MINARI_DATASETS_PATH."""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import warnings
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from packaging.requirements import Requirement

import skimmer
from never_done import NeverDone

minari = pytest.importorskip("minari")
pytest.importorskip("h5py")  # Minari's default (HDF5) storage

from train import dataset_metadata, datasets  # noqa: E402  (after the skips: it needs nothing of minari at import)

EPISODES = 3
INFO_KEYS = 23
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    return datasets.datasets_root()


def replay(env: Any, episode: Any, seed: int) -> None:
    """The episode's actions from reset(seed) give back its observations, rewards and ends bit for bit."""
    obs, info = env.reset(seed=seed)
    assert obs.tobytes() == episode.observations[0].tobytes()
    for t, a in enumerate(episode.actions):
        obs, reward, term, trunc, info = env.step(a)
        assert obs.dtype == np.float32 and obs.tobytes() == episode.observations[t + 1].tobytes(), t
        assert reward == episode.rewards[t] and term == episode.terminations[t] and trunc == episode.truncations[t]
        for k, v in info.items():
            assert episode.infos[k][t + 1] == v, (t, k)
    assert term or trunc


@pytest.mark.parametrize(("env_id", "kind"), [("skimmer/Takeoff-v1", "expert"), ("skimmer/Skim-v1", "random")])
def test_round_trip(root: Path, env_id: str, kind: str) -> None:
    pytest.importorskip("stable_baselines3")
    task = skimmer.task_of(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # Minari warns about anything it does not like (spaces, metadata)
        ds = datasets.collect(env_id, kind, EPISODES, seed=123, ref_scores=(-1.0, 1.0))
    assert ds.id == f"skimmer/{task}/{kind}-v0"
    assert (root / "skimmer" / task / f"{kind}-v0" / "data").is_dir()

    loaded = minari.load_dataset(ds.id)  # from MINARI_DATASETS_PATH
    assert loaded.total_episodes == EPISODES
    episodes = list(loaded.iterate_episodes())
    assert loaded.total_steps == sum(len(ep) for ep in episodes) > 0
    assert loaded.observation_space == skimmer.env.single_spaces()[0]
    assert loaded.action_space == skimmer.env.single_spaces()[1]
    meta = list(loaded.storage.get_episode_metadata(range(EPISODES)))
    assert [int(m["seed"]) for m in meta] == [123 + k for k in range(EPISODES)]
    for ep in episodes:
        n = len(ep)
        assert ep.observations.shape == (n + 1, 4) and ep.observations.dtype == np.float32
        assert ep.actions.shape == (n, 2) and ep.actions.dtype == np.float32
        assert np.all(np.abs(ep.actions) <= 1.0)
        assert ep.rewards.shape == (n,) and ep.rewards.dtype == np.float64
        assert ep.terminations.dtype == np.bool_ and ep.truncations.dtype == np.bool_
        assert ep.terminations[-1] or ep.truncations[-1]
        assert not (ep.terminations[:-1] | ep.truncations[:-1]).any()
        assert len(ep.infos) == INFO_KEYS  # the same keys at every step, from the reset on
        assert all(v.shape == (n + 1,) for v in ep.infos.values())
        assert ep.infos["beat"].dtype == np.int64 and ep.infos["success"].dtype == np.bool_
    md = loaded.storage.metadata
    assert md["ref_min_score"] == -1.0 and md["ref_max_score"] == 1.0
    # author: a set of names (Minari's type), the package's authors, not its name
    assert md["author"] == {"The skimmer developers"}
    # every requirement resolves on the package index (skimmer-gym is not there: the description
    # says how to install it) and is met here, so recover_environment() does not warn
    assert md["requirements"] == ["numpy>=1.23", "gymnasium>=1.0"]
    for req in map(Requirement, md["requirements"]):
        assert req.specifier.contains(importlib.metadata.version(req.name))
    assert "skimmer-gym is not on the package index" in md["description"]
    assert f"skimmer-gym {skimmer.__version__}" in md["description"]
    # the algorithm's name holds no path of this machine; the expert's model file is named in the
    # description by its place in the repository and its hash
    assert str(ROOT) not in md["algorithm_name"] and "/" not in md["algorithm_name"]
    assert str(ROOT) not in md["description"]
    if kind == "expert":
        assert md["algorithm_name"] == "expert: PPO (stable-baselines3), deterministic"
        model = ROOT / "results" / f"{task}_ppo" / "best_model.zip"
        digest = hashlib.sha256(model.read_bytes()).hexdigest()
        assert f"model results/{task}_ppo/best_model.zip (sha256 {digest})" in md["description"]

    # the env comes back: same id and kwargs as a fresh gymnasium.make, and the same dynamics
    env = loaded.recover_environment()
    fresh = gymnasium.make(env_id)
    assert env.spec is not None and fresh.spec is not None
    assert env.spec.id == fresh.spec.id == env_id and env.spec.kwargs == fresh.spec.kwargs == {"task": task}
    assert env.spec == fresh.spec
    assert loaded.recover_environment(eval_env=True).spec == fresh.spec
    assert isinstance(env.unwrapped, skimmer.SkimmerEnv)
    a = np.array([0.5, -0.25], dtype=np.float32)
    for e in (env, fresh):
        e.reset(seed=7)
    for _ in range(5):
        r1, r2 = env.step(a), fresh.step(a)
        assert r1[0].tobytes() == r2[0].tobytes() and r1[1:] == r2[1:]
    for ep, m in zip(episodes, meta):
        replay(env, ep, int(m["seed"]))


def test_metadata_comes_from_the_package(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """author, code_permalink and requirements are the installed package's; a code URL in
    pyproject.toml's [project.urls] becomes the permalink."""
    md = dataset_metadata.metadata()
    assert md == {"author": {"The skimmer developers"}, "code_permalink": None, "requirements": md["requirements"]}
    assert all(";" not in r for r in md["requirements"])  # markers and extras left out
    real = importlib.metadata.metadata

    def with_repo(dist: str) -> Any:
        m = real(dist)
        m["Project-URL"] = "Repository, https://example.org/skimmer"
        return m

    monkeypatch.setattr(importlib.metadata, "metadata", with_repo)
    assert dataset_metadata.metadata()["code_permalink"] == "https://example.org/skimmer"
    outside = tmp_path / "somewhere" / "model.zip"
    outside.parent.mkdir()
    outside.write_bytes(b"weights")
    assert dataset_metadata.model_note(outside) == f"model model.zip (sha256 {hashlib.sha256(b'weights').hexdigest()})"


def test_config_overrides_travel_with_the_dataset(root: Path) -> None:
    ds = datasets.collect(
        "skimmer/Takeoff-v1", "medium", 2, env_kwargs={"horizon": 7, "n_legs": 2}, ref_scores=(0.0, 1.0)
    )
    env = minari.load_dataset(ds.id).recover_environment()
    assert env.spec is not None and env.spec.kwargs == {"task": "takeoff", "horizon": 7, "n_legs": 2}
    assert env.unwrapped.config["takeoff"]["horizon"] == 7
    for ep, m in zip(ds.iterate_episodes(), ds.storage.get_episode_metadata(range(2))):
        assert len(ep) <= 7
        replay(env, ep, int(m["seed"]))


def test_deterministic_and_refuses_to_overwrite(root: Path) -> None:
    first = datasets.collect("skimmer/Skim-v1", "random", 5, ref_scores=(0.0, 1.0))
    a = [ep.actions.tobytes() + ep.observations.tobytes() for ep in first.iterate_episodes()]
    with pytest.raises(FileExistsError, match="--force"):
        datasets.collect("skimmer/Skim-v1", "random", 5, ref_scores=(0.0, 1.0))
    again = datasets.collect("skimmer/Skim-v1", "random", 5, ref_scores=(0.0, 1.0), force=True)
    assert [ep.actions.tobytes() + ep.observations.tobytes() for ep in again.iterate_episodes()] == a
    # written a few episodes at a time: the same dataset (episodes, seeds, per-episode statistics)
    from skimmer import controllers

    env = gymnasium.make("skimmer/Skim-v1")
    pol = controllers.make("random", "skimmer/Skim-v1", seed=datasets.DATASET_SEED)
    seeds = [datasets.DATASET_SEED + k for k in range(5)]
    chunked = datasets.write_dataset(
        "skimmer/test/chunked-v0",
        (datasets.record_episode(env, pol, s, k) for k, s in enumerate(seeds)),
        env,
        chunk=2,
        algorithm_name="random",
        author="test",
        description="chunked",
    )
    assert chunked.total_episodes == 5 and chunked.total_steps == first.total_steps
    assert [ep.actions.tobytes() + ep.observations.tobytes() for ep in chunked.iterate_episodes()] == a
    meta = [dict(m) for m in first.storage.get_episode_metadata(range(5))]
    assert [dict(m) for m in chunked.storage.get_episode_metadata(range(5))] == meta
    assert [int(m["seed"]) for m in meta] == seeds and all("rewards_sum" in m for m in meta)


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the collector's own temp dir
def test_same_data_as_minari_data_collector(root: Path) -> None:
    """record_episode writes what minari.DataCollector(record_infos=True) writes (which needs jax)."""
    pytest.importorskip("jax")
    from skimmer import controllers

    env_id = "skimmer/Skim-v1"
    pol = controllers.make("random", env_id, seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # e.g. "Observation is not in observation space", info shape checks
        collector = minari.DataCollector(gymnasium.make(env_id), record_infos=True)
        for k in range(2):
            obs, _ = collector.reset(seed=10 + k)
            while True:
                obs, _, term, trunc, _ = collector.step(np.asarray(pol(obs[None]), np.float32).reshape(2))
                if term or trunc:
                    break
        dc = collector.create_dataset(
            "skimmer/test/collector-v0",
            eval_env=collector.spec,
            algorithm_name="random",
            author="a",
            author_email="e",
            code_permalink="c",
            description="d",
        )
        collector.close()
    pol = controllers.make("random", env_id, seed=1)
    env = gymnasium.make(env_id)
    buffers = [datasets.record_episode(env, pol, 10 + k, k) for k in range(2)]
    own = datasets.write_dataset(
        "skimmer/test/own-v0",
        buffers,
        env,
        algorithm_name="random",
        author="a",
        author_email="e",
        code_permalink="c",
        description="d",
    )
    assert own.spec.env_spec == dc.spec.env_spec
    for x, y in zip(dc.iterate_episodes(), own.iterate_episodes()):
        for f in ("observations", "actions", "rewards", "terminations", "truncations"):
            u, v = getattr(x, f), getattr(y, f)
            assert u.dtype == v.dtype and u.shape == v.shape and u.tobytes() == v.tobytes(), f
        assert x.infos.keys() == y.infos.keys() and len(x.infos) == INFO_KEYS
        for k in x.infos:
            assert x.infos[k].dtype == y.infos[k].dtype and x.infos[k].tobytes() == y.infos[k].tobytes(), k
    assert [dict(m) for m in dc.storage.get_episode_metadata([0, 1])] == [
        dict(m) for m in own.storage.get_episode_metadata([0, 1])
    ]


def test_main_and_where_datasets_go(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MINARI_DATASETS_PATH", raising=False)
    assert datasets.root_path() == datasets.DEFAULT_ROOT.resolve()  # runs/datasets, never ~/.minari
    assert datasets.root_path(tmp_path / "x") == (tmp_path / "x").resolve()
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "env"))
    assert datasets.root_path() == (tmp_path / "env").resolve()
    assert datasets.root_path(tmp_path / "x") == (tmp_path / "x").resolve()
    out = tmp_path / "out"
    rows = datasets.main(
        [
            "--out",
            str(out),
            "--episodes",
            "2",
            "--tasks",
            "skim",
            "--kinds",
            "medium",
            "--json",
            str(tmp_path / "summary.json"),
        ]
    )
    assert [r["dataset_id"] for r in rows] == ["skimmer/skim/medium-v0"]
    assert rows[0]["episodes"] == 2 and rows[0]["steps"] > 0 and rows[0]["mb"] > 0
    assert rows[0]["ref_min_score"] < rows[0]["return_mean"] and (tmp_path / "summary.json").exists()
    assert (out / "skimmer" / "skim" / "medium-v0" / "data" / "metadata.json").exists()
    assert not (tmp_path / "env" / "skimmer" / "skim").exists()  # --out wins over MINARI_DATASETS_PATH


def test_a_task_without_an_expert_gets_datasets_without_reference_scores(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A task with no committed expert (a new task) still gets its random and medium datasets,
    with no reference scores; asking for its expert dataset names the missing model."""
    monkeypatch.setattr(datasets, "expert_model", lambda task: tmp_path / "none" / f"{task}_ppo.zip")
    args = ["--out", str(tmp_path / "out"), "--episodes", "2", "--tasks", "skim"]
    rows = datasets.main([*args, "--kinds", "random"])
    assert rows[0]["ref_min_score"] is None and rows[0]["ref_max_score"] is None
    ds = minari.load_dataset("skimmer/skim/random-v0")
    assert ds.storage.metadata.get("ref_max_score") is None
    with pytest.raises(SystemExit):
        datasets.main([*args, "--kinds", "expert", "--force"])
    assert datasets.main(["--out", str(tmp_path / "d"), "--episodes", "1", "--kinds", "random"]) == []  # no --tasks


def _data(ds: Any) -> list[bytes]:
    return [ep.actions.tobytes() + ep.observations.tobytes() for ep in ds.iterate_episodes()]


def _hidden(root: Path) -> list[Path]:
    """Staging folders, set-aside datasets: whatever a replacement may leave behind."""
    return [p for p in root.rglob(".*")]


def test_force_replaces_a_dataset_only_once_the_new_one_is_whole(root: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """--force used to delete the old dataset first: a bad expert model, or a crash while
    recording, left none. Now the old one stays until the new one is written in full."""
    old = _data(datasets.collect("skimmer/Skim-v1", "random", 3, ref_scores=(0.0, 1.0)))
    with pytest.raises(ValueError, match="cannot load"):  # the reference scores need the (bad) expert
        datasets.collect("skimmer/Skim-v1", "random", 3, force=True, expert=root / "missing.zip")
    assert _data(minari.load_dataset("skimmer/skim/random-v0")) == old and not _hidden(root)
    # a crash (here Ctrl-C) at the second episode of the new dataset
    record = datasets.record_episode

    def crash(env: Any, policy: Any, seed: int, episode_id: int) -> Any:
        if episode_id == 1:
            raise KeyboardInterrupt
        return record(env, policy, seed, episode_id)

    monkeypatch.setattr(datasets, "record_episode", crash)
    with pytest.raises(KeyboardInterrupt):
        datasets.collect("skimmer/Skim-v1", "random", 3, seed=7, force=True, ref_scores=(0.0, 1.0))
    assert _data(minari.load_dataset("skimmer/skim/random-v0")) == old and not _hidden(root)
    assert os.environ["MINARI_DATASETS_PATH"] == str(root)  # the staging root is not left in place
    monkeypatch.setattr(datasets, "record_episode", record)
    new = datasets.collect("skimmer/Skim-v1", "random", 2, seed=7, force=True, ref_scores=(0.0, 1.0))
    assert new.total_episodes == 2 and _data(minari.load_dataset(new.id)) == _data(new) != old
    assert not _hidden(root) and minari.list_local_datasets().keys() == {"skimmer/skim/random-v0"}


def test_bad_arguments_are_refused_before_anything_is_written(root: Path, tmp_path: Path) -> None:
    """--version -1 used to fail inside Minari (TypeError) after it had made the dataset's folder."""
    before = sorted(root.rglob("*"))
    for kw in ({"version": -1}, {"version": 1.5}, {"episodes": 0}, {"kind": "expertish"}):
        args: dict[str, Any] = {
            "env_id": "skimmer/Skim-v1",
            "kind": "random",
            "episodes": 2,
            "ref_scores": (0.0, 1.0),
            **kw,
        }
        with pytest.raises(ValueError):
            datasets.collect(**args)
        assert sorted(root.rglob("*")) == before, kw
    for bad in ("-1", "x"):
        with pytest.raises(SystemExit) as e:
            datasets.main(["--out", str(tmp_path / "out"), "--version", bad, "--tasks", "skim"])
        assert e.value.code == 2  # argparse's usage error
    assert not (tmp_path / "out").exists()


def test_recording_an_episode_that_never_ends_raises() -> None:
    env = NeverDone(gymnasium.make("skimmer/Takeoff-v1", horizon=5))
    pol = skimmer.controllers.make("random", "skimmer/Takeoff-v1", seed=0)
    with pytest.raises(RuntimeError, match=r"skimmer/Takeoff-v1: an episode ran 22 steps .* cap of 21"):
        datasets.record_episode(env, pol, 0, 0)
