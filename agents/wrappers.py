"""Wrappers that help learning (observation history, reward shaping), selectable by name from a
hyperparameter file.

``wrappers: [{history: {length: 4}}]`` in ``train/hyperparams/<algo>.yml`` wraps every training and
evaluation env the same way (the wrapper list is saved in the run's config.yaml, and ``eval.compare``
rebuilds it from there). The batched gripper envs take the same list: :func:`apply_vec_wrappers` wraps their
SB3 VecEnv with the :data:`VEC_WRAPPERS` of the same names, which give the same observations and rewards.
"""

from __future__ import annotations

from collections import deque

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper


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


def _check_force_term(core, band: float, weight: float) -> None:
    """``band``/``weight`` are usable and ``core`` is a gripper task whose first reward term is the force term.

    The force term is -w*min(|F - F_t|/F_t, 2)/n (the env docstring's Rewards; w its weight, n the steps of
    the episode), so ``reward_force >= threshold`` holds exactly when the error is within ``band``. Reading the
    env's own term (identical bit for bit in the single and the batched env) rather than recomputing the
    error from the contact forces keeps the one formula in the kernel."""
    if not 0.0 < band < 2.0:
        raise ValueError(f"force_band_bonus: band must be in (0, 2) (the force term is clipped at 2), got {band!r}")
    if not np.isfinite(weight):
        raise ValueError(f"force_band_bonus: weight must be finite, got {weight!r}")
    task = getattr(core, "task", None)
    if task is None or not task.reward_terms or task.reward_terms[0] != "force":
        raise ValueError("force_band_bonus needs a gripper env whose first reward term is 'force' (GripperGrasp, "
                         "GripperTransport)")
    from impedance_envs.gripper.layout import K

    w = float(core.k[K.W0])
    if not w > 0:
        raise ValueError("force_band_bonus reads the env's force term: its reward weight must be > 0, got "
                         f"{w!r}")


def _force_term_threshold(core, band: float) -> np.ndarray:
    """Per row of ``core``: the ``reward_force`` value at a relative force error of exactly ``band``, -w*band/n
    with n the steps of the row's episode (the kernel's 1/n)."""
    from impedance_envs.gripper.layout import K, T

    return -float(core.k[K.W0]) * band / core.TASK[:, T.DONE]


class ForceBandBonus(gym.Wrapper):
    """Training-time shaping for the grasp: ``+weight`` in every step whose mean contact force is within
    ``band`` (relative) of the target, logged as ``info["reward_band"]``.

    The env's own force term, -|F - F_t|/F_t, is almost as happy with 10 % as with 1 % error, while the ``settle_time``
    metric counts settling only within 5 % (from then on); this bonus rewards exactly being inside the band. It reads
    the relative force error from the env's ``reward_force`` term (true contact forces: reward only, never the
    observation) and leaves ``info["metrics"]`` untouched, so evaluation is unaffected. :class:`VecForceBandBonus`
    is the same bonus on the batched env (equal bit for bit on the same seeds). On RccContact the env's force term
    is -min(|Fn - F*|/F*, 2)/N on the measured normal force (N = ``n_steps``), so the same threshold is -band/N
    (no bonus on a diverged step, whose force term is 0).
    """

    def __init__(self, env: gym.Env, band: float = 0.05, weight: float = 1.0):
        super().__init__(env)
        self.band, self.weight = float(band), float(weight)
        u = env.unwrapped
        self._core = getattr(u, "core", None)
        self._rcc_steps = None
        if self._core is None and "target_force" in getattr(u, "reset_option_keys", ()):  # RccContact
            if not 0.0 < self.band < 2.0 or not np.isfinite(self.weight):
                raise ValueError(f"force_band_bonus: band must be in (0, 2) and weight finite, got {band!r}, "
                                 f"{weight!r}")
            self._rcc_steps = int(u.n_steps)
        else:
            _check_force_term(self._core, self.band, self.weight)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self._rcc_steps is not None:
            ok = not info.get("diverged") and info["reward_force"] >= -self.band / self._rcc_steps
        else:
            ok = info["reward_force"] >= _force_term_threshold(self._core, self.band)[0]
        bonus = self.weight if ok else 0.0
        info["reward_band"] = bonus
        return obs, reward + bonus, terminated, truncated, info


class VecForceBandBonus(VecEnvWrapper):
    """:class:`ForceBandBonus` on an SB3 VecEnv over the batched gripper env (``infos[i]["reward_force"]``)."""

    def __init__(self, venv, band: float = 0.05, weight: float = 1.0):
        super().__init__(venv)
        self.band, self.weight = float(band), float(weight)
        inner = venv
        while not hasattr(inner, "core") and hasattr(inner, "venv"):  # through other VecEnv wrappers
            inner = inner.venv
        self._core = getattr(inner, "core", None)
        _check_force_term(self._core, self.band, self.weight)

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        rewards = np.array(rewards, copy=True)
        # the episode length of a row that was just reset is the same as its finished episode's
        threshold = _force_term_threshold(self._core, self.band)
        for i, info in enumerate(infos):
            bonus = self.weight if info["reward_force"] >= threshold[i] else 0.0
            info["reward_band"] = bonus
            rewards[i] += bonus
        return obs, rewards, dones, infos


