"""Offline-RL datasets of every task (``skimmer/Takeoff-v1``, ``skimmer/Skim-v1``, …) in Minari's format.

    python -m train.datasets          # both tasks x expert/medium/random, 1000 episodes each, in runs/datasets
    python -m train.datasets --out /tmp/ds --episodes 50 --tasks takeoff --kinds expert random
    MINARI_DATASETS_PATH=runs/datasets python -c "import minari; print(minari.load_dataset('skimmer/skim/expert-v0'))"

Needs ``pip install "skimmer-gym[minari]"`` (Minari with its HDF5 backend; not the ``jax`` that
``minari.DataCollector`` needs: :func:`record_episode` records what it would). **Datasets** (ids in
Minari's ``namespace/name-vN`` style, ``skimmer/<task>/<kind>-v0``):

- ``expert``: the committed trained policy (``results/<task>_ppo/best_model.zip``, SB3 PPO with its
  VecNormalize statistics, deterministic; ``--expert-<task> PATH`` takes another model, and is
  needed for a task with none committed: ``--tasks`` defaults to the tasks that have one);
- ``medium``: the task's hand-written ``feedback`` controller (:mod:`skimmer.controllers`:
  resonance pumping on Takeoff-v1, damped skimming on Skim-v1); on a task with no feedback law,
  its best constant action (``train.baselines``);
- ``random``: uniform random actions in [-1, 1]² (``controllers.make("random", seed=S)``).

**Episodes.** Episode k (k = 0 … N−1, ``--episodes N``) of every dataset starts from
``reset(seed=S + k)``, S = ``DATASET_SEED`` = 5 000 000 (``--seed``; disjoint from the seed ranges
of ``train/__init__.py``), so the three datasets of a task start from the same states and a
rerun writes the same data. Each episode's seed is in its Minari metadata
(``dataset.storage.get_episode_metadata([i])``). Every step's info (the env's 22 keys, same keys
and types at every step and at the reset) is recorded; actions are float32 in the action space.

**Env.** The dataset stores the env's ``EnvSpec`` (id, entry point and kwargs: the task and any
``--env-kwargs`` config overrides), so ``dataset.recover_environment()`` is ``gymnasium.make`` of
the same id and kwargs (``import skimmer`` is not even needed: the entry point imports it);
replaying an episode's actions from its seed gives back its observations bit for bit.
``ref_min_score`` / ``ref_max_score`` (for ``minari.get_normalized_score``) are the mean returns
of the random and expert policies on the 100 held-out evaluation episodes (``EVAL_SEED`` + k); a
task with no expert (none committed, no ``--expert-<task>``) gets datasets without them, and
no ``expert`` kind.

**Where.** Under ``--out`` if given, else ``$MINARI_DATASETS_PATH`` if set, else ``runs/datasets``
(never ``~/.minari/datasets``, Minari's own default, nor a tracked file); load with
``MINARI_DATASETS_PATH=<that folder>``. An existing dataset of the same id is an error unless
``--force``, which replaces it: the arguments are checked and the new dataset is written in full
into a hidden staging folder beside it (``.staging-*``) before it is swapped in (:mod:`train.files`),
so a failure (a bad ``--expert``, a crash, Ctrl-C) leaves the old dataset as it was.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, Optional, Sequence

import gymnasium as gym
import numpy as np

import skimmer
from skimmer import controllers
from skimmer.registry import task_spec
from train import EVAL_SEED, RESULTS, RUNS, files
from train.dataset_metadata import metadata, model_note, provenance_note
from train.minari_buffers import Policy, minari_module, record_episode, write_dataset

__all__ = [
    "DATASET_SEED",
    "KINDS",
    "TASKS",
    "DEFAULT_ROOT",
    "dataset_id",
    "root_path",
    "datasets_root",
    "has_expert",
    "make_policy",
    "reference_scores",
    "record_episode",
    "write_dataset",
    "collect",
    "disk_mb",
    "main",
]

DATASET_SEED = 5_000_000
KINDS = ("expert", "medium", "random")
# every task's own env id, {"takeoff": "skimmer/Takeoff-v1", "skim": ...}; the default --tasks are
# those with a committed trained policy (results/<task>_ppo), the others need --expert-<task>
TASKS = skimmer.nominal()
DEFAULT_ROOT = RUNS / "datasets"
REF_EPISODES = 100  # episodes behind ref_min_score / ref_max_score


def dataset_id(task: str, kind: str, version: int = 0) -> str:
    """``skimmer/<task>/<kind>-v<version>``, e.g. ``skimmer/takeoff/expert-v0`` (``ValueError`` for
    a version that is not a whole number ≥ 0: Minari cannot parse the id)."""
    if isinstance(version, bool) or not isinstance(version, int) or version < 0:
        raise ValueError(f"a dataset version is a whole number >= 0, not {version!r}")
    return f"skimmer/{task}/{kind}-v{version}"


def _version(text: str) -> int:
    """``--version``: checked while the arguments are parsed, before anything is written."""
    try:
        version = int(text)
        dataset_id("task", "kind", version)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return version


def root_path(out: "str | Path | None" = None) -> Path:
    """Where datasets go: ``out``, else ``$MINARI_DATASETS_PATH``, else ``runs/datasets`` (absolute)."""
    env = os.environ.get("MINARI_DATASETS_PATH")
    root = Path(out) if out is not None else Path(env) if env else DEFAULT_ROOT
    return root.expanduser().resolve()


def datasets_root(out: "str | Path | None" = None) -> Path:
    """:func:`root_path`, created, and put in ``os.environ["MINARI_DATASETS_PATH"]`` (where Minari
    reads it)."""
    root = root_path(out)
    root.mkdir(parents=True, exist_ok=True)
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    return root


def expert_model(task: str) -> Path:
    """The committed trained policy of ``task``."""
    return RESULTS / f"{task}_ppo" / "best_model.zip"


def has_expert(task: str, expert: "str | Path | None" = None) -> bool:
    """Whether ``task`` has an expert: a given model, else a committed one (:func:`expert_model`)."""
    return expert is not None or expert_model(task).exists()


def make_policy(
    kind: str,
    env_id: str,
    *,
    seed: int = DATASET_SEED,
    env_kwargs: Optional[dict[str, Any]] = None,
    expert: "str | Path | None" = None,
) -> tuple[Policy, str]:
    """The batch policy behind a ``kind`` of dataset and its description (Minari's ``algorithm_name``)."""
    if kind == "expert":
        from train.evaluate import ModelPolicy

        path = Path(expert) if expert is not None else expert_model(skimmer.task_of(env_id))
        model = ModelPolicy(path, env_id)
        # the algorithm, not where its file lies on this machine (metadata() names the file)
        return model, f"expert: {type(model.model).__name__} (stable-baselines3), deterministic"
    if kind == "medium" and controllers.defined_for("feedback", env_id):
        c = controllers.make("feedback", env_id, env_kwargs=env_kwargs)
        return c, f"medium: hand-written feedback controller ({type(c).__name__}, skimmer.controllers)"
    if kind == "medium":  # a task with no feedback law of its own: the best constant action
        from train import baselines

        b = baselines.make("constant", env_id, env_kwargs=env_kwargs)
        return b, f"medium: the best constant action ({getattr(b, 'description', '')}, train.baselines)"
    if kind == "random":
        c = controllers.make("random", env_id, seed=seed)
        return c, f"random: uniform actions in [-1, 1]^2 (skimmer.controllers.Random, seed {seed})"
    raise ValueError(f"unknown dataset kind {kind!r}; known: {', '.join(KINDS)}")


def reference_scores(
    env_id: str, expert: Policy, episodes: int = REF_EPISODES, env_kwargs: Optional[dict[str, Any]] = None
) -> tuple[float, float]:
    """Mean returns of the random policy and of ``expert`` on the evaluation episodes ``EVAL_SEED + k``."""
    from skimmer.rollout import rollout

    rand = controllers.make("random", env_id, seed=EVAL_SEED)
    lo = rollout(env_id, rand, episodes, EVAL_SEED, env_kwargs=env_kwargs, threads=1)
    hi = rollout(env_id, expert, episodes, EVAL_SEED, env_kwargs=env_kwargs, threads=1)
    return float(lo.ret.mean()), float(hi.ret.mean())


def disk_mb(path: Path) -> float:
    """Size of the files under ``path`` in MB (10^6 bytes)."""
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file()) / 1e6


