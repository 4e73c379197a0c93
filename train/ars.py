"""Augmented Random Search for train.train: sb3_contrib's ARS with resume, a progress-correct schedule and
candidates optionally scored on common objects.

ARS (Mania, Guy, Recht 2018, "Simple random search provides a competitive approach to reinforcement
learning", Algorithm 2, V2-t) explores in parameter space: each update draws ``n_delta`` directions
``delta_k``, scores the policies ``w + delta_std * delta_k`` and ``w - delta_std * delta_k`` by their episode
return, and steps ``w`` along ``sum_k (R+_k - R-_k) delta_k`` over the ``n_top`` best directions, divided by
``n_top`` times the standard deviation of those returns. sb3_contrib scores a candidate with
``evaluate_policy`` on the training VecEnv (``n_eval_episodes`` episodes; with ``n_eval_episodes = n_envs``
one episode per env, i.e. one batched pass per candidate); a VecNormalize in training mode updates its
observation statistics while it does (the V2 state normalisation).

What this subclass changes, and why:

* ``n_eval_episodes`` defaults to the number of envs (one batched pass per candidate).
* ``common_objects=True``: before scoring ``w + d_k`` and ``w - d_k`` the envs are re-seeded with the same
  reset seed (drawn per direction from torch's RNG in [COMMON_SEED_BASE, COMMON_SEED_BASE + COMMON_SEED_SPAN),
  disjoint from every evaluation seed of this project, all below 10^8), so both candidates of a direction meet
  the same objects and their return difference measures the direction, not which objects were drawn (common
  random numbers). Off (sb3_contrib's behaviour): each candidate meets the envs' next objects.
* Checkpoints: the callback's ``on_rollout_start`` is called once per update BEFORE the update draws its
  directions (sb3_contrib calls it after), so a checkpoint taken there plus the saved torch RNG reproduces the
  next update; the search weights ``w`` are re-read from the loaded policy (sb3_contrib's ``load`` leaves them
  zero, so a resumed run would restart from the zero policy); the schedules' progress is measured against the
  whole run (``learn`` of a resumed run is given only the remaining steps).
* The step counter counts env steps (sb3_contrib's synchronous path adds ``n_envs`` for each env of each
  vectorized step, ``n_envs`` times too many).
* Only the synchronous evaluation (no ``AsyncEval``): the batched env is already one process for all envs.
"""

from __future__ import annotations

import copy
from functools import partial
from typing import Any

import torch as th
from sb3_contrib import ARS as _ARS
from stable_baselines3.common.evaluation import evaluate_policy

#: reset seeds of the common objects: [COMMON_SEED_BASE, COMMON_SEED_BASE + COMMON_SEED_SPAN) (+ env index)
COMMON_SEED_BASE = 100_000_000
COMMON_SEED_SPAN = 900_000_000


