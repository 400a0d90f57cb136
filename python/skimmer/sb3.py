"""A stable-baselines3 ``VecEnv`` over one native batch (not a wrapper over DummyVecEnv).

It gives what ``DummyVecEnv([lambda: Monitor(gymnasium.make(env_id)), …])`` gives, from the
same seeds the same observations, rewards, dones and infos (``tests/test_vector_sb3.py`` compares
them step by step): every step's ``infos[i]`` holds the env's 23 info keys and
``TimeLimit.truncated``; a done env's also ``terminal_observation`` (and its info is that of the
step that ended the episode) and Monitor's ``episode`` (``r``, ``l``, ``t``); ``reset_infos[i]``
is the info of env i's latest reset, the autoresets' included. ``env_is_wrapped(Monitor)`` is
True, so ``evaluate_policy`` reads the ``episode`` returns without warning; each env view has
Monitor's ``get_episode_rewards()``, ``get_episode_lengths()``, ``get_episode_times()`` and
``get_total_steps()`` (through ``env_method``). Two differences, on purpose: ``episode["r"]``
is the exact sum of the rewards (Monitor rounds it to 6 decimals; its ``get_episode_rewards()``
does not), and ``episode["t"]`` counts from the VecEnv's creation (Monitor's from each env's),
in ``time.perf_counter`` seconds. ``VecMonitor``, ``VecNormalize`` and ``evaluate_policy`` work
unchanged. Every observation array returned is fresh: SB3 keeps ``_last_obs`` across steps.

``seed()`` and ``set_options()`` follow ``DummyVecEnv``: they apply to the next ``reset()`` only
(env i seeded ``seed + i``; a dict of options for every env, a list for one env each), and are
checked when given (``ValueError`` naming the bad value, nothing changed).
"""

from __future__ import annotations

import copy
import time
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Optional, Union

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

try:
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn
except ModuleNotFoundError as e:
    if (e.name or "").split(".", 1)[0] != "stable_baselines3":
        raise
    raise ModuleNotFoundError(
        'skimmer.sb3 (make_vec(..., backend="sb3")) needs stable-baselines3, which is not installed: '
        'pip install "skimmer-gym[sb3]"',
        name=e.name,
    ) from e

from . import _core
from ._adapter import (
    StateBytes,
    check_seed,
    info_dicts,
    plain_config,
    refuse_masked,
    single_spaces,
    start_columns,
    start_options,
    start_value,
    state_bytes,
)


class EnvView:
    """What ``env_method`` / ``get_attr`` see for env i of the batch: its state and config, and
    Monitor's episode statistics (``get_episode_rewards`` …)."""

    def __init__(self, vec: "SkimmerVecEnv", i: int) -> None:
        self._vec = vec
        self._i = i
        self.render_mode: Optional[str] = None
        self.episode_returns: list[float] = []
        self.episode_lengths: list[int] = []
        self.episode_times: list[float] = []

    def get_episode_rewards(self) -> list[float]:
        """The returns of env i's finished episodes (exact sums), as ``Monitor``'s."""
        return self.episode_returns

    def get_episode_lengths(self) -> list[int]:
        return self.episode_lengths

    def get_episode_times(self) -> list[float]:
        """Seconds from the VecEnv's creation to the end of each episode."""
        return self.episode_times

    def get_total_steps(self) -> int:
        """Env i's steps since the VecEnv was made (all episodes): every env steps at every
        ``step``, so it is the VecEnv's own count."""
        return self._vec._steps

    def state(self) -> dict[str, Any]:
        return dict(self._vec._batch.state(self._i))

    @property
    def config(self) -> dict[str, Any]:
        return dict(self._vec._batch.config)

    @property
    def constants(self) -> dict[str, float]:
        return dict(self._vec._batch.constants)


def _fresh_seed() -> int:
    """An OS-entropy seed below 2**62 (what an unseeded SB3 reset uses)."""
    return int(np.random.SeedSequence().generate_state(1, dtype=np.uint64)[0] >> np.uint64(2))


def _reset_batch(
    batch: _core.BatchEnv, seed: Optional[int], options: list[dict[str, float]]
) -> tuple[NDArray[np.float32], dict[str, Any]]:
    """``batch.reset(seed, ...)`` with per-env start options (env i: ``options[i]``, any subset of
    the keys): the observations and the packed infos. The core takes whole columns; where some
    envs give a key and others do not, the others' values are those they draw: a reset draws
    every start variable whatever is given, so a first reset without options, undone, yields
    them. On an error the batch is unchanged."""
    keys = sorted({k for o in options for k in o})
    if all(len(o) == len(keys) for o in options):
        obs, info = batch.reset(seed, **{k: np.array([o[k] for o in options], dtype=np.float64) for k in keys})
        return obs, info
    before = batch.get_state()
    batch.reset(seed)
    drawn = [batch.state(i) for i in range(len(options))]
    batch.set_state(before)
    cols = {k: np.array([o.get(k, float(d[k])) for o, d in zip(options, drawn)], dtype=np.float64) for k in keys}
    obs, info = batch.reset(seed, **cols)
    return obs, info


