"""Soak test: ``python -m skimmer.tools.soak [--wingbeats N] [--n-envs N] [--max-seconds S] [--json OUT]``.

Random actions (mostly inside [-1, 1], some out of range, which are clipped) over the native
batched env with adversarial starts (anywhere in [-1.2 H, H], |ẏ| up to 3·2πfH, ẋ up to
3 c_min, drawn per block of wingbeats), on both tasks alternately. A fixed budget: it stops
after ``wingbeats`` wingbeats or ``max_seconds`` seconds, whichever comes first, and fails fast
(``aborted``) after ``max_consecutive_errors`` RuntimeErrors in a row instead of retrying a
systematic error forever.

The observation clips ±inf to ±100, so checking it for finiteness only catches NaN. Every
wingbeat the soak therefore checks the unclipped state the infos carry (``t, x, xdot, y,
ydot``, for a finished episode its ``final_info``) and counts as ``unphysical`` any env whose
state is non-finite; whose observation is not the clipped scaling of that state; that is
attached above +H or airborne below the water; whose time did not advance by exactly one period
(``t = beat / f``; an integrator failure keeps the state); or whose speed grew by more than the
non-dissipative forces allow over one period (|ẋ| by p·q·g·T, |ẏ| by (q + 1)·g·T + F/m·T) or
whose height moved further than that speed allows (so |y| stays bounded while attached).
Also counted: non-finite observations or rewards, RuntimeErrors (Rust panics surface as
these), and integrator-budget truncations. ``ok`` is true when none of the failures occurred;
``python -m skimmer.tools.soak`` exits with status 1 otherwise. A script, not a test (CI runs a
short version in tests/test_reliability.py).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np

from .. import _core
from ..make import make_vec

STATE_KEYS = ("t", "x", "xdot", "y", "ydot")
BLOCK = 50  # wingbeats per adversarial start (then re-drawn)


def _rows(info: dict[str, Any], keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    return {k: np.asarray(info[k]) for k in keys}


def _final_rows(info: dict[str, Any], done: np.ndarray, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Per env: the info of the step itself (for a finished episode its ``final_info``)."""
    out = _rows(info, keys)
    if done.any():
        fin = info["final_info"]
        for k in keys:
            col = np.asarray(out[k]).copy()
            col[done] = np.asarray(fin[k])[done]
            out[k] = col
    return out


def unphysical_rows(obs: np.ndarray, info: dict[str, Any], c: dict[str, float]) -> np.ndarray:
    """Envs whose current state (the infos' ``t, x, xdot, y, ydot, attached``) is non-finite,
    disagrees with its observation, or is an impossible contact state (unwetted tasks)."""
    H, V, C, lim = c["H"], c["ydot_scale"], c["c_min"], float(_core.OBS_LIMIT)
    s = _rows(info, STATE_KEYS + ("attached",))
    bad: np.ndarray = ~np.all([np.isfinite(s[k]) for k in STATE_KEYS], axis=0)
    with np.errstate(invalid="ignore", over="ignore"):
        want = np.stack(
            [
                np.clip(s["y"] / H, -lim, lim),
                np.clip(s["ydot"] / V, -lim, lim),
                np.clip(s["xdot"] / C, -lim, lim),
                s["attached"].astype(np.float64),
            ],
            axis=1,
        )
        bad |= np.any(np.asarray(obs, dtype=np.float32) != want.astype(np.float32), axis=1)
        attached = s["attached"].astype(bool)
        bad |= attached & (s["y"] > H * (1 + 1e-9))
        bad |= ~attached & (s["y"] < -1e-9 * H)
    return bad


