"""Batched RCC envs: N single envs whose control periods run in one compiled call, threads over the envs
(:func:`~impedance_envs.rcc.sim.run_batch`, the same compiled loop per env as the single env's
:meth:`~impedance_envs.rcc.sim.RccSim.run`), so env ``i`` equals the single env bit for bit.

``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` builds them. The action
mapping before the periods and the bookkeeping, reward and observation after them are the single env's own
methods (``_act``, ``_finish_step``: the compiled pieces of :mod:`~impedance_envs.rcc.envs.kernel`), per env.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from impedance_envs._validation import check_action, check_options
from impedance_envs.rcc.envs.base import ACTION_NAMES, _RccEnv
from impedance_envs.rcc.envs.contact import RccContactEnv
from impedance_envs.rcc.envs.deburr import RccDeburrEnv
from impedance_envs.rcc.sim import run_batch

# Read by libgomp when numba first starts its thread pool (the batched call): busy-waiting threads are 10-30x
# slower on oversubscribed cores. Set OMP_WAIT_POLICY yourself to override.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def _batch_infos(infos: list, n: int) -> dict[str, Any]:
    """The per-env info dicts (None: no info) batched as gymnasium's vector envs do (``VectorEnv._add_info``): per
    key an array over the envs (numbers and arrays by their type, dicts recursively, anything else and
    ``final_obs`` as objects) and its ``_key`` mask; one pass per key instead of per env and key."""
    out: dict[str, Any] = {}
    for key in dict.fromkeys(k for info in infos if info for k in info):
        rows = [i for i in range(n) if infos[i] and key in infos[i]]
        values = [infos[i][key] for i in rows]
        v0 = values[0]
        if isinstance(v0, dict):
            sub: list = [None] * n
            for i, v in zip(rows, values, strict=True):
                sub[i] = v
            array: Any = _batch_infos(sub, n)
        elif key != "final_obs" and (type(v0) in (int, float, bool) or isinstance(v0, np.number)):
            array = np.zeros(n, dtype=type(v0))
            array[rows] = values
        elif key != "final_obs" and isinstance(v0, np.ndarray):
            array = np.zeros((n, *v0.shape), dtype=v0.dtype)
            array[rows] = values
        else:
            array = np.full(n, None, dtype=object)
            for i, v in zip(rows, values, strict=True):
                array[i] = v
        mask = np.zeros(n, dtype=bool)
        mask[rows] = True
        out[key], out[f"_{key}"] = array, mask
    return out


class _RccVectorEnv(VectorEnv):
    """N copies of ``env_class`` stepped together (module docstring).

    Env ``i`` reset with ``seed=s`` equals the single env reset with ``seed=s + i`` (a list seeds each env).
    Autoreset follows ``autoreset_mode`` (default NEXT_STEP, gymnasium's default; SAME_STEP returns the reset
    observation and puts the final one in ``info["final_obs"]`` and the final info in ``info["final_info"]``).
    Infos are the single envs' infos batched as gymnasium's vector envs do (an array per key with its ``_key``
    mask; ``info["metrics"]`` at every episode end). ``max_episode_steps`` (from the registry) truncates an
    episode that reaches it, as gymnasium's TimeLimit does around the single env.

    Action validation: ``step`` raises ValueError, naming the env row and the index within it
    (``actions[3, 1] (env 3, index 1, 'H_t')``), for actions that are not a real numeric array of exactly
    ``(num_envs, 3)`` or that hold a NaN or infinite element; finite values outside [-1, 1] are clipped (the
    check of the single env, :func:`impedance_envs._validation.check_action`).
    """

    env_class: type[_RccEnv]
    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP, **kwargs):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        mode = AutoresetMode(autoreset_mode)
        if mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode DISABLED is not supported; use NEXT_STEP or SAME_STEP")
        if kwargs.get("render_mode") is not None:
            raise ValueError("render_mode is for the single env")
        cap = kwargs.pop("max_episode_steps", None)
        if cap is not None and (isinstance(cap, bool) or not isinstance(cap, (int, np.integer)) or cap < 1):
            raise ValueError(f"max_episode_steps must be None or an integer >= 1, got {cap!r}")
        self.num_envs = int(num_envs)
        self.envs = [self.env_class(**kwargs) for _ in range(self.num_envs)]
        if not all(e.sim.native for e in self.envs):
            raise ValueError("the batched RCC env needs the compiled loop (MuJoCo's shared library was not found)")
        self.metadata = dict(self.metadata, autoreset_mode=mode)
        self.step_cap = None if cap is None else int(cap)
        self.single_observation_space = self.envs[0].observation_space
        self.single_action_space = self.envs[0].action_space
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._ptrs = np.stack([e.sim.address_row for e in self.envs])
        self._commands = np.zeros((self.num_envs, 8))
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        self._last_obs = np.zeros((self.num_envs, *self.single_observation_space.shape), dtype=np.float32)

    def __getstate__(self):
        state = self.__dict__.copy()
        del state["_ptrs"]  # addresses: rebuilt from the unpickled simulators
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._ptrs = np.stack([e.sim.address_row for e in self.envs])

    def _reset_env(self, i: int, seed=None, options=None):
        obs, info = self.envs[i].reset(seed=seed, options=options)
        self._ptrs[i] = self.envs[i].sim.address_row  # a reset may give the sim a new environment
        self._needs_reset[i] = False
        return obs, info

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed list must have {self.num_envs} entries, got {len(seeds)}")
        options = check_options(options)
        mask = options.pop("reset_mask", None)
        rows = range(self.num_envs) if mask is None else np.flatnonzero(mask)
        obs = self._last_obs.copy()
        infos: list = [None] * self.num_envs
        for i in rows:
            obs[i], infos[i] = self._reset_env(i, seeds[i], options or None)
        self._last_obs = obs
        return obs.copy(), _batch_infos(infos, self.num_envs)

    def step(self, actions):
        actions = check_action(actions, (self.num_envs, 3), name="actions", labels=ACTION_NAMES)
        mode = self.metadata["autoreset_mode"]
        pending = np.flatnonzero(self._needs_reset) if mode == AutoresetMode.NEXT_STEP else np.zeros(0, int)
        stepping = np.setdiff1d(np.arange(self.num_envs), pending)
        for i in stepping:
            self._commands[i] = self.envs[i]._act(*(float(v) for v in actions[i].tolist()))
        run_batch(self._ptrs[stepping], self._commands[stepping])
        obs = np.zeros((self.num_envs, *self.single_observation_space.shape), dtype=np.float32)
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        infos: list = [None] * self.num_envs
        for i in stepping:
            o, r, term, trunc, info = self.envs[i]._finish_step()
            if self.step_cap is not None and not (term or trunc) and self.envs[i].step_count >= self.step_cap:
                trunc = True
            obs[i], rewards[i], terminated[i], truncated[i] = o, r, term, trunc
            if (term or trunc) and mode == AutoresetMode.SAME_STEP:
                obs[i], reset_info = self._reset_env(i)
                info = {**reset_info, "final_obs": o, "final_info": info}  # gymnasium's SAME_STEP
            elif term or trunc:
                self._needs_reset[i] = True
            infos[i] = info
        for i in pending:  # gymnasium's NEXT_STEP: this step's transition is the reset
            obs[i], infos[i] = self._reset_env(i)
        self._last_obs = obs
        return obs.copy(), rewards, terminated, truncated, _batch_infos(infos, self.num_envs)

    def close_extras(self, **kwargs):
        for e in self.envs:
            e.close()


class RccContactVectorEnv(_RccVectorEnv):
    """Batched :class:`~impedance_envs.rcc.envs.contact.RccContactEnv` (``RccContact-v0``); see the base class."""

    env_class = RccContactEnv


class RccDeburrVectorEnv(_RccVectorEnv):
    """Batched :class:`~impedance_envs.rcc.envs.deburr.RccDeburrEnv` (``RccDeburr-v0``); see the base class."""

    env_class = RccDeburrEnv
