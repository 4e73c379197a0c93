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


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux), else what :mod:`platform` says."""
    import platform

    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict:
    """What a benchmark result depends on besides the code: CPU, core count, platform, Python, numba threads."""
    import os
    import platform

    import numba

    return {"cpu": cpu_model(), "cpu_count": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "numba_threads": numba.get_num_threads()}


def load_average() -> list[float]:
    """The 1, 5 and 15 minute load averages (what else ran on the machine while it was timed)."""
    import os

    return [round(v, 2) for v in os.getloadavg()]


def write_results(path: Path, command: str, load_at_start: list[float], results: list[dict]) -> None:
    """``path``: the benchmark's JSON -- ``{"command", "machine", "load_average": {"start", "end"},
    "results"}`` -- which :mod:`benchmarks.readme_tables` renders into the README."""
    import json

    path.write_text(json.dumps({"command": command, "machine": machine(),
                                "load_average": {"start": load_at_start, "end": load_average()},
                                "results": results}, indent=1) + "\n")


def pyplot():
    """matplotlib's pyplot on the Agg backend (files only, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def command_line(module: str, argv: list[str] | None) -> str:
    """The command that ran a benchmark, for its JSON."""
    import shlex
    import sys

    return f"python -m {module} " + shlex.join(sys.argv[1:] if argv is None else argv)