def unphysical_steps(
    prev: dict[str, np.ndarray], info: dict[str, Any], done: np.ndarray, c: dict[str, float], g: float
) -> np.ndarray:
    """Envs whose wingbeat from ``prev`` (the infos before the step) broke the time grid or the
    force bounds (see the module doc)."""
    T, F, m = c["period"], c["F"], c["weight"] / g
    e = _final_rows(info, done, STATE_KEYS + ("beat", "q", "p", "budget_exceeded"))
    kept = e["budget_exceeded"].astype(bool)
    beat = e["beat"].astype(np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        bad: np.ndarray = np.asarray(e["beat"] != prev["beat"] + 1)
        on_grid = np.where(kept, e["t"] == prev["t"], np.abs(e["t"] - beat * T) <= 1e-12 * np.maximum(e["t"], T))
        bad |= ~on_grid
        ax = e["p"] * e["q"] * g
        ay = (e["q"] + 1.0) * g + F / m
        slack = 1e-3
        bad |= np.abs(e["xdot"]) > np.abs(prev["xdot"]) + ax * T + slack * c["c_min"]
        bad |= np.abs(e["ydot"]) > np.abs(prev["ydot"]) + ay * T + slack * c["ydot_scale"]
        # and so the height moved at most |ẏ₀|·T + ½·a_y·T² (|y| stays bounded while attached)
        bad |= ~kept & (np.abs(e["y"] - prev["y"]) > np.abs(prev["ydot"]) * T + 0.5 * ay * T * T + slack * c["H"])
        bad |= ~np.isfinite(e["t"])
    return bad


def soak(
    wingbeats: int,
    n_envs: int = 256,
    seed: int = 0,
    threads: Optional[int] = None,
    *,
    max_seconds: float = 3600.0,
    max_consecutive_errors: int = 3,
) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    stats: dict[str, Any] = {
        "wingbeats": 0,
        "episodes": 0,
        "non_finite": 0,
        "unphysical": 0,
        "panics": 0,
        "budget_truncations": 0,
        "aborted": None,
        "timed_out": False,
        "errors": [],
        "first_unphysical": None,
        "per_task": {},
    }
    t0 = time.perf_counter()
    tasks = ["skimmer/Takeoff-v1", "skimmer/Skim-v1"]
    per_task = max(1, wingbeats // len(tasks))
    consecutive = 0

    def error(e: BaseException) -> bool:
        """Counts a RuntimeError; True when the soak must stop (a systematic error)."""
        nonlocal consecutive
        stats["panics"] += 1
        consecutive += 1
        if len(stats["errors"]) < 5:
            stats["errors"].append(f"{type(e).__name__}: {e}")
        if consecutive >= max_consecutive_errors:
            stats["aborted"] = f"{consecutive} consecutive RuntimeErrors, the last: {e}"
            return True
        return False

    for k, env_id in enumerate(tasks):
        v = make_vec(env_id, n_envs, threads=threads, autoreset_mode="same_step")
        c = dict(v.constants)
        H, V, C = c["H"], c["ydot_scale"], c["c_min"]
        g = float(v.config["physics"]["gravity"])
        done_beats = budget = episodes = 0
        while done_beats < per_task and stats["aborted"] is None and not stats["timed_out"]:
            opts = {
                "y": rng.uniform(-1.2 * H, H, n_envs),
                "ydot": rng.uniform(-3 * V, 3 * V, n_envs),
                "xdot": rng.uniform(-C, 3 * C, n_envs),
            }
            try:
                obs, info = v.reset(seed=int(seed + 7919 * k + done_beats), options=opts)
            except RuntimeError as e:
                if error(e):
                    break
                continue
            prev = _rows(info, ("t", "y", "xdot", "ydot", "beat"))
            for _ in range(BLOCK):
                if time.perf_counter() - t0 > max_seconds:
                    stats["timed_out"] = True
                    break
                a = rng.uniform(-1.0, 1.0, (n_envs, 2))
                out = rng.random((n_envs, 2)) < 0.1  # some out of range, up to ±3
                a[out] = rng.uniform(-3.0, 3.0, int(out.sum()))
                try:
                    obs, rew, term, trunc, info = v.step(a)
                except RuntimeError as e:
                    if error(e):
                        break
                    break  # re-draw the starts
                consecutive = 0
                done_beats += n_envs
                done = np.asarray(term | trunc)
                if not (np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))):
                    stats["non_finite"] += 1
                bad = unphysical_rows(obs, info, c) | unphysical_steps(prev, info, done, c, g)
                if done.any():
                    final_obs = np.stack([info["final_obs"][i] if done[i] else obs[i] for i in range(n_envs)])
                    fin = {
                        kk: np.where(done, np.asarray(info["final_info"][kk]), np.asarray(info[kk]))
                        for kk in STATE_KEYS + ("attached",)
                    }
                    bad |= unphysical_rows(final_obs, fin, c)
                if bad.any():
                    stats["unphysical"] += int(bad.sum())
                    if stats["first_unphysical"] is None:
                        i = int(np.flatnonzero(bad)[0])
                        stats["first_unphysical"] = {
                            "env_id": env_id,
                            "env": i,
                            "info": {kk: float(np.asarray(info[kk])[i]) for kk in STATE_KEYS + ("beat", "q", "p")},
                        }
                budget += int(np.sum(_final_rows(info, done, ("budget_exceeded",))["budget_exceeded"]))
                episodes += int(np.sum(done))
                prev = _rows(info, ("t", "y", "xdot", "ydot", "beat"))  # a reset row: its reset info
        v.close()
        stats["per_task"][env_id] = {"wingbeats": done_beats, "budget_truncations": budget, "episodes": episodes}
        stats["wingbeats"] += done_beats
        stats["budget_truncations"] += budget
        stats["episodes"] += episodes
        if stats["aborted"] is not None or stats["timed_out"]:
            break
    stats["wall_seconds"] = time.perf_counter() - t0
    stats["wingbeats_per_s"] = stats["wingbeats"] / max(stats["wall_seconds"], 1e-9)
    stats["ok"] = (
        stats["non_finite"] == 0 and stats["unphysical"] == 0 and stats["panics"] == 0 and stats["aborted"] is None
    )
    return stats


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description="skimmer soak test (fixed budget; exits 1 on a failure)")
    ap.add_argument("--wingbeats", type=float, default=1e7)
    ap.add_argument("--n-envs", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-seconds", type=float, default=3600.0, help="stop after this long (default 1 h)")
    ap.add_argument("--max-consecutive-errors", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    s = soak(
        int(args.wingbeats),
        args.n_envs,
        args.seed,
        max_seconds=args.max_seconds,
        max_consecutive_errors=args.max_consecutive_errors,
    )
    print(json.dumps(s, indent=2))
    if args.json:
        args.json.write_text(json.dumps(s, indent=2))
    if s["timed_out"]:
        print(f"soak: stopped by --max-seconds after {s['wingbeats']} wingbeats")
    if not s["ok"]:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