def _composite_env_id(spec) -> str:
    from impedance_envs.registry import record

    env_id = getattr(spec, "id", None)
    r = record(env_id) if env_id else None
    if r is None or r.composite is None:
        raise ValueError(f"composite_penalty needs a registered env with a composite score, got {env_id!r}")
    return env_id


def _composite_penalty(env_id: str, metrics: dict, weight: float) -> float:
    from eval.compare import composite_score

    return -weight * composite_score(env_id, {k: float(v) for k, v in metrics.items()})


class _EpisodeEndTerm(gym.Wrapper):
    """A reward term paid once, on the last step of every episode, from its ``info["metrics"]`` (left untouched),
    logged as ``info[INFO_KEY]`` (0 on the other steps). Subclasses give :meth:`term`."""

    INFO_KEY = ""

    def term(self, metrics: dict) -> float:
        raise NotImplementedError

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        term = self.term(info["metrics"]) if "metrics" in info else 0.0
        info[self.INFO_KEY] = term
        return obs, reward + term, terminated, truncated, info


class _VecEpisodeEndTerm(VecEnvWrapper):
    """:class:`_EpisodeEndTerm` on an SB3 VecEnv over a batched env (``infos[i]["metrics"]``)."""

    INFO_KEY = ""

    def term(self, metrics: dict) -> float:
        raise NotImplementedError

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        rewards = np.array(rewards, copy=True)
        for i, info in enumerate(infos):
            term = self.term(info["metrics"]) if "metrics" in info else 0.0
            info[self.INFO_KEY] = term
            rewards[i] += term
        return obs, rewards, dones, infos


def _check_weight(name: str, weight: float) -> float:
    if not (np.isfinite(weight) and weight >= 0):
        raise ValueError(f"{name}: weight must be finite and >= 0, got {weight!r}")
    return float(weight)


class CompositePenalty(_EpisodeEndTerm):
    """Training-time shaping: ``-weight * composite`` once, on the last step of every episode, logged as
    ``info["reward_composite"]`` (0 on the other steps).

    The composite score (the env record's, :func:`eval.compare.composite_score`, the number every report ranks
    policies by) counts the settle time and the success that the env's per-step reward does not; paying it at
    the end makes the return rank policies as the reports do. It reads ``info["metrics"]`` and leaves it
    untouched. :class:`VecCompositePenalty` is the same on the batched env."""

    INFO_KEY = "reward_composite"

    def __init__(self, env: gym.Env, weight: float = 1.0):
        super().__init__(env)
        self.weight = _check_weight("composite_penalty", weight)
        self._env_id = _composite_env_id(env.unwrapped.spec)

    def term(self, metrics: dict) -> float:
        return _composite_penalty(self._env_id, metrics, self.weight)


class VecCompositePenalty(_VecEpisodeEndTerm):
    """:class:`CompositePenalty` on an SB3 VecEnv over the batched gripper env (``infos[i]["metrics"]``)."""

    INFO_KEY = "reward_composite"

    def __init__(self, venv, weight: float = 1.0):
        super().__init__(venv)
        self.weight = _check_weight("composite_penalty", weight)
        inner = venv
        while not hasattr(inner, "core") and hasattr(inner, "venv"):
            inner = inner.venv
        self._env_id = _composite_env_id(getattr(inner, "spec", None))

    def term(self, metrics: dict) -> float:
        return _composite_penalty(self._env_id, metrics, self.weight)


def _check_hinge(metric, above: float, weight: float, cap: float | None) -> tuple[str, float, float, float]:
    if not isinstance(metric, str) or not metric:
        raise ValueError(f"metric_hinge: metric must be a metric name, got {metric!r}")
    if not np.isfinite(above):
        raise ValueError(f"metric_hinge: above must be finite, got {above!r}")
    weight = _check_weight("metric_hinge", weight)
    cap = abs(float(above)) if cap is None else cap
    if not (np.isfinite(cap) and cap > 0):
        raise ValueError(f"metric_hinge: cap must be finite and > 0, got {cap!r}")
    return metric, float(above), weight, float(cap)


def _hinge_penalty(metrics: dict, metric: str, above: float, weight: float, cap: float) -> float:
    if metric not in metrics:
        raise KeyError(f"metric_hinge: the episode's metrics have no {metric!r} (they have {sorted(metrics)})")
    v = float(metrics[metric])
    excess = min(max(v - above, 0.0), cap) if np.isfinite(v) else cap  # a non-finite metric pays the cap
    return -weight * excess


