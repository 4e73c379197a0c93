"""Steps per second of RccContact-v0 and RccDeburr-v0 beside gymnasium's InvertedPendulum-v5.

    python -m benchmarks.bench_rcc [--steps 20000] [--json out/bench_rcc.json]

Each env is made with ``gymnasium.make`` (same wrappers for all), stepped with pre-drawn uniform
random actions, and reset whenever an episode ends (resets are counted in the time). One process,
one env at a time; the best of three repeats is reported. The RCC envs run at their default
frame_skip (2 control periods of 1 ms per step) and, for reference, at frame_skip=1, and batched
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, ``--n-envs``, env-steps/s with the
numba threads available). The load average of the machine is printed with the results.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import gymnasium as gym

import impedance_envs  # noqa: F401  (registers the ids)
from benchmarks.common import checked_json_path, single_env_steps_per_second
from impedance_envs._cli import int_at_least, run_cli

IDS = ["InvertedPendulum-v5", "impedance_envs/RccContact-v0", "impedance_envs/RccDeburr-v0"]


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int_at_least(1), default=20000, help="steps per repeat")
    ap.add_argument("--json", type=Path, default=None, help="also write the results here")
    ap.add_argument("--n-envs", type=int_at_least(1), nargs="*", default=[16, 64],
                    help="batch sizes of the batched envs (none: skip them)")
    return ap


def batched_env_steps_per_second(env_id: str, n_envs: int, steps: int, repeats: int = 3) -> float:
    """Env-steps per second of the batched env (random actions, seeded; autoreset), best of ``repeats``."""
    venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    venv.action_space.seed(0)
    n = max(steps // n_envs, 20)
    actions = [venv.action_space.sample() for _ in range(n)]
    for a in actions[:10]:
        venv.step(a)
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        for a in actions:
            venv.step(a)
        best = max(best, n * n_envs / (time.perf_counter() - t0))
    venv.close()
    return best


def main(argv: list[str] | None = None) -> None:
    run_cli(build_parser(), bench, argv)


def bench(args: argparse.Namespace) -> None:
    json_path = checked_json_path(args.json)
    results = {i: single_env_steps_per_second(i, args.steps) for i in IDS}
    for i in IDS[1:]:
        results[f"{i} (frame_skip=1)"] = single_env_steps_per_second(i, args.steps, frame_skip=1)
    for i in IDS[1:]:
        for n in args.n_envs:
            results[f"{i} ({n} batched, env-steps/s)"] = batched_env_steps_per_second(i, n, args.steps)
    ref = results[IDS[0]]
    import numba  # after the envs set OMP_WAIT_POLICY

    print(f"load average {os.getloadavg()[0]:.1f}, {os.cpu_count()} cpus, numba threads {numba.get_num_threads()}, "
          f"OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}")
    print(f"{'env':50s} {'steps/s':>10s} {'vs InvertedPendulum-v5':>24s}")
    for i, v in results.items():
        print(f"{i:50s} {v:10.0f} {v / ref:23.2f}x")
    if json_path is not None:
        json_path.write_text(json.dumps([dict(env=i, steps_per_s=v, vs_inverted_pendulum=v / ref,
                                              load_average=os.getloadavg()[0]) for i, v in results.items()], indent=1))


if __name__ == "__main__":
    main()
