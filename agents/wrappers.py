"""Wrappers that help learning (observation history, reward shaping), selectable by name from a
hyperparameter file.

``wrappers: [{history: {length: 4}}]`` in ``train/hyperparams/<algo>.yml`` wraps every training and
evaluation env the same way (the wrapper list is saved in the run's config.yaml, and ``eval.compare``
rebuilds it from there).
"""

from __future__ import annotations

from collections import deque

import gymnasium as gym
import numpy as np


class ObservationHistory(gym.ObservationWrapper):
    """Concatenate the last ``length`` observations (newest last) into one flat ``Box``.

    Contact with an unknown object shows in the sensors only as a change: a kink in the measured finger
    position, a step in the differentiator outputs and motor current. A memoryless MLP sees one sample; with
    a short history it sees the derivative and can detect the impact within a few agent periods. At reset the
    history is filled with the first observation (no made-up zeros).
    """

    def __init__(self, env: gym.Env, length: int = 4):
        super().__init__(env)
        if not isinstance(env.observation_space, gym.spaces.Box) or len(env.observation_space.shape) != 1:
            raise TypeError(f"ObservationHistory needs a flat Box observation, got {env.observation_space}")
        if length < 1:
            raise ValueError(f"length must be >= 1, got {length}")
        self.length = int(length)
        space = env.observation_space
        self.observation_space = gym.spaces.Box(
            low=np.tile(space.low, self.length), high=np.tile(space.high, self.length), dtype=space.dtype
        )
        self._frames: deque = deque(maxlen=self.length)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._frames.clear()
        for _ in range(self.length):
            self._frames.append(obs)
        return self.observation(None), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._frames.append(obs)
        return self.observation(None), reward, terminated, truncated, info

    def observation(self, observation):
        return np.concatenate(list(self._frames)).astype(self.observation_space.dtype, copy=False)


class ForceBandBonus(gym.Wrapper):
    """Training-time shaping for the grasp: ``+weight`` in every step whose mean contact force is within
    ``band`` (relative) of the target, logged as ``info["reward_band"]``.

    The env's own force term, -|F - F_t|/F_t, is almost as happy with 10 % as with 1 % error, while the ``settle_time``
    metric counts settling only within 5 % (from then on); this bonus rewards exactly being inside the band. It reads
    the true contact force from ``info["privileged"]`` (gripper; RccContact: the measured normal force
    ``info["contact_force"]`` against ``env.target_force``) -- reward only, never the observation -- and leaves
    ``info["metrics"]`` untouched, so evaluation is unaffected.
    """

    def __init__(self, env: gym.Env, band: float = 0.05, weight: float = 1.0):
        super().__init__(env)
        self.band, self.weight = float(band), float(weight)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        u = self.env.unwrapped
        episode = getattr(u, "episode", None) or {}
        # the gripper's episode dict and privileged force; RccContact's target_force and measured force
        target = episode.get("target_force", getattr(u, "target_force", None))
        force = info.get("privileged", {}).get("contact_force", info.get("contact_force"))
        bonus = 0.0
        if target and force is not None:
            f = float(np.mean(force))
            bonus = self.weight if abs(f - target) <= self.band * target else 0.0
        info["reward_band"] = bonus
        return obs, reward + bonus, terminated, truncated, info


class RewardTermWeights(gym.Wrapper):
    """Training-time reweighting of the env's named reward terms: ``reward + sum_k (w_k - 1) info[k]``.

    The envs report each term of their reward in ``info`` (``reward_force``, ``reward_success``, ...). A sparse
    term with a large weight -- RccContact's -1 paid once at the end of an episode that missed ``success`` --
    dominates the variance of the return and hides the dense per-step terms from the value function; a weight
    of 0 removes it from training (a dense bonus such as :class:`ForceBandBonus` can stand in for it). Terms
    not listed keep weight 1; ``info["metrics"]`` is untouched, so evaluation is unaffected.
    """

    def __init__(self, env: gym.Env, weights: dict | None = None):
        super().__init__(env)
        self.weights = {str(k): float(v) for k, v in (weights or {}).items()}
        for k, w in self.weights.items():
            if not k.startswith("reward_") or not np.isfinite(w):
                raise ValueError(f"weights: expected reward_<term>: finite number, got {k}: {w}")

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        delta = sum((w - 1.0) * float(info.get(k, 0.0)) for k, w in self.weights.items())
        return obs, reward + delta, terminated, truncated, info


class NormalForcePenalty(gym.Wrapper):
    """Training-time penalty on the RCC's measured normal force above ``limit`` [N]:
    ``-weight * min((Fn - limit) / limit, 5) / N`` per step (N = the env's ``n_steps``), the form of RccDeburr's own
    ``reward_force`` (whose limit is 3 N) at a lower limit, logged as ``info["reward_force_penalty"]``.

    RccDeburr's reward scores the surface only and tolerates any force below 3 N, while its report guards the peak
    normal force; this term makes pressing harder than ``limit`` cost return during training. It reads the force
    sensor (``env.unwrapped.sim.force_reading``, what the agent observes too) and leaves ``info["metrics"]`` alone.
    """

    def __init__(self, env: gym.Env, limit: float = 1.3, weight: float = 1.0):
        super().__init__(env)
        if not (np.isfinite(limit) and limit > 0 and np.isfinite(weight)):
            raise ValueError(f"limit must be > 0 and weight finite, got limit={limit}, weight={weight}")
        self.limit, self.weight = float(limit), float(weight)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        u = self.env.unwrapped
        fn = float(u.sim.force_reading[1])
        pen = 0.0
        if np.isfinite(fn) and fn > self.limit:
            pen = -self.weight * min((fn - self.limit) / self.limit, 5.0) / u.n_steps
        info["reward_force_penalty"] = pen
        return obs, reward + pen, terminated, truncated, info


#: name in a hyperparameter file -> wrapper class (constructed as ``cls(env, **kwargs)``).
WRAPPERS = {"history": ObservationHistory, "force_band_bonus": ForceBandBonus, "reward_terms": RewardTermWeights,
            "normal_force_penalty": NormalForcePenalty}


def apply_wrappers(env: gym.Env, specs: list | None) -> gym.Env:
    """Wrap ``env`` by ``[{name: kwargs}, ...]`` (or plain names), innermost first."""
    for spec in specs or []:
        if isinstance(spec, str):
            name, kwargs = spec, {}
        else:
            ((name, kwargs),) = spec.items()
        if name not in WRAPPERS:
            raise ValueError(f"unknown wrapper {name!r}; known: {sorted(WRAPPERS)}")
        env = WRAPPERS[name](env, **(kwargs or {}))
    return env