def _namespaces(task: str, env_id: str) -> None:
    from minari.namespace import create_namespace, list_local_namespaces

    have = list_local_namespaces()
    if "skimmer" not in have:
        create_namespace(
            "skimmer",
            description="skimmer: the water-lily beetle's interfacial flight "
            "(gymnasium envs skimmer/Takeoff-v1, skimmer/Skim-v1; python -m train.datasets)",
        )
    if f"skimmer/{task}" not in have:
        doc = task_spec(task)["doc"].strip().splitlines()[0]
        create_namespace(f"skimmer/{task}", description=doc)


def collect(
    env_id: str,
    kind: str,
    episodes: int,
    seed: int = DATASET_SEED,
    *,
    env_kwargs: Optional[dict[str, Any]] = None,
    expert: "str | Path | None" = None,
    ref_scores: Optional[tuple[float, float]] = None,
    version: int = 0,
    data_format: str = "hdf5",
    force: bool = False,
) -> Any:
    """Records the dataset ``kind`` of ``env_id`` (see the module doc) under
    ``$MINARI_DATASETS_PATH`` (:func:`datasets_root` sets it); returns the ``MinariDataset``.
    ``ref_scores``: (min, max) reference returns, else computed (:func:`reference_scores`) where
    the task has an expert (:func:`has_expert`), else none (the dataset has no reference scores).
    ``force``: replace an existing dataset of the same id, once the new one is written in full."""
    minari = minari_module()
    from minari.storage import get_dataset_path

    task = skimmer.task_of(env_id)
    kw = dict(env_kwargs or {})
    did = dataset_id(task, kind, version)
    if episodes < 1:
        raise ValueError(f"a dataset needs at least one episode, not {episodes}")
    path = Path(get_dataset_path(did))
    if path.exists() and not force:
        raise FileExistsError(f"dataset {did} exists at {path} (--force replaces it)")
    # everything that can fail on a bad argument (the expert model, the env kwargs) before any write
    policy, algorithm = make_policy(kind, env_id, seed=seed, env_kwargs=kw, expert=expert)
    note = model_note(Path(expert) if expert is not None else expert_model(task)) if kind == "expert" else ""
    if ref_scores is None and has_expert(task, expert):
        best, _ = make_policy("expert", env_id, env_kwargs=kw, expert=expert)
        ref_scores = reference_scores(env_id, best, env_kwargs=kw)
    _namespaces(task, env_id)
    with _staging(Path(get_dataset_path())) as staging:
        _record(did, env_id, kw, policy, algorithm, note, episodes, seed, ref_scores, data_format)
        path.parent.mkdir(parents=True, exist_ok=True)
        files.install(staging / did, path)  # the old dataset goes only now, once the new one is whole
    return minari.load_dataset(did)


