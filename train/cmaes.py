"""CMA-ES for train.train: the policy's parameters searched by the covariance matrix adaptation evolution
strategy, every candidate of a generation scored on the same objects.

CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772; the ``cma`` package) samples a
population ``x_k ~ N(m, sigma^2 C)`` of parameter vectors, ranks them by their score and moves the mean ``m``,
the step size ``sigma`` and the covariance ``C`` toward the better ones. Against ARS (:mod:`train.ars`, which
steps along a finite-difference gradient estimate over random directions) it learns the parameters' scales and
correlations and needs no learning rate; it suits policies of tens to a few hundred parameters, such as a linear
gain schedule in a few observed quantities (``observation_subset``).

This is :class:`train.ars.ARS` with the update replaced; what it keeps: the policies (``LinearPolicy``,
``MlpPolicy``), a candidate's score = its return summed over ``n_eval_episodes`` episodes (one batched pass),
the step counting, the checkpoints taken before an update draws its candidates, ``init_action`` (the start
mean ``m`` = the policy's parameters; ``zero_policy``: zero weights otherwise), VecNormalize of the
observations. What it changes:

* ``popsize`` candidates per generation (cma's default ``4 + 3 ln n`` when None) and the start step ``sigma0``
  (in parameter units: with a linear policy on observations of order one, the size of an action change).
* ``common_objects`` (default on): all candidates of a generation meet the same objects (one reset seed drawn
  per generation from torch's RNG, as ARS's per direction), so their ranking measures the parameters, not
  which objects each candidate drew.
* ``fixed_objects`` (default off): every generation meets the same objects too (a fixed training set of
  ``n_eval_episodes`` objects, drawn once): the search then minimizes one deterministic function, whose
  optimum generalizes as far as that set represents the distribution (judge it on held-out objects). A list
  of reset seeds instead of ``true`` chooses that set: env i plays the object of reset seed ``s_i`` (one
  episode per env: as many seeds as envs, ``n_eval_episodes`` = ``n_envs``; a batched env of this package,
  whose ``seed`` takes one seed per env). Where a policy class plays the same actions on some objects
  whatever its parameters (a residual latch that has not fired), those objects add the same to every
  candidate's score and only cost steps: a set chosen among the others is the same search with more of the
  objects that decide it.
* The policy between generations (and the one saved) is the distribution mean ``m`` (cma's mean): with new
  objects each generation the mean is what the search believes in, a best candidate the luckiest.
  ``elitist`` (default off; needs ``fixed_objects``, where every score is of the same deterministic function,
  so the best is not luck): the best candidate scored so far instead, the start point scored with the first
  generation (one extra candidate's episodes), so the policy is never worse than the start on those objects --
  the choice of :func:`eval.tune.cma_search`; on a sharp optimum the mean can sit worse than the best
  candidates around it.
* ``fresh_noise`` (default off; needs ``fixed_objects``): the fixed objects meet new sensor-noise realizations
  each generation (the gripper envs' ``noise_seed`` reset option, one seed per env drawn per generation from
  torch's RNG), common to that generation's candidates. With the noise fixed as well, a search on a noisy env
  (GripperPosition-v0) also fits the noise of its training episodes, which no new episode repeats. With
  ``elitist`` the kept candidate is then re-scored with every generation and replaced by whichever scores best
  in it (scores of different generations are of different noise; one extra candidate's episodes each time).
* The search state (``m``, ``sigma``, ``C``, the evolution paths) and its own random generator are saved with
  the model, so a resumed run continues the same search bit for bit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch as th

from train.ars import ARS


class _Normal:
    """cma's ``randn`` option with its own generator (picklable, so the search state saves with the model;
    cma's default draws from numpy's global generator, which a resume cannot restore)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape):
        return self.rng.standard_normal(shape)