class MetricHinge(_EpisodeEndTerm):
    """Training-time shaping: ``-weight * min(max(metric - above, 0), cap)`` once, on the last step of every
    episode, for one of the episode's metrics (``info["metrics"][metric]``; a non-finite value pays the cap),
    logged as ``info["reward_hinge"]`` (0 on the other steps).

    A report's guard (e.g. RccDeburr's peak normal force) asks that a policy be no worse than the reference; the
    composite score does not contain it, so a search on the composite alone trades the guard away. The hinge
    at the reference's level on training objects costs nothing below it. ``cap`` defaults to ``|above|``.
    :class:`VecMetricHinge` is the same on the batched envs."""

    INFO_KEY = "reward_hinge"

    def __init__(self, env: gym.Env, metric: str, above: float, weight: float = 1.0, cap: float | None = None):
        super().__init__(env)
        self.metric, self.above, self.weight, self.cap = _check_hinge(metric, above, weight, cap)

    def term(self, metrics: dict) -> float:
        return _hinge_penalty(metrics, self.metric, self.above, self.weight, self.cap)


class VecMetricHinge(_VecEpisodeEndTerm):
    """:class:`MetricHinge` on an SB3 VecEnv over a batched env (``infos[i]["metrics"]``)."""

    INFO_KEY = "reward_hinge"

    def __init__(self, venv, metric: str, above: float, weight: float = 1.0, cap: float | None = None):
        super().__init__(venv)
        self.metric, self.above, self.weight, self.cap = _check_hinge(metric, above, weight, cap)

    def term(self, metrics: dict) -> float:
        return _hinge_penalty(metrics, self.metric, self.above, self.weight, self.cap)


class VecObservationHistory(VecEnvWrapper):
    """:class:`ObservationHistory` on an SB3 VecEnv: the last ``length`` observations of each env, newest last,
    filled with the first observation at every reset (also at auto-resets, where SB3 puts the finished episode's
    last observation in ``infos[i]["terminal_observation"]``, stacked here too). Equal to the single wrapper
    under DummyVecEnv on the same seeds."""

    def __init__(self, venv, length: int = 4):
        space = venv.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise TypeError(f"history needs a flat Box observation, got {space}")
        if length < 1:
            raise ValueError(f"length must be >= 1, got {length}")
        self.length = int(length)
        stacked = gym.spaces.Box(low=np.tile(space.low, self.length), high=np.tile(space.high, self.length),
                                 dtype=space.dtype)
        super().__init__(venv, observation_space=stacked)
        self._frames = np.zeros((venv.num_envs, self.length, space.shape[0]), dtype=space.dtype)

    def _flat(self) -> np.ndarray:
        return self._frames.reshape(self.num_envs, -1).copy()

    def reset(self):
        obs = self.venv.reset()
        self._frames[:] = obs[:, None, :]
        return self._flat()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        self._frames[:, :-1] = self._frames[:, 1:]
        self._frames[:, -1] = obs
        for i in np.flatnonzero(dones):
            last = infos[i].get("terminal_observation")
            if last is not None:
                frames = self._frames[i].copy()
                frames[-1] = last
                infos[i]["terminal_observation"] = frames.reshape(-1)
            self._frames[i] = obs[i][None, :]
        return self._flat(), rewards, dones, infos


def _observation_layout(env):
    """The named observation slots (``task.OBS``) of a gripper env or batched env under any wrappers, else None."""
    for _ in range(32):
        core = getattr(env, "core", None)
        if core is not None:
            return getattr(getattr(core, "task", None), "OBS", None)
        inner = getattr(env, "venv", None) or getattr(env, "env", None)
        if inner is None:
            return None
        env = inner
    return None


def _subset_indices(env, space, keep, who: str = "observation_subset") -> np.ndarray:
    if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
        raise TypeError(f"{who} needs a flat Box observation, got {space}")
    if isinstance(keep, (str, int)) or not keep:
        raise ValueError(f"{who}: keep must be a non-empty list of indices or names, got {keep!r}")
    layout = _observation_layout(env)
    out = []
    for k in keep:
        if isinstance(k, str):
            if layout is None or k.upper() not in layout._fields:
                known = sorted(f.lower() for f in layout._fields) if layout is not None else "none (use indices)"
                raise ValueError(f"{who}: unknown observation name {k!r}; known: {known}")
            k = getattr(layout, k.upper())
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < space.shape[0]:
            raise ValueError(f"{who}: index {k!r} outside the observation (size {space.shape[0]})")
        out.append(int(k))
    if len(set(out)) != len(out):
        raise ValueError(f"{who}: {keep!r} names an entry twice")
    return np.array(out)


