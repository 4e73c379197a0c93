"""Baselines for the active RCC environments (Kazerooni 1988) as SB3-style policies.

* :class:`RccFixedHBaseline` -- the paper's fixed compensator of Section VI-B1 of the env's device
  (``env.params``; by default ``params.ENV_PARAMS``, the sum_consistent reading: H_n = 0.194,
  H_t = 0.01 in/lbf), constant (no low-pass).
* :class:`RccContactModelBaseline` -- RccContact only: the constant H_n that (10) with a spring wall,
  F = (r - d_w) / (S_n + H_n + 1/E), gives for the observed target force at mid-range wall distance
  and stiffness; the paper's design rule "choose H so that (S + H)^-1 is the desired stiffness".
"""

from __future__ import annotations

import math

import numpy as np

from impedance_envs.rcc.control import compensator_for_force
from impedance_envs.rcc.envs import RccContactEnv


class _ConstantPolicy:
    def __init__(self, env):
        self.env = env.unwrapped
        self.action_space = env.action_space
        self.observation_space = env.observation_space

    def _action(self, obs: np.ndarray) -> np.ndarray:  # one observation -> one action
        raise NotImplementedError

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32)
        if obs.ndim == 1:
            return self._action(obs), state
        return np.stack([self._action(o) for o in obs]), state


class RccFixedHBaseline(_ConstantPolicy):
    """The paper's fixed H (Section VI-B1) in every step, any RCC env."""

    def __init__(self, env):
        super().__init__(env)
        p = self.env.params
        self._a = self.env.h_to_action(p.paper_normal_compensator, p.paper_tangential_compensator, 200.0)

    def _action(self, obs):
        return self._a.copy()


class RccContactModelBaseline(_ConstantPolicy):
    """H_n from (10) with a spring wall at mid-range distance and stiffness (RccContact only)."""

    def __init__(self, env):
        super().__init__(env)
        if not isinstance(self.env, RccContactEnv):
            raise ValueError(f"env must be RccContact, got {type(self.env).__name__}")
        e = self.env
        self._gains = e.gains
        self._travel = e.COMMAND_MAX - 0.5 * (e.WALL_RANGE[0] + e.WALL_RANGE[1])
        self._E = math.sqrt(e.STIFFNESS_RANGE[0] * e.STIFFNESS_RANGE[1])  # geometric mid-range
        self._h_t = e.params.paper_tangential_compensator

    def _action(self, obs):
        target = max(float(obs[3]) * 2.0, 1e-3)  # observation 3 is F* / 2 N
        h_n = max(compensator_for_force(self._gains, 1, self._travel, target, self._E), 0.0)
        return self.env.h_to_action(h_n, self._h_t, 200.0)