class ARS(_ARS):
    """:class:`sb3_contrib.ARS` with ``common_objects`` and exact resume (see the module docstring)."""

    def __init__(
        self,
        policy,
        env,
        n_delta: int = 8,
        n_top: int | None = None,
        learning_rate=0.02,
        delta_std=0.05,
        zero_policy: bool = True,
        alive_bonus_offset: float = 0,
        n_eval_episodes: int | None = None,
        common_objects: bool = False,
        policy_kwargs: dict[str, Any] | None = None,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        seed: int | None = None,
        verbose: int = 0,
        device="cpu",
        _init_setup_model: bool = True,
    ):
        if n_eval_episodes is not None and n_eval_episodes < 1:
            raise ValueError(f"n_eval_episodes must be >= 1, got {n_eval_episodes}")
        self.common_objects = bool(common_objects)
        super().__init__(policy, env, n_delta=n_delta, n_top=n_top, learning_rate=learning_rate,
                         delta_std=delta_std, zero_policy=zero_policy, alive_bonus_offset=alive_bonus_offset,
                         n_eval_episodes=n_eval_episodes or 1, policy_kwargs=policy_kwargs,
                         stats_window_size=stats_window_size, tensorboard_log=tensorboard_log, seed=seed,
                         verbose=verbose, device=device, _init_setup_model=_init_setup_model)
        if n_eval_episodes is None and getattr(self, "n_envs", None) is not None:
            self.n_eval_episodes = self.n_envs

    def sync_weights(self) -> None:
        """The search point ``w`` := the policy's current parameters (after loading or editing the policy)."""
        self.weights = th.nn.utils.parameters_to_vector(self.policy.parameters()).detach().clone()

    def set_parameters(self, load_path_or_dict, exact_match: bool = True, device="auto") -> None:
        super().set_parameters(load_path_or_dict, exact_match=exact_match, device=device)
        self.sync_weights()

    def _update_current_progress_remaining(self, num_timesteps: int, total_timesteps: int) -> None:
        # learn() passes its own argument (a resumed run's remaining steps); _setup_learn keeps the whole run's
        super()._update_current_progress_remaining(num_timesteps, self._total_timesteps)

    def _do_one_update(self, callback, async_eval) -> None:
        if async_eval is not None:
            raise ValueError("train.ars.ARS evaluates candidates synchronously (async_eval must be None)")
        callback.on_rollout_start()  # before the directions are drawn: a checkpoint here replays this update
        super()._do_one_update(callback, async_eval)

    def _count_env_step(self, _locals: dict[str, Any], _globals: dict[str, Any], callback) -> None:
        """``evaluate_policy``'s per-env callback: one env step each call (sb3_contrib counts ``n_envs`` per
        call, i.e. ``n_envs**2`` per vectorized step); the run's callback once per vectorized step."""
        self.num_timesteps += 1
        if _locals["i"] == self.env.num_envs - 1:
            callback.on_step()

    def _draw_common_seed(self, n: int | None = None):
        """Reset seed(s) of common objects from torch's RNG (saved with the checkpoints)."""
        draws = COMMON_SEED_BASE + th.randint(0, COMMON_SEED_SPAN, (1 if n is None else n,))
        return int(draws[0]) if n is None else [int(v) for v in draws]

    def _candidate_seeds(self) -> list[int] | None:
        """Per candidate, the reset seed its episodes start from: ``w + d_k`` and ``w - d_k`` the same one
        (common objects), else None (each candidate meets the envs' next objects)."""
        if not self.common_objects:
            return None
        per_direction = self._draw_common_seed(self.n_delta)
        return per_direction + per_direction

    def _generation_options(self) -> list[dict] | None:
        """Reset options every candidate of this update starts its episodes with (SB3 ``set_options``), or
        None (none; :class:`train.cmaes.CMAES` draws noise seeds here)."""
        return None

    def evaluate_candidates(self, candidate_weights: th.Tensor, callback, async_eval) -> th.Tensor:
        """Each candidate's return summed over ``n_eval_episodes`` episodes (sb3_contrib's synchronous path;
        the ``+d_k``/``-d_k`` pair on the same objects when ``common_objects``)."""
        seeds = self._candidate_seeds()
        options = self._generation_options()
        returns = th.zeros(self.pop_size, device=self.device)
        train_policy = copy.deepcopy(self.policy)
        self.ep_info_buffer = []  # the logs show this update's candidates only (as sb3_contrib does)
        for idx in range(self.pop_size):
            train_policy.load_from_vector(candidate_weights[idx].cpu())
            if seeds is not None:
                seed = seeds[idx]  # an int (env i: seed + i) or train.cmaes's list of one seed per env
                self.env.seed(list(seed) if isinstance(seed, list) else int(seed))
            if options is not None:
                self.env.set_options(options)
            rewards, lengths = evaluate_policy(
                train_policy, self.env, n_eval_episodes=self.n_eval_episodes, return_episode_rewards=True,
                callback=partial(self._count_env_step, callback=callback), warn=False)
            returns[idx] = sum(rewards) + self.alive_bonus_offset * sum(lengths)
            self._mimic_monitor_wrapper(rewards, lengths)
        callback.on_rollout_end()
        return returns