def _number_list(who: str, field: str, value, n: int, per: str, dtype, default: float,
                 positive: bool = False, nulls: bool = False) -> np.ndarray:
    """``value`` as ``n`` finite numbers (``> 0`` if ``positive``; ``default`` each when None; with ``nulls`` an
    entry may be None, returned as NaN), or a ValueError naming ``who`` and ``field``."""
    if value is None:
        return np.full(n, default, dtype=dtype)
    what = "numbers or nulls" if nulls else "numbers"
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != n:
        raise ValueError(f"{who}: {field} must be a list of {n} {what} (one per {per}), got {value!r}")
    try:
        out = np.array([np.nan if nulls and v is None else float(v) for v in value], dtype=dtype)
    except (TypeError, ValueError):
        raise ValueError(f"{who}: {field} must hold {what}, got {value!r}") from None
    given = ~np.isnan(out) if nulls else np.ones(n, dtype=bool)
    if not np.all(np.isfinite(out[given]) & ((out[given] > 0) if positive else True)):
        raise ValueError(f"{who}: {field} must be finite{' and > 0' if positive else ''}"
                         f"{' (or null)' if nulls else ''}, got {value!r}")
    return out


def _subset_offset(keep: np.ndarray, offset, dtype) -> np.ndarray:
    return _number_list("observation_subset", "offset", offset, len(keep), "kept entry", dtype, 0.0)


def _subset_space(space: gym.spaces.Box, keep: np.ndarray, offset: np.ndarray) -> gym.spaces.Box:
    return gym.spaces.Box(low=space.low[keep] - offset, high=space.high[keep] - offset, dtype=space.dtype)


class ObservationSubset(gym.ObservationWrapper):
    """Keep only the observation entries ``keep`` (indices, or the gripper envs' slot names such as
    ``target_force`` and ``time``), in that order, each minus its ``offset`` (default 0).

    A linear policy over every sensor (ARS) fits noise in twenty inputs; the information a schedule of the gains
    can use before the first contact is what the task tells the agent (the target force) and the time, so a
    policy on that subset is a gain schedule in the target force and time, searched in far fewer parameters.
    ``offset`` centres the kept entries (e.g. on the middle of their sampling range): a linear policy
    ``a = W (o - offset) + b`` then has ``b`` as its action at the centre, and a search step in ``W`` tilts the
    schedule without moving that action (uncentred, a step in ``W`` shifts every action by ``W`` times the mean
    of ``o``).
    """

    def __init__(self, env: gym.Env, keep: list | None = None, offset: list | None = None):
        super().__init__(env)
        self.keep = _subset_indices(env, env.observation_space, keep)
        self.offset = _subset_offset(self.keep, offset, env.observation_space.dtype)
        self.observation_space = _subset_space(env.observation_space, self.keep, self.offset)

    def observation(self, observation):
        return observation[self.keep] - self.offset


class VecObservationSubset(VecEnvWrapper):
    """:class:`ObservationSubset` on an SB3 VecEnv (also the finished episodes' ``terminal_observation``)."""

    def __init__(self, venv, keep: list | None = None, offset: list | None = None):
        self.keep = _subset_indices(venv, venv.observation_space, keep)
        self.offset = _subset_offset(self.keep, offset, venv.observation_space.dtype)
        super().__init__(venv, observation_space=_subset_space(venv.observation_space, self.keep, self.offset))

    def reset(self):
        return self.venv.reset()[:, self.keep] - self.offset

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        for i in np.flatnonzero(dones):
            last = infos[i].get("terminal_observation")
            if last is not None:
                infos[i]["terminal_observation"] = last[self.keep] - self.offset
        return obs[:, self.keep] - self.offset, rewards, dones, infos


def _peak_sums(env, space, sums) -> list[np.ndarray]:
    if isinstance(sums, (str, int)) or not sums or not all(isinstance(g, (list, tuple)) and g for g in sums):
        raise ValueError(f"observation_peak: sums must be a non-empty list of non-empty lists of observation "
                         f"indices or names, got {sums!r}")
    return [_subset_indices(env, space, list(g), "observation_peak") for g in sums]


def _peak_space(space: gym.spaces.Box, n: int, clip: np.ndarray | None = None) -> gym.spaces.Box:
    high = np.full(n, np.inf, space.dtype) if clip is None else np.where(np.isnan(clip), np.inf, clip)
    return gym.spaces.Box(low=np.concatenate([space.low, np.zeros(n, space.dtype)]),
                          high=np.concatenate([space.high, high.astype(space.dtype)]), dtype=space.dtype)


def _peak_scale(scale, n: int, dtype) -> np.ndarray:
    return _number_list("observation_peak", "scale", scale, n, "group", dtype, 1.0, positive=True)