@contextmanager
def _staging(root: Path) -> Iterator[Path]:
    """A hidden Minari root inside ``root`` (so on its file system: a dataset written there is
    renamed into place), set as ``MINARI_DATASETS_PATH`` for the block, removed after it."""
    staging = Path(tempfile.mkdtemp(dir=root, prefix=".staging-"))
    was = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(staging)
    try:
        yield staging
    finally:
        if was is None:
            del os.environ["MINARI_DATASETS_PATH"]
        else:
            os.environ["MINARI_DATASETS_PATH"] = was
        shutil.rmtree(staging, ignore_errors=True)


def _record(
    did: str,
    env_id: str,
    kw: dict[str, Any],
    policy: Policy,
    algorithm: str,
    note: str,
    episodes: int,
    seed: int,
    ref_scores: Optional[tuple[float, float]],
    data_format: str,
) -> None:
    """Records and writes the dataset ``did`` under ``$MINARI_DATASETS_PATH`` (``note``: what the
    description adds to ``algorithm``, e.g. the expert's model file)."""
    refs: dict[str, Any] = {}  # none without an expert: Minari leaves them out
    if ref_scores is not None:
        refs = {"ref_min_score": ref_scores[0], "ref_max_score": ref_scores[1]}
        refs["num_episodes_average_score"] = REF_EPISODES
    env = gym.make(env_id, **kw)
    try:
        buffers = (record_episode(env, policy, seed + k, k) for k in range(episodes))
        desc = (
            f"{env_id}, {algorithm}{', ' + note if note else ''}. {episodes} episodes, episode k reset with seed {seed} + k "
            f"(in its metadata). Infos: every info key of the env, at every step and at the reset. " + provenance_note()
        )
        write_dataset(
            did,
            buffers,
            env,
            algorithm_name=algorithm,
            description=desc,
            data_format=data_format,
            **refs,
            **metadata(),
        )
    finally:
        env.close()


