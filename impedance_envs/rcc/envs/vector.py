"""Batched RCC envs: N single envs whose whole steps run in one compiled call, threads over the envs
(:func:`~impedance_envs.rcc.envs.kernel.contact_step_batch`, :func:`~impedance_envs.rcc.envs.kernel.deburr_step_batch`:
per env the single env's compiled step function), so env ``i`` equals the single env bit for bit.

``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` builds them. Python keeps what
the single env keeps in Python, per env and only for the envs whose episode ends in the step (the single env's
``_outputs``: the metrics and, on RccContact, the success term) or that reset; the other envs' rewards and infos
are read from the kernel's output rows as arrays (the entries named by the env class's ``FINISH_INFO``).
An env class whose step pieces are not the compiled ones (a subclass overriding ``_act`` or ``_finish_step``,
such as the Python references of the tests) is stepped per env through those pieces instead.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv

from impedance_envs._validation import check_action, check_options
from impedance_envs.rcc.envs import kernel as K
from impedance_envs.rcc.envs.base import ACTION_NAMES, _RccEnv
from impedance_envs.rcc.envs.contact import RccContactEnv
from impedance_envs.rcc.envs.deburr import RccDeburrEnv
from impedance_envs.rcc.sim import run_batch

# Read by libgomp when numba first starts its thread pool (the batched call): busy-waiting threads are 10-30x
# slower on oversubscribed cores. Set OMP_WAIT_POLICY yourself to override.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
_NO_SCRATCH = np.zeros(1)  # the scratch row of an env that has none (RccContact)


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
    #: the env class whose compiled step the batch kernel runs, the kernel and the types of its output columns
    compiled_class: type[_RccEnv]
    _step_batch: Any
    _finish_types: tuple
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
        self._commands = np.zeros((self.num_envs, 8))
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        self._last_obs = np.zeros((self.num_envs, *self.single_observation_space.shape), dtype=np.float32)
        cls = self.env_class
        self._fused = all(getattr(cls, m) is getattr(self.compiled_class, m) for m in ("_act", "_finish_step"))
        # per env: the stability bound info["stability_bound"] reports (constant) and the episode's actual bound
        self._bound_objects = np.full(self.num_envs, None, dtype=object)
        for i, e in enumerate(self.envs):
            self._bound_objects[i] = e._bound
        self._episode_bounds = np.zeros((self.num_envs, 2))
        self._bind_addresses()

    def _bind_addresses(self) -> None:
        """The rows of addresses the batch kernels read: each simulator's and each env's step arrays (K.B_*)."""
        self._ptrs = np.stack([e.sim.address_row for e in self.envs])
        self._bufs = np.zeros((self.num_envs, K.N_B), dtype=np.intp)
        for i in range(self.num_envs):
            self._bind_env(i)

    def _bind_env(self, i: int) -> None:
        e = self.envs[i]
        self._ptrs[i] = e.sim.address_row  # a reset may give the sim a new environment
        scratch = getattr(e, "_scratch", _NO_SCRATCH)
        for a in (e._e, e._hist, scratch):
            if not (a.dtype == np.float64 and a.flags.c_contiguous):
                raise RuntimeError("the env's step arrays must be contiguous float64")  # pragma: no cover
        self._bufs[i] = (e._e.ctypes.data, e._hist.ctypes.data, e._hist.shape[0], scratch.ctypes.data,
                         scratch.shape[0])

    def __getstate__(self):
        state = self.__dict__.copy()
        del state["_ptrs"], state["_bufs"]  # addresses: rebuilt from the unpickled envs
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._bind_addresses()

    def _reset_env(self, i: int, seed=None, options=None):
        env = self.envs[i]
        obs, info = env.reset(seed=seed, options=options)
        self._bind_env(i)
        self._episode_bounds[i] = env._step_bound  # the episode's bound, taken by the reset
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
        if self._fused:
            return self._step_fused(actions)
        return self._step_per_env(actions)

    def _step_fused(self, actions):
        """One step of every env in one compiled call (module docstring)."""
        n, mode = self.num_envs, self.metadata["autoreset_mode"]
        if mode == AutoresetMode.NEXT_STEP:
            pending, stepping = np.flatnonzero(self._needs_reset), np.flatnonzero(~self._needs_reset)
        else:
            pending, stepping = np.zeros(0, int), np.arange(n)
        obs = np.zeros((n, *self.single_observation_space.shape), dtype=np.float32)
        out = np.zeros((n, len(self._finish_types) + 1))
        self._step_batch(self._ptrs, self._bufs, stepping, np.asarray(actions, dtype=np.float64), obs, out)
        hist_col = len(self._finish_types) - 1
        for i in stepping[out[stepping, hist_col] >= self._bufs[stepping, K.B_N_HIST]]:
            env = self.envs[i]
            env._hist = env._grown(env._hist, int(out[i, hist_col]))
            self._bind_env(i)
        terminated, truncated = self._flags(out)
        if self.step_cap is not None:
            capped = ~(terminated | truncated) & (out[:, -1] >= self.step_cap)
            capped[pending] = False
            truncated = truncated | capped
        rewards = self._rewards(out)
        ending = terminated | truncated
        infos: list = [None] * n
        for i in np.flatnonzero(ending):  # the single env's own end of step: metrics, success term
            row = tuple(t(v) for t, v in zip(self._finish_types, out[i, :-1].tolist(), strict=True))
            o, rewards[i], _, _, info = self.envs[i]._outputs(row, obs[i])
            if mode == AutoresetMode.SAME_STEP:
                o = o.copy()
                obs[i], reset_info = self._reset_env(i)
                info = {**reset_info, "final_obs": o, "final_info": info}  # gymnasium's SAME_STEP
            else:
                self._needs_reset[i] = True
            infos[i] = info
        for i in pending:  # gymnasium's NEXT_STEP: this step's transition is the reset
            obs[i], infos[i] = self._reset_env(i)
        regular = np.zeros(n, dtype=bool)
        regular[stepping] = True
        regular &= ~ending
        info = self._regular_infos(out, regular) if regular.any() else {}
        special = _batch_infos(infos, n)  # the ending and the reset envs' entries
        for key, value in special.items():
            if key.startswith("_"):
                continue
            mask = special[f"_{key}"]
            if key in info:
                info[key][mask] = value[mask]
                info[f"_{key}"] |= mask
            else:
                info[key], info[f"_{key}"] = value, mask
        self._last_obs = obs
        return obs.copy(), rewards, terminated, truncated, info

    def _regular_infos(self, out: np.ndarray, rows: np.ndarray) -> dict[str, Any]:
        """The batched infos of the envs ``rows`` (a mask) whose episode goes on, as the single env's ``_outputs``
        makes them, from the kernel's output rows: the ``FINISH_INFO`` entries, the constants of a step that does
        not end the episode, ``stability_bound`` and ``stability_violation`` (:meth:`_RccEnv._violation`)."""
        n = self.num_envs
        info: dict[str, Any] = {}
        for key, c in self.env_class.FINISH_INFO.items():
            t = self._finish_types[c]
            a = np.zeros(n, dtype=np.float64 if t is float else t)
            a[rows] = out[rows, c] if t is float else out[rows, c] != 0.0
            info[key], info[f"_{key}"] = a, rows.copy()
        for key, v in self._regular_constants.items():
            a = np.zeros(n, dtype=type(v))
            a[rows] = v
            info[key], info[f"_{key}"] = a, rows.copy()
        bounds = self._bound_objects.copy()
        bounds[~rows] = None
        cols = self.env_class.FINISH_INFO
        violation = ((out[:, cols["h_n"]] > self._episode_bounds[:, 0])
                     | (out[:, cols["h_t"]] > self._episode_bounds[:, 1])) & rows
        info["stability_bound"], info["_stability_bound"] = bounds, rows.copy()
        info["stability_violation"], info["_stability_violation"] = violation, rows.copy()
        return info

    def _step_per_env(self, actions):
        """One step through the env class's own pieces, per env (module docstring)."""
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

    env_class = compiled_class = RccContactEnv
    _step_batch = staticmethod(K.contact_step_batch)
    _finish_types = K.CONTACT_FINISH_TYPES
    _regular_constants = {"reward_success": 0.0}  # a step that does not end the episode misses no success

    @staticmethod
    def _flags(out):
        return out[:, 1] != 0.0, out[:, 2] != 0.0  # terminated: diverged; truncated

    def _rewards(self, out):
        return self.env_class._reward(out[:, 3], out[:, 4], out[:, 5], 0.0, out[:, 6])


class RccDeburrVectorEnv(_RccVectorEnv):
    """Batched :class:`~impedance_envs.rcc.envs.deburr.RccDeburrEnv` (``RccDeburr-v0``); see the base class."""

    env_class = compiled_class = RccDeburrEnv
    _step_batch = staticmethod(K.deburr_step_batch)
    _finish_types = K.DEBURR_FINISH_TYPES
    _regular_constants: dict = {}

    @staticmethod
    def _flags(out):
        return (out[:, 1] != 0.0) | (out[:, 2] != 0.0), out[:, 3] != 0.0  # terminated: diverged or completed

    @staticmethod
    def _rewards(out):
        return out[:, 0].copy()