class CMAES(ARS):
    """CMA-ES over the policy's parameters, candidates of a generation on common objects (module docstring)."""

    def __init__(self, policy, env, popsize: int | None = None, sigma0: float = 0.05, common_objects: bool = True,
                 fixed_objects: bool = False, elitist: bool = False, fresh_noise: bool = False,
                 zero_policy: bool = True,
                 n_eval_episodes: int | None = None, policy_kwargs: dict[str, Any] | None = None,
                 stats_window_size: int = 100, tensorboard_log: str | None = None, seed: int | None = None,
                 verbose: int = 0, device="cpu", _init_setup_model: bool = True):
        if popsize is not None and (isinstance(popsize, bool) or not isinstance(popsize, int) or popsize < 2):
            raise ValueError(f"popsize must be an integer >= 2 (or None: cma's default), got {popsize!r}")
        if not (isinstance(sigma0, (int, float)) and math.isfinite(sigma0) and sigma0 > 0):
            raise ValueError(f"sigma0 must be a finite number > 0, got {sigma0!r}")
        seeds = None
        if isinstance(fixed_objects, (list, tuple)):
            seeds = list(fixed_objects)
            if not seeds or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in seeds):
                raise ValueError("fixed_objects must be true, false or a non-empty list of reset seeds (integers "
                                 f">= 0), got {fixed_objects!r}")
            fixed_objects = True
        elif not isinstance(fixed_objects, bool):
            raise ValueError(f"fixed_objects must be true, false or a list of reset seeds, got {fixed_objects!r}")
        if fixed_objects and not common_objects:
            raise ValueError("fixed_objects needs common_objects (one object set for every candidate)")
        if not isinstance(elitist, bool):
            raise ValueError(f"elitist must be true or false, got {elitist!r}")
        if elitist and not fixed_objects:
            raise ValueError("elitist needs fixed_objects (scores of one fixed object set are comparable across "
                             "generations; with new objects the best candidate is the luckiest)")
        if not isinstance(fresh_noise, bool):
            raise ValueError(f"fresh_noise must be true or false, got {fresh_noise!r}")
        if fresh_noise and not fixed_objects:
            raise ValueError("fresh_noise needs fixed_objects (with new objects every generation the noise is new "
                             "too)")
        self.elitist, self.fresh_noise = elitist, fresh_noise
        self.best_x, self.best_return = None, -math.inf
        self.popsize, self.sigma0, self.fixed_objects = popsize, float(sigma0), bool(fixed_objects)
        self.es = None
        self.fixed_seed = None
        super().__init__(policy, env, n_delta=1, learning_rate=0.0, delta_std=0.0, zero_policy=zero_policy,
                         n_eval_episodes=n_eval_episodes, common_objects=common_objects, policy_kwargs=policy_kwargs,
                         stats_window_size=stats_window_size, tensorboard_log=tensorboard_log, seed=seed,
                         verbose=verbose, device=device, _init_setup_model=_init_setup_model)
        if seeds is not None:
            from impedance_envs._sb3 import BatchedSB3VecEnv

            if self.env is None or not isinstance(self.env.unwrapped, BatchedSB3VecEnv):
                raise ValueError("fixed_objects as a list of reset seeds needs a batched env of this package (one "
                                 "seed per env); use --vectorization batched")
            if len(seeds) != self.n_envs or self.n_eval_episodes != self.n_envs:
                raise ValueError(f"fixed_objects: {len(seeds)} reset seeds for {self.n_envs} envs and "
                                 f"n_eval_episodes {self.n_eval_episodes}; give one seed per env, one episode each "
                                 "(n_eval_episodes = n_envs)")
            self.fixed_seed = seeds

    def _start(self):
        import cma

        seed = int(th.randint(1, 2**31 - 1, (1,)).item())
        opts = {"seed": seed, "verbose": -9, "randn": _Normal(seed)}
        if self.popsize is not None:
            opts["popsize"] = self.popsize
        self.es = cma.CMAEvolutionStrategy(self.weights.cpu().double().numpy(), self.sigma0, opts)

    def _do_one_update(self, callback, async_eval) -> None:
        if async_eval is not None:
            raise ValueError("train.cmaes.CMAES evaluates candidates synchronously (async_eval must be None)")
        callback.on_rollout_start()  # before the candidates are drawn: a checkpoint here replays this generation
        if self.es is None:
            self._start()
        xs = self.es.ask()
        # elitist: the start point is scored once with the first generation (as eval.tune.cma_search does), so
        # the policy is never worse than where the search started on the fixed objects
        start = []
        if self.elitist and self.best_x is None:
            start = [self.weights.cpu().double().numpy()]
        elif self.elitist and self.fresh_noise:  # the kept candidate, re-scored on this generation's noise
            start = [self.best_x]
        candidates = xs + start
        self.pop_size = len(candidates)
        with th.no_grad():
            returns = self.evaluate_candidates(th.as_tensor(np.array(candidates), dtype=self.weights.dtype),
                                               callback, async_eval)
        self.es.tell(xs, [-float(r) for r in returns[:len(xs)]])
        i = int(th.argmax(returns))
        if float(returns[i]) > self.best_return or self.fresh_noise:  # fresh_noise: this generation decides
            self.best_x, self.best_return = np.array(candidates[i], dtype=float), float(returns[i])
        x = self.best_x if self.elitist else self.es.mean
        self.weights = th.as_tensor(x, dtype=self.weights.dtype).clone()
        self.policy.load_from_vector(self.weights.cpu())
        self.logger.record("train/iterations", self._n_updates, exclude="tensorboard")
        self.logger.record("train/sigma", float(self.es.sigma))
        self.logger.record("rollout/return_std", float(returns.std()))
        self.logger.record("rollout/return_best", float(returns.max()))
        self.logger.record("rollout/return_best_so_far", self.best_return)
        self._n_updates += 1

    def _generation_options(self) -> list[dict] | None:
        """``fresh_noise``: per env ``{"noise_seed": k}``, new for this generation, else None."""
        if not self.fresh_noise:
            return None
        n = self.env.num_envs
        base = self._draw_common_seed()
        return [{"noise_seed": base * n + i} for i in range(n)]

    def _candidate_seeds(self) -> list | None:
        """One reset seed for the whole generation (common objects; with ``fixed_objects`` the same one for every
        generation, or its list of one seed per env), else None."""
        if not self.common_objects:
            return None
        if not self.fixed_objects:
            return [self._draw_common_seed()] * self.pop_size
        if self.fixed_seed is None:
            self.fixed_seed = self._draw_common_seed()
        return [self.fixed_seed] * self.pop_size
