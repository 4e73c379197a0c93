"""Timing helpers shared by the env benchmarks (one loop, so every env and the InvertedPendulum-v5 reference
are timed the same way)."""

from __future__ import annotations

import time
from pathlib import Path

import gymnasium as gym


def single_env_steps_per_second(env_id: str, steps: int, repeats: int = 3, warmup: int = 200, **kwargs) -> float:
    """Steps per second of ``gym.make(env_id, **kwargs)`` with random actions (pre-sampled, seeded), resetting at
    episode ends; the best of ``repeats`` timed runs after ``warmup`` untimed steps (as timeit: other processes
    only ever slow a run down)."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    for a in actions[:warmup]:  # first calls touch caches (compiled kernels are cached on disk)
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    best = 0.0
    for _ in range(repeats):
        env.reset(seed=1)
        t0 = time.perf_counter()
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        best = max(best, steps / (time.perf_counter() - t0))
    env.close()
    return best


def checked_json_path(path: Path | None) -> Path | None:
    """The ``--json`` argument of a benchmark: a file name (not a directory) whose folder is created now, so a
    bad path fails before the timing runs."""
    from impedance_envs._cli import UsageError, output_dir

    if path is None:
        return None
    if path.is_dir():
        raise UsageError(f"--json {path}: is a directory, expected a file name")
    output_dir(path.parent, "--json")
    return path