def _peak_over(env, space, over, n: int) -> list:
    """One divisor entry (index, name or None) per group, or None for no divisors."""
    if over is None:
        return [None] * n
    if isinstance(over, (str, bytes, int)) or not hasattr(over, "__len__") or len(over) != n:
        raise ValueError(f"observation_peak: over must be a list of {n} entries (one per group; an observation "
                         f"index, a name or null), got {over!r}")
    return [None if o is None else int(_subset_indices(env, space, [o], "observation_peak: over")[0])
            for o in over]


def _peak_clip(clip, n: int, dtype) -> np.ndarray | None:
    """One positive cap per group (NaN for a group given null), or None for no caps."""
    return None if clip is None else _number_list("observation_peak", "clip", clip, n, "group", dtype, 0.0,
                                                  positive=True, nulls=True)


def _abs_sums(obs: np.ndarray, groups: list[np.ndarray], scale: np.ndarray, over: list | None = None) -> np.ndarray:
    """|sum of each group's entries| / its scale (and / |its ``over`` entry|, where given), of ``obs`` (last
    axis), added left to right in the observation's dtype (the same operations for one observation and for a
    batch of them). A zero divisor raises ValueError naming it."""
    out = []
    for k, (g, c) in enumerate(zip(groups, scale, strict=True)):
        s = obs[..., g[0]]
        for j in g[1:]:
            s = s + obs[..., j]
        v = np.abs(s) / c
        if over is not None and over[k] is not None:
            d = np.abs(obs[..., over[k]])
            if np.any(d == 0):
                raise ValueError(f"observation_peak: group {k}'s divisor, observation entry {over[k]} (over), is 0")
            v = v / d
        out.append(v)
    return np.stack(out, axis=-1).astype(obs.dtype, copy=False)


def _peak_above(above, n: int, dtype) -> np.ndarray | None:
    """One finite threshold per group, subtracted from the peak (floored at 0), or None for none."""
    return None if above is None else _number_list("observation_peak", "above", above, n, "group", dtype, 0.0)


def _observed(peak: np.ndarray, above: np.ndarray | None, clip: np.ndarray | None) -> np.ndarray:
    """The peaks as observed: each less its group's ``above`` (floored at 0), then capped at its ``clip`` (NaN:
    not capped)."""
    if above is not None:
        peak = np.maximum(peak - above, 0)
    return peak if clip is None else np.where(np.isnan(clip), peak, np.minimum(peak, clip)).astype(peak.dtype)


def _peak_config(env, sums, scale, over, above, clip) -> tuple:
    """The checked options of :class:`ObservationPeak` on ``env`` (a gym env or a VecEnv): groups, scale, over,
    above, clip and the observation space with the peaks appended."""
    space = env.observation_space
    groups = _peak_sums(env, space, sums)
    n = len(groups)
    clip = _peak_clip(clip, n, space.dtype)
    return (groups, _peak_scale(scale, n, space.dtype), _peak_over(env, space, over, n),
            _peak_above(above, n, space.dtype), clip, _peak_space(space, n, clip))