def main(argv: Optional[Sequence[str]] = None) -> list[dict[str, Any]]:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument(
        "--out",
        type=Path,
        default=None,
        help="datasets root (default: $MINARI_DATASETS_PATH if set, else runs/datasets)",
    )
    ap.add_argument("--episodes", type=int, default=1000, help="episodes per dataset")
    ap.add_argument(
        "--tasks",
        nargs="+",
        choices=list(TASKS),
        default=[t for t in TASKS if expert_model(t).exists()],
        help="default: the tasks with a committed trained policy (results/<task>_ppo)",
    )
    ap.add_argument("--kinds", nargs="+", choices=KINDS, default=list(KINDS))
    ap.add_argument("--seed", type=int, default=DATASET_SEED, help="episode k is reset with seed + k")
    ap.add_argument("--version", type=_version, default=0, help="the -vN of the dataset ids (N >= 0)")
    ap.add_argument("--env-kwargs", type=json.loads, default={}, help="config overrides, JSON, e.g. '{\"n_legs\": 2}'")
    for task in TASKS:
        ap.add_argument(
            f"--expert-{task}",
            dest=f"expert_{task}",
            type=Path,
            default=None,
            help=f"the expert model of {task} (default {os.path.relpath(expert_model(task), RESULTS.parent)})",
        )
    ap.add_argument("--format", default="hdf5", choices=["hdf5", "arrow"], help="Minari storage (arrow needs pyarrow)")
    ap.add_argument("--force", action="store_true", help="replace existing datasets of the same ids")
    ap.add_argument("--json", type=Path, default=None, help="write the summary table as JSON")
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error("--episodes must be at least 1")
    minari_module()
    import torch

    torch.set_num_threads(1)
    root = datasets_root(args.out)
    print(f"datasets under {root} (load with MINARI_DATASETS_PATH={root}); episode k seeded {args.seed} + k")
    rows: list[dict[str, Any]] = []
    for task in args.tasks:
        env_id = TASKS[task]
        expert = getattr(args, f"expert_{task}")
        refs: Optional[tuple[float, float]] = None
        if has_expert(task, expert):
            best, _ = make_policy("expert", env_id, env_kwargs=args.env_kwargs, expert=expert)
            refs = reference_scores(env_id, best, env_kwargs=args.env_kwargs)
        elif "expert" in args.kinds:
            ap.error(f"{task} has no committed expert ({expert_model(task)}): give --expert-{task} PATH")
        else:
            print(f"{task}: no expert model, so the datasets carry no reference scores")
        for kind in args.kinds:
            t0 = time.perf_counter()
            ds = collect(
                env_id,
                kind,
                args.episodes,
                args.seed,
                env_kwargs=args.env_kwargs,
                expert=expert,
                ref_scores=refs,
                version=args.version,
                data_format=args.format,
                force=args.force,
            )
            wall = time.perf_counter() - t0
            from minari.storage import get_dataset_path

            returns = [float(np.sum(ep.rewards)) for ep in ds.iterate_episodes()]
            row = {
                "dataset_id": ds.id,
                "episodes": int(ds.total_episodes),
                "steps": int(ds.total_steps),
                "mb": round(disk_mb(Path(get_dataset_path(ds.id))), 2),
                "seconds": round(wall, 1),
                "return_mean": float(np.mean(returns)),
                "ref_min_score": None if refs is None else refs[0],
                "ref_max_score": None if refs is None else refs[1],
            }
            rows.append(row)
            ref = "no reference scores" if refs is None else f"ref: random {refs[0]:.2f}, expert {refs[1]:.2f}"
            print(
                f"{row['dataset_id']:28s} {row['episodes']:6d} episodes {row['steps']:8d} steps "
                f"{row['mb']:8.2f} MB {row['seconds']:6.1f} s  mean return {row['return_mean']:8.2f} ({ref})"
            )
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=2))
        print(f"wrote {args.json}")
    return rows


if __name__ == "__main__":
    main()
