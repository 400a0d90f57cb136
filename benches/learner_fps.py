"""SB3 (torch) against sbx (JAX) learners: env steps per second of PPO and SAC with the Takeoff
configs' hyperparameters, on the native SB3 VecEnv (a script, not a test).

    .venv/bin/python benches/learner_fps.py                                     # 5 rounds, core 0
    nice -n 10 .venv/bin/python benches/learner_fps.py --rounds 3 --out results/bench/learner_fps.txt

One worker process per (library, algorithm), all pinned to the same core (``taskset -c CORE``) and
each on one thread: the native env on 1 thread, torch on 1 thread, XLA with
``--xla_cpu_multi_thread_eigen=false`` (:func:`skimmer.learners.xla_single_thread`, set before jax is
imported). A worker builds its model as ``python -m train.train --lib <lib>`` does (the config
file's hyperparameters, VecNormalize, ``ActionBiasInit``; no EvalCallback and no checkpoints:
the learner alone), then warms up with ``model.learn`` long enough to include updates (PPO: 2
rollouts and their updates; SAC: ``learning_starts`` plus 32 vector steps of gradient steps), so
every jitted function is compiled and torch's first-call costs are paid before timing.

Timing: the parent then asks the workers in turn for one timed segment each (``model.learn(steps,
reset_num_timesteps=False)``; PPO 4 rollouts of 2048 steps, SAC 128 vector steps of 16 envs = 2048
steps and 256 gradient steps), one worker running at a time, the order reversed every round
(interleaved A/B: a drift of the machine's speed hits both libraries alike), for ``--rounds``
rounds. Reported per worker: the best and the median segment's steps/s (wall clock), and the
segment's CPU seconds over its wall seconds (below 1 where something else had the core).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Optional

ROOT = Path(__file__).resolve().parents[1]
ENV_ID = "skimmer/Takeoff-v1"
ALGOS = ("ppo", "sac")
LIBS = ("sb3", "sbx")
# timed segment, in env steps: PPO 4 rollouts (32 envs x 64 steps each), SAC 128 vector steps (16 envs)
SEGMENT = {"ppo": 4 * 2048, "sac": 128 * 16}


# --- the worker (one library, one algorithm) ---------------------------------------------------
def _build(lib: str, algo: str) -> tuple[Any, dict[str, Any], list[Any]]:
    """The model ``python -m train.train --lib lib --algo algo`` builds (without its EvalCallback)."""
    sys.path.insert(0, str(ROOT))
    from skimmer import learners

    if lib == "sbx":
        learners.xla_single_thread()  # before jax is imported
        os.environ.setdefault("JAX_PLATFORMS", "cpu")
    import torch

    from train import hyperparameters
    from train import train as tt

    torch.set_num_threads(1)
    hp = hyperparameters.load_config(hyperparameters.default_config_path(ENV_ID, algo), ENV_ID)
    for k in hyperparameters.TRAIN_KEYS:
        hp.pop(k, None)
    hp.pop("n_timesteps")
    n_envs = int(hp.pop("n_envs"))
    policy = hp.pop("policy")
    normalize = hyperparameters.normalize_kwargs(hp.pop("normalize", None))
    if normalize is not None and "gamma" in hp:
        normalize["gamma"] = hp["gamma"]
    env_kwargs = dict(hp.pop("env_kwargs", None) or {})
    callbacks = [
        hyperparameters.object_by_name(n)(**kw) for n, kw in hyperparameters.callback_entries(hp.pop("callback", None))
    ]
    hp["policy_kwargs"] = hyperparameters.policy_kwargs(hp.get("policy_kwargs"), lib)
    hp = {k: hyperparameters.parse_value(v) for k, v in hp.items()}
    env = tt.make_env(ENV_ID, n_envs, 0, threads=1, env_kwargs=env_kwargs, normalize=normalize, training=True)
    model = tt.algo_classes(lib)[algo](policy, env, seed=0, device="cpu", verbose=0, **hp)
    return model, hp, callbacks


def worker(lib: str, algo: str) -> None:
    """Builds and warms up, prints ``{"ready": …}``; then one timed segment per ``run`` line on stdin."""
    t0 = time.perf_counter()
    model, hp, callbacks = _build(lib, algo)
    if algo == "ppo":
        warm = 2 * model.n_steps * model.n_envs
    else:
        warm = int(hp["learning_starts"]) + 32 * model.n_envs
    model.learn(warm, callback=callbacks)
    from skimmer.learners import lib_versions

    ready = {
        "ready": True,
        "lib": lib,
        "algo": algo,
        "warmup_steps": int(model.num_timesteps),
        "setup_s": time.perf_counter() - t0,
        "affinity": sorted(os.sched_getaffinity(0)),
        "xla_flags": os.environ.get("XLA_FLAGS"),
        "versions": lib_versions(lib),
    }
    print(json.dumps(ready), flush=True)
    for line in sys.stdin:
        if line.strip() != "run":
            break
        n0 = model.num_timesteps
        w0, c0 = time.perf_counter(), time.process_time()
        model.learn(SEGMENT[algo], reset_num_timesteps=False)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        steps = int(model.num_timesteps - n0)
        print(json.dumps({"steps": steps, "wall_s": wall, "cpu_s": cpu, "fps": steps / wall}), flush=True)


# --- the parent: start the workers, interleave their segments ---------------------------------
def _read(proc: "subprocess.Popen[str]") -> dict[str, Any]:
    assert proc.stdout is not None
    for line in proc.stdout:
        line = line.strip()
        if line.startswith("{"):
            out: dict[str, Any] = json.loads(line)
            return out
    raise RuntimeError(f"worker ended without an answer (exit {proc.wait()})")


def _load() -> Optional[list[float]]:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover
        return None


def run(rounds: int, core: int, algos: tuple[str, ...]) -> dict[str, Any]:
    pairs = [(lib, algo) for algo in algos for lib in LIBS]
    procs: dict[tuple[str, str], subprocess.Popen[str]] = {}
    ready: dict[tuple[str, str], dict[str, Any]] = {}
    load_before = _load()
    try:
        for lib, algo in pairs:  # one at a time: their set-ups do not compete for the core
            cmd = ["taskset", "-c", str(core), sys.executable, __file__, "--worker", lib, algo]
            procs[lib, algo] = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
            ready[lib, algo] = _read(procs[lib, algo])
            print(f"ready: {lib} {algo} (set-up {ready[lib, algo]['setup_s']:.1f} s)", file=sys.stderr)
        segments: dict[tuple[str, str], list[dict[str, Any]]] = {p: [] for p in pairs}
        for r in range(rounds):
            order = pairs if r % 2 == 0 else pairs[::-1]
            for p in order:
                proc = procs[p]
                assert proc.stdin is not None
                proc.stdin.write("run\n")
                proc.stdin.flush()
                segments[p].append(_read(proc))
            print(f"round {r + 1}/{rounds} done", file=sys.stderr)
    finally:
        for proc in procs.values():
            if proc.stdin is not None:
                proc.stdin.close()
            proc.wait(timeout=60)
    return {"ready": ready, "segments": segments, "load_before": load_before, "load_after": _load()}


def report(res: dict[str, Any], rounds: int, core: int, command: str) -> str:
    ready, segments = res["ready"], res["segments"]
    any_ready = next(iter(ready.values()))
    sbx_v: dict[str, Any] = next((r["versions"] for (lib, _), r in ready.items() if lib == "sbx"), {})
    lines = [
        f"# SB3 (torch) vs sbx (JAX) learner throughput, PPO and SAC, Takeoff configs on {ENV_ID}, native SB3 VecEnv",
        f"# command: {command}",
        f"# date: {time.strftime('%Y-%m-%d %H:%M:%S')}; machine: {os.cpu_count()}-core {platform.machine()} "
        f"({platform.platform()}); niceness {os.nice(0)}; load average before {res['load_before']}, "
        f"after {res['load_after']}",
        f"# every worker pinned to core {core} (affinity {any_ready['affinity']}), one at a time; env 1 thread, "
        f"torch 1 thread, XLA_FLAGS={next((r['xla_flags'] for (lib, _), r in ready.items() if lib == 'sbx'), None)}",
        f"# versions: stable-baselines3 {any_ready['versions'].get('stable-baselines3')}, "
        + ", ".join(f"{k} {v}" for k, v in sbx_v.items() if k != "stable-baselines3"),
        f"# {rounds} interleaved rounds (order reversed every round); timed segments: "
        + ", ".join(f"{a} {SEGMENT[a]} steps" for a in sorted({a for _, a in segments}))
        + "; warm-up (updates and JIT included) before any timing",
        "",
        f"{'lib':<5}{'algo':<6}{'warm-up steps':>14}{'set-up s':>10}{'best steps/s':>14}{'median':>10}"
        f"{'cpu/wall':>10}  every round",
    ]
    best: dict[tuple[str, str], float] = {}
    med: dict[tuple[str, str], float] = {}
    for (lib, algo), segs in segments.items():
        fps = [s["fps"] for s in segs]
        best[lib, algo], med[lib, algo] = max(fps), statistics.median(fps)
        ratio = statistics.median(s["cpu_s"] / s["wall_s"] for s in segs)
        r = ready[lib, algo]
        lines.append(
            f"{lib:<5}{algo:<6}{r['warmup_steps']:>14}{r['setup_s']:>10.1f}{best[lib, algo]:>14.0f}"
            f"{med[lib, algo]:>10.0f}{ratio:>10.2f}  " + " ".join(f"{x:.0f}" for x in fps)
        )
    lines.append("")
    for algo in sorted({a for _, a in segments}):
        if ("sb3", algo) in best and ("sbx", algo) in best:
            lines.append(
                f"{algo}: sbx / sb3 = {best['sbx', algo] / best['sb3', algo]:.2f} (best), "
                f"{med['sbx', algo] / med['sb3', algo]:.2f} (median)"
            )
    return "\n".join(lines) + "\n"


def main(argv: Optional[list[str]] = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="timed segments per worker (best and median of them)")
    ap.add_argument("--core", type=int, default=0, help="the core every worker is pinned to (taskset -c)")
    ap.add_argument("--algos", nargs="+", default=list(ALGOS), choices=ALGOS)
    ap.add_argument("--out", type=Path, default=None, help="also write the report here")
    ap.add_argument("--worker", nargs=2, metavar=("LIB", "ALGO"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        worker(*args.worker)
        return
    command = shlex.join(["python", "benches/learner_fps.py", *(sys.argv[1:] if argv is None else argv)])
    text = report(run(args.rounds, args.core, tuple(args.algos)), args.rounds, args.core, command)
    print(text, end="")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)


if __name__ == "__main__":
    main()