class ObservationPeak(gym.Wrapper):
    """Append, for each group of observation entries in ``sums``, the largest ``|sum of the group| / scale`` seen
    since the episode's reset (its first observation included; ``scale``: one positive number per group, default
    1): a memory of how hard the episode has shaken the sensors so far, which a memoryless (e.g. linear) gain
    schedule cannot form from the present sample. Optional, per group: ``over``, an entry whose absolute value
    divides the sum (null: none); ``above``, a threshold subtracted from the peak (floored at 0: the entry is 0
    until the peak passes it); ``clip``, a cap on what is appended (null: none). With both, a linear schedule
    in the entry is exactly its bias until the peak passes ``above``, switches fully by ``above + clip`` and
    stays switched.

    The case it was made for (GripperTransport-v0): the arm's swing loads a held ball by its inertial force
    m*alpha*sin(2 pi f t). The fingers carry that load on top of the grip, so the common-mode armature current
    (entries ``ia1 + ia2``) over the target force (``over: [target_force]``) estimates the load ratio
    m*alpha/F_target; above about 1 stiff common-mode feedback loses the ball and the gains that hold it are
    softer ones (the privileged oracle's). The peak of that ratio lets a schedule turn the common-mode gains down
    once and for the rest of the episode (a hand-made latch of that kind beat the tuned constant on the
    primary metric, guards tied or better, on 200 objects: agents/zoo/GripperTransport-v0, "The load ratio").
    The peak common-mode velocity (``vest1 + vest2``) was tried first: it does not separate those objects (the
    CMA-ES searches given it did not find a latch). Entries are indices or the gripper envs' slot names; the
    space's bounds are [0, clip] ([0, inf) uncapped).
    """

    def __init__(self, env: gym.Env, sums: list | None = None, scale: list | None = None, over: list | None = None,
                 above: list | None = None, clip: list | None = None):
        super().__init__(env)
        self.groups, self.scale, self.over, self.above, self.clip, self.observation_space = _peak_config(
            env, sums, scale, over, above, clip)
        self._peak = None

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        cur = _abs_sums(obs, self.groups, self.scale, self.over)
        self._peak = cur if self._peak is None else np.maximum(self._peak, cur)
        return np.concatenate([obs, _observed(self._peak, self.above, self.clip)])

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._peak = None
        return self._observe(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(obs), reward, terminated, truncated, info


class VecObservationPeak(VecEnvWrapper):
    """:class:`ObservationPeak` on an SB3 VecEnv: each env's peaks restart at its reset, also at the auto-resets
    (the finished episode's ``terminal_observation`` carries its own peaks). Equal to the single wrapper under
    DummyVecEnv on the same seeds."""

    def __init__(self, venv, sums: list | None = None, scale: list | None = None, over: list | None = None,
                 above: list | None = None, clip: list | None = None):
        self.groups, self.scale, self.over, self.above, self.clip, space = _peak_config(
            venv, sums, scale, over, above, clip)
        super().__init__(venv, observation_space=space)
        self._peak = None

    def _sums(self, obs):
        return _abs_sums(obs, self.groups, self.scale, self.over)

    def reset(self):
        obs = self.venv.reset()
        self._peak = self._sums(obs)
        return np.concatenate([obs, _observed(self._peak, self.above, self.clip)], axis=1)

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        peak = np.maximum(self._peak, self._sums(obs))
        for i in np.flatnonzero(dones):
            last = infos[i].get("terminal_observation")
            if last is not None:
                last_peak = np.maximum(self._peak[i], self._sums(last))
                infos[i]["terminal_observation"] = np.concatenate([last, _observed(last_peak, self.above, self.clip)])
            peak[i] = self._sums(obs[i])  # obs[i] is the new episode's first observation
        self._peak = peak
        return np.concatenate([obs, _observed(peak, self.above, self.clip)], axis=1), rewards, dones, infos


def _settled_config(env, space, pairs, tolerance, hold) -> tuple:
    """(measured indices, reference indices, tolerance, hold, the space with the latch appended) of
    ``observation_settled``, or a ValueError naming the field."""
    who = "observation_settled"
    if isinstance(pairs, (str, int)) or not pairs or not all(
            isinstance(p, (list, tuple)) and len(p) == 2 for p in pairs):
        raise ValueError(f"{who}: pairs must be a non-empty list of [measured, reference] observation entries "
                         f"(indices or names), got {pairs!r}")
    measured = _subset_indices(env, space, [p[0] for p in pairs], who)
    reference = _subset_indices(env, space, [p[1] for p in pairs], who)
    if np.any(measured == reference):
        raise ValueError(f"{who}: a pair compares an entry with itself: {pairs!r}")
    tol = _number_list(who, "tolerance", [tolerance], 1, "latch", np.float64, 0.0, positive=True)[0]
    if isinstance(hold, bool) or not isinstance(hold, (int, np.integer)) or hold < 1:
        raise ValueError(f"{who}: hold must be an integer >= 1 (consecutive observations), got {hold!r}")
    out = gym.spaces.Box(low=np.concatenate([space.low, np.zeros(1, space.dtype)]),
                         high=np.concatenate([space.high, np.ones(1, space.dtype)]), dtype=space.dtype)
    return measured, reference, float(tol), int(hold), out


def _within(obs: np.ndarray, measured: np.ndarray, reference: np.ndarray, tol: float) -> np.ndarray:
    """Per row of ``obs`` (or for one observation): is every |measured - reference| <= tol?"""
    obs = np.asarray(obs, dtype=np.float64)
    return np.all(np.abs(obs[..., measured] - obs[..., reference]) <= tol, axis=-1)


class ObservationSettled(gym.Wrapper):
    """Append a latch: 0 until every pair ``[measured, reference]`` of observation entries has agreed within
    ``tolerance`` (observation units) on ``hold`` consecutive observations since the reset (the reset's own
    included), then 1 for the rest of the episode.

    The case it was made for (GripperPosition-v0): the env settles a move when both fingers stay within 0.1 mm
    of their targets, and its primary metric, the gear chatter, is counted while holding after that. The
    measured positions (``pos1``, ``pos2``, with the sensor noise) and the targets (``target1``, ``target2``) are
    both observed on the same scale (/0.03175 m), so ``pairs: [[pos1, target1], [pos2, target2]]``,
    ``tolerance: 0.00314961`` (0.1 mm / 31.75 mm) gives a linear schedule a switch it can make once the move is
    over -- as a residual around the tuned action without bias (``action_offset``), exactly tuned until the latch
    sets.
    What the latch sees is the noisy measurement, never the true position.
    """

    def __init__(self, env: gym.Env, pairs: list | None = None, tolerance: float = 1.0, hold: int = 1):
        super().__init__(env)
        self.measured, self.reference, self.tolerance, self.hold, self.observation_space = _settled_config(
            env, env.observation_space, pairs, tolerance, hold)
        self._count, self._latched = 0, False

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        self._count = self._count + 1 if _within(obs, self.measured, self.reference, self.tolerance) else 0
        self._latched = self._latched or self._count >= self.hold
        return np.concatenate([obs, np.array([float(self._latched)], dtype=obs.dtype)])

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._count, self._latched = 0, False
        return self._observe(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(obs), reward, terminated, truncated, info


class VecObservationSettled(VecEnvWrapper):
    """:class:`ObservationSettled` on an SB3 VecEnv: each env's latch restarts at its reset, also at the
    auto-resets (the finished episode's ``terminal_observation`` carries its own latch). Equal to the single
    wrapper under DummyVecEnv on the same seeds."""

    def __init__(self, venv, pairs: list | None = None, tolerance: float = 1.0, hold: int = 1):
        self.measured, self.reference, self.tolerance, self.hold, space = _settled_config(
            venv, venv.observation_space, pairs, tolerance, hold)
        super().__init__(venv, observation_space=space)
        self._count = self._latched = None

    def _advance(self, obs, count, latched):
        count = np.where(_within(obs, self.measured, self.reference, self.tolerance), count + 1, 0)
        return count, latched | (count >= self.hold)

    def _append(self, obs, latched):
        return np.concatenate([obs, np.asarray(latched, dtype=obs.dtype).reshape(obs.shape[:-1] + (1,))], axis=-1)

    def reset(self):
        obs = self.venv.reset()
        n = obs.shape[0]
        self._count, self._latched = self._advance(obs, np.zeros(n, dtype=np.int64), np.zeros(n, dtype=bool))
        return self._append(obs, self._latched)

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        count, latched = self._advance(obs, self._count, self._latched)
        for i in np.flatnonzero(dones):
            last = infos[i].get("terminal_observation")
            if last is not None:
                _, last_latched = self._advance(last, self._count[i], self._latched[i])
                infos[i]["terminal_observation"] = self._append(last, last_latched)
            # obs[i] is the new episode's first observation
            c, lt = self._advance(obs[i], np.int64(0), np.bool_(False))
            count[i], latched[i] = c, lt
        self._count, self._latched = count, latched
        return self._append(obs, latched), rewards, dones, infos


def _offset_action(spec, action, space: gym.spaces.Box) -> np.ndarray:
    """``action: tuned`` (the env's shipped tuned action, refused where the env's kwargs change what an action
    means, as ``init_action: tuned`` is) or a list of numbers, checked against ``space``."""
    if isinstance(action, str) and action == "tuned":
        from train.init_action import resolve_init_action

        if getattr(spec, "id", None) is None:
            raise ValueError("action_offset: action: tuned needs a registered env id")
        try:
            action = resolve_init_action("tuned", spec.id, dict(spec.kwargs or {}), space.shape).tolist()
        except ValueError as err:
            raise ValueError(f"action_offset: {err}") from None
    if isinstance(action, (str, bytes)) or not hasattr(action, "__len__"):
        raise ValueError(f"action_offset: action must be 'tuned' or a list of numbers, got {action!r}")
    out = _number_list("action_offset", "action", list(action), space.shape[0], "action entry", np.float64, 0.0)
    if np.any(out < space.low) or np.any(out > space.high):
        raise ValueError(f"action_offset: action {out.tolist()} lies outside the action space {space}")
    return out


def _offset_space(space: gym.spaces.Box, offset: np.ndarray) -> gym.spaces.Box:
    return gym.spaces.Box(low=(space.low - offset).astype(space.dtype), high=(space.high - offset).astype(space.dtype),
                          dtype=space.dtype)


def _inner_spec(env):
    """The env spec of ``env`` or of the first env under its wrappers that has one (None if none)."""
    for _ in range(32):
        spec = getattr(env, "spec", None)
        if getattr(spec, "id", None):
            return spec
        inner = getattr(env, "venv", None) or getattr(env, "env", None)
        if inner is None:
            return None
        env = inner
    return None


class ActionOffset(gym.ActionWrapper):
    """Residual actions around a fixed one: the env receives ``offset + action`` (``action: tuned``, the env's
    shipped tuned constant, or a list), and the action space is the env's shifted by ``-offset``, so a policy's
    output clipped to it is exactly the env's box (a residual can reach every action, none outside).

    With a policy without a bias (``policy_kwargs: {with_bias: false}``, ``init_action: null``) and zero weights
    at the start, the first policy IS the offset action, and whatever the search learns acts only through the
    observations: on an observation that is 0 (a latch that has not fired, ``observation_peak``'s ``above``) the
    action stays the offset exactly. A search over the bias instead moves the action on every episode.
    """

    def __init__(self, env: gym.Env, action="tuned"):
        super().__init__(env)
        if not isinstance(env.action_space, gym.spaces.Box) or len(env.action_space.shape) != 1:
            raise TypeError(f"action_offset needs a flat Box action space, got {env.action_space}")
        self.offset = _offset_action(_inner_spec(env), action, env.action_space)
        self.action_space = _offset_space(env.action_space, self.offset)

    def action(self, action):
        return (np.asarray(action, dtype=np.float64) + self.offset).astype(self.env.action_space.dtype)


class VecActionOffset(VecEnvWrapper):
    """:class:`ActionOffset` on an SB3 VecEnv (each env's action plus the offset, the same operations)."""

    def __init__(self, venv, action="tuned"):
        space = venv.action_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise TypeError(f"action_offset needs a flat Box action space, got {space}")
        self.offset = _offset_action(_inner_spec(venv), action, space)
        self._dtype = space.dtype
        super().__init__(venv, action_space=_offset_space(space, self.offset))

    def reset(self):
        return self.venv.reset()

    def step_async(self, actions):
        self.venv.step_async((np.asarray(actions, dtype=np.float64) + self.offset).astype(self._dtype))

    def step_wait(self):
        return self.venv.step_wait()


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
WRAPPERS = {"history": ObservationHistory, "force_band_bonus": ForceBandBonus, "composite_penalty": CompositePenalty,
            "reward_terms": RewardTermWeights, "normal_force_penalty": NormalForcePenalty,
            "observation_subset": ObservationSubset, "metric_hinge": MetricHinge,
            "observation_peak": ObservationPeak, "action_offset": ActionOffset,
            "observation_settled": ObservationSettled}
#: the same names -> their SB3 ``VecEnvWrapper`` (``cls(venv, **kwargs)``) for the batched envs.
VEC_WRAPPERS = {"history": VecObservationHistory, "force_band_bonus": VecForceBandBonus,
                "composite_penalty": VecCompositePenalty, "observation_subset": VecObservationSubset,
                "metric_hinge": VecMetricHinge, "observation_peak": VecObservationPeak,
                "action_offset": VecActionOffset, "observation_settled": VecObservationSettled}


def _specs(specs: list | None):
    for spec in specs or []:
        if isinstance(spec, str):
            name, kwargs = spec, {}
        else:
            ((name, kwargs),) = spec.items()
        if name not in WRAPPERS:
            raise ValueError(f"unknown wrapper {name!r}; known: {sorted(WRAPPERS)}")
        yield name, kwargs or {}


def pin_tuned_offsets(specs: list | None, env_id: str, env_kwargs: dict | None) -> tuple[list | None, list[str]]:
    """``specs`` with every ``action_offset: {action: tuned}`` replaced by the tuned action's numbers as they are
    now (``impedance_envs/baselines/tuned/<Name>.json``, refused as ``action: tuned`` is where ``env_kwargs``
    change what an action means), and a note per replacement. train.train saves a run's wrappers pinned, so
    re-tuning the constant later does not change a trained or shipped agent whose actions are residuals around
    it."""
    from impedance_envs.baselines.tuned import tuned_values
    from train.init_action import resolve_init_action

    if not isinstance(specs, list):  # None, or malformed: left for the wrappers' own checks to name
        return specs, []
    out, notes = [], []
    for i, spec in enumerate(specs):
        if spec == "action_offset":  # a plain name: its default, action: tuned
            spec = {"action_offset": {}}
        if isinstance(spec, dict) and len(spec) == 1 and "action_offset" in spec \
                and isinstance(spec["action_offset"] or {}, dict) \
                and (spec["action_offset"] or {}).get("action", "tuned") == "tuned":
            values = tuned_values(env_id)
            shape = (len(values["action"]),)
            try:
                action = resolve_init_action("tuned", env_id, env_kwargs, shape)
            except ValueError as err:
                raise ValueError(f"action_offset: {err}") from None
            spec = {"action_offset": {**(spec["action_offset"] or {}), "action": [float(v) for v in action]}}
            notes.append(f"wrappers[{i}].action_offset.action: tuned, pinned from "
                         f"impedance_envs/baselines/tuned/{env_id.split('/')[-1]}.json "
                         f"(its training_score {values.get('training_score')})")
        out.append(spec)
    return out, notes


def apply_wrappers(env: gym.Env, specs: list | None) -> gym.Env:
    """Wrap ``env`` by ``[{name: kwargs}, ...]`` (or plain names), innermost first."""
    for name, kwargs in _specs(specs):
        env = WRAPPERS[name](env, **kwargs)
    return env


def apply_vec_wrappers(venv, specs: list | None):
    """Wrap an SB3 VecEnv by the same ``[{name: kwargs}, ...]`` with :data:`VEC_WRAPPERS`, innermost first."""
    for name, kwargs in _specs(specs):
        venv = VEC_WRAPPERS[name](venv, **kwargs)
    return venv