class SkimmerVecEnv(VecEnv):
    """``n_envs`` envs of ``task`` stepped in Rust on ``threads`` workers (``None``: all cores)."""

    def __init__(
        self,
        n_envs: int,
        task: str = "takeoff",
        *,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
        config_path: Optional[str] = None,
        **config: Any,
    ) -> None:
        # the core checks n_envs and threads (an integer in range: TypeError or ValueError)
        self._batch = _core.BatchEnv(task, n_envs, plain_config(config), config_path, threads, "same_step")
        first_seed = check_seed(seed, self._batch.num_envs)
        obs_space, act_space = single_spaces()
        self.num_envs = self._batch.num_envs
        self._views = [EnvView(self, i) for i in range(self.num_envs)]  # before VecEnv asks for render_mode
        super().__init__(self.num_envs, obs_space, act_space)
        self.task = task
        # SB3's pending seeds and options (VecEnv._seeds / _options): the next reset()'s only.
        if first_seed is not None:
            self._seeds = [first_seed + i for i in range(self.num_envs)]
        self._options: list[dict[str, float]] = [{} for _ in range(self.num_envs)]
        self._actions: Optional[NDArray[Any]] = None
        self._ep_ret = np.zeros(self.num_envs)
        self._ep_len = np.zeros(self.num_envs, dtype=np.int64)
        self._t0 = time.perf_counter()
        self._steps = 0  # step() calls since the VecEnv was made (each env's Monitor total_steps)
        self._fresh_states = self.get_state()  # the states of never-reset envs
        self._reset_once = False  # False until the envs' streams are seeded (first reset or a restore)

    # --- VecEnv interface ----------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        seed = self._seeds[0]
        if seed is None and not self._reset_once:
            seed = _fresh_seed()
        obs, info = _reset_batch(self._batch, seed, self._options)
        # Seeds and options are only used once, as in SB3
        self._reset_seeds()
        self._reset_options()
        self._reset_once = True
        self._ep_ret[:] = 0.0
        self._ep_len[:] = 0
        self.reset_infos = info_dicts(info)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        refuse_masked("actions", actions)
        a = np.asarray(actions)
        n = self.num_envs
        # One row per env, as SB3's policies give them: a (2, n) array has 2n values too, and
        # reshaped it would pair env i with the wrong values.
        if a.ndim == 0 or a.shape[0] != n or a[0].size != 2:
            raise ValueError(f"actions must have shape ({n}, 2) (one row per env), got {a.shape}")
        self._actions = a.reshape(n, 2)  # its dtype and values are checked in the core

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        done_before = self._batch.steps
        try:
            out = self._batch.step(self._actions)
        except KeyboardInterrupt:
            # Ctrl-C stops a step in the core with no env moved; but one that comes as the step
            # returns is raised here after the batch stepped: count that step all the same.
            if self._batch.steps != done_before:
                self._actions = None
                self._account(*self._batch.last_step())
            raise
        self._actions = None
        return self._account(*out)

    def _account(
        self,
        obs: NDArray[np.float32],
        rew: NDArray[np.float64],
        term: NDArray[np.bool_],
        trunc: NDArray[np.bool_],
        info: dict[str, Any],
        _reset: NDArray[np.bool_],
        final_obs: Optional[NDArray[np.float32]],
        final_info: Optional[dict[str, Any]],
    ) -> VecEnvStepReturn:
        """The episode statistics and SB3's infos of one batch step."""
        assert final_obs is not None and final_info is not None  # same-step batch
        self._ep_ret += rew
        self._ep_len += 1
        done = term | trunc
        infos = info_dicts(info)
        time_limit = (trunc & ~term).tolist()
        self._steps += 1
        if done.any():
            # SB3's convention: a done env reports the info of the step that ended its episode
            # (the batch's final info), and its reset's (the batch's info) goes to reset_infos,
            # as DummyVecEnv's autoreset does.
            final = info_dicts(final_info)
            now = time.perf_counter() - self._t0
            for i in np.flatnonzero(done).tolist():
                self.reset_infos[i] = infos[i]
                d = infos[i] = final[i]
                d["terminal_observation"] = final_obs[i].copy()
                ret, length = float(self._ep_ret[i]), int(self._ep_len[i])
                d["episode"] = {"r": ret, "l": length, "t": round(now, 6)}
                view = self._views[i]
                view.episode_returns.append(ret)
                view.episode_lengths.append(length)
                view.episode_times.append(now)
                self._ep_ret[i] = 0.0
                self._ep_len[i] = 0
        for d, tl in zip(infos, time_limit):
            d["TimeLimit.truncated"] = tl
        return obs, rew.astype(np.float32), done, infos

    def close(self) -> None:
        self._actions = None

    def seed(self, seed: Optional[int] = None) -> Sequence[Optional[int]]:
        """Seeds the next ``reset()`` (env i: ``seed + i``, all in ``[0, 2**64)``; ``None``: a fresh
        random seed). Returns the per-env seeds."""
        s = _fresh_seed() if seed is None else check_seed(seed, self.num_envs)
        assert s is not None
        self._seeds = [s + i for i in range(self.num_envs)]
        return list(self._seeds)

    def set_options(self, options: Optional[Union[list[dict[str, Any]], dict[str, Any]]] = None) -> None:
        """Start options for the next ``reset()`` only, as SB3's ``VecEnv.set_options``: a dict
        for every env (a value may also be an array of one number per env), a list of one dict
        (or ``None``) per env; keys ``y``, ``ydot``, ``xdot``, ``x`` (SI, finite). An env that
        gives no value for a key draws it as usual. ``None`` clears them. Checked at once
        (including the core's checks of a start, e.g. ``y`` above the meniscus): ``ValueError``
        naming the bad value, and the pending options are left as they were."""
        per_env = self._per_env_options(options)
        probe = copy.deepcopy(self._batch)  # a dry run of the next reset on a copy
        _reset_batch(probe, self._seeds[0] if self._seeds[0] is not None else 0, per_env)
        self._options = per_env

    def _per_env_options(self, options: Any) -> list[dict[str, float]]:
        n = self.num_envs
        if options is None:
            return [{} for _ in range(n)]
        if isinstance(options, Mapping):
            cols = start_columns(options, n)
            return [{k: float(c[i]) for k, c in cols.items()} for i in range(n)]
        if not isinstance(options, (list, tuple)):
            raise ValueError(f"options must be a dict, a list of {n} dicts or None, got {options!r}")
        if len(options) != n:
            raise ValueError(f"{len(options)} per-env options for {n} envs (one dict, or None, per env)")
        out: list[dict[str, float]] = []
        for i, o in enumerate(options):
            if o is not None and not isinstance(o, Mapping):
                raise ValueError(f"options of env {i} must be a dict or None, got {o!r}")
            try:
                out.append({k: start_value(k, v) for k, v in start_options(o).items()})
            except ValueError as e:
                raise ValueError(f"options of env {i}: {e}") from None
        return out

    # --- exact replay --------------------------------------------------------------------------
    def get_state(self) -> list[bytes]:
        """Every env's exact state (the same states as :meth:`skimmer.vector.SkimmerVectorEnv.get_state`)."""
        return [bytes(b) for b in self._batch.get_state()]

    def set_state(self, states: Sequence[StateBytes]) -> None:
        """Restores a :meth:`get_state` (one bytes-like state per env) of a batch of the same
        config: this VecEnv becomes that one. The next steps are bit-identical, and so is the
        next ``reset()``: without a seed it continues the restored streams. Pending seeds and
        options (:meth:`seed`, :meth:`set_options`, the constructor's ``seed``) are not part of
        the state and are dropped; the ``episode`` statistics of the infos count from the
        restore. Restoring never-reset envs gives a new VecEnv (its first unseeded reset draws a
        fresh seed). On a bad state (or count) nothing changes."""
        if isinstance(states, (bytes, bytearray, memoryview, str)):
            raise TypeError("states must be a list of per-env states (from get_state())")
        bs = [state_bytes(b) for b in states]
        self._batch.set_state(bs)
        self._reset_once = bs != self._fresh_states
        self._reset_seeds()
        self._reset_options()
        self._ep_ret[:] = 0.0
        self._ep_len[:] = 0

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self._views[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            setattr(self._views[i], attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        return [getattr(self._views[i], method_name)(*method_args, **method_kwargs) for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """True for SB3's ``Monitor`` (and its bases), as for a DummyVecEnv of Monitor-wrapped
        envs: the infos carry Monitor's ``episode`` and the envs its statistics; False else."""
        wrapped = isinstance(wrapper_class, type) and issubclass(Monitor, wrapper_class)
        return [wrapped for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[Optional[np.ndarray]]:
        return [None for _ in range(self.num_envs)]

    def _get_indices(self, indices: VecEnvIndices) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices


# --- the initial mean action (an rl-zoo3 callback) ----------------------------------------------
def set_action_bias(model: Any, bias: Sequence[float]) -> None:
    """Sets ``model``'s mean action to ``bias`` (``[a_q, a_p]`` in [-1, 1]) and scales the weights
    of that layer by 0.01, so the policy starts from (nearly) the same action everywhere.

    PPO / A2C: the Gaussian mean's layer (``action_net``) gets ``bias`` as its bias; SAC / TD3: the
    actor's ``mu`` gets ``atanh(bias)`` (tanh-squashed), and the target actor follows. An sbx-rl
    (JAX) model: the same on its flax parameters (:func:`_set_jax_action_bias`)."""
    if _is_jax_policy(model.policy):
        _set_jax_action_bias(model, bias)
        return
    import torch

    b = torch.as_tensor(list(bias), dtype=torch.float32)
    pol = model.policy
    if hasattr(pol, "action_net"):  # PPO, A2C: Gaussian mean = action_net(latent)
        layer = pol.action_net
    elif hasattr(pol, "actor") and hasattr(pol.actor, "mu"):  # SAC: tanh(mu(latent)); TD3: actor.mu is a Sequential
        layer = pol.actor.mu
        b = torch.atanh(b.clamp(-0.995, 0.995))
        if isinstance(layer, torch.nn.Sequential):
            layer = [m for m in layer if isinstance(m, torch.nn.Linear)][-1]
    else:
        raise ValueError(f"an action bias is not supported for {type(pol).__name__}")
    with torch.no_grad():
        layer.bias.copy_(b)
        layer.weight.mul_(0.01)
    if hasattr(pol, "actor_target"):
        pol.actor_target.load_state_dict(pol.actor.state_dict())


def _is_jax_policy(policy: Any) -> bool:
    """An sbx-rl policy: its networks are flax modules whose parameters live in ``actor_state``."""
    return hasattr(policy, "actor_state") and type(policy).__module__.split(".", 1)[0] == "sbx"


def _set_jax_action_bias(model: Any, bias: Sequence[float]) -> None:
    """:func:`set_action_bias` for an sbx-rl model: the actor's mean layer is the flax ``Dense``
    after its hidden layers (``Dense_<len(net_arch_pi)>``: PPO's action mean, SAC's mean before the
    tanh, TD3's output before the tanh); its bias becomes ``bias`` (``atanh(bias)`` where the policy
    squashes its output) and its kernel is scaled by 0.01; a target actor (TD3) gets the same."""
    import jax.numpy as jnp
    from flax.core import unfreeze

    pol = model.policy
    state = pol.actor_state
    params = unfreeze(state.params)  # mutable nested dicts, a copy
    layers = params["params"]
    name = f"Dense_{len(pol.net_arch_pi)}"
    n_act = int(np.prod(model.action_space.shape))
    if name not in layers or tuple(layers[name]["bias"].shape) != (n_act,):
        raise ValueError(
            f"an action bias is not supported for {type(pol).__name__}: no layer {name} of {n_act} outputs"
        )
    b = jnp.asarray(list(bias), dtype=jnp.float32)
    if pol.squash_output:  # SAC, TD3: tanh(mean)
        b = jnp.arctanh(jnp.clip(b, -0.995, 0.995))
    layers[name] = {
        **layers[name],
        "bias": b.astype(layers[name]["bias"].dtype),
        "kernel": layers[name]["kernel"] * 0.01,
    }
    changes: dict[str, Any] = {"params": params}
    if hasattr(state, "target_params"):
        changes["target_params"] = params
    pol.actor_state = state.replace(**changes)


def _has_trained(model: Any) -> bool:
    """Whether ``model``'s optimizers have stepped (a loaded model trained before)."""
    pol = model.policy
    if _is_jax_policy(pol):
        return int(pol.actor_state.step) > 0
    import torch

    opts = [getattr(m, "optimizer", None) for m in pol.modules()]
    return any(isinstance(o, torch.optim.Optimizer) and o.state for o in opts)


class ActionBiasInit(BaseCallback):  # type: ignore[misc, unused-ignore]
    """Starts the policy at the mean action ``bias`` (``[a_q, a_p]`` in [-1, 1]): an rl-zoo3
    ``callback`` entry, ``- skimmer.sb3.ActionBiasInit: {bias: [1.0, -1.0]}`` (see
    :func:`set_action_bias`).

    Applied at the start of training, before the first action, to a model whose optimizers have not
    stepped yet: a loaded model trained further (rl-zoo3 ``--trained-agent``) keeps its weights.
    Works for stable-baselines3 (torch) and sbx-rl (JAX) models alike.
    """

    def __init__(self, bias: Sequence[float], verbose: int = 0) -> None:
        super().__init__(verbose)
        self.bias = [float(b) for b in bias]

    def _on_training_start(self) -> None:
        if _has_trained(self.model):  # trained already (loaded)
            if self.verbose:
                print("ActionBiasInit: the model has been trained; bias left as it is")
            return
        set_action_bias(self.model, self.bias)

    def _on_step(self) -> bool:
        return True
