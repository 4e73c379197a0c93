"""Steps per second of the gripper envs with random actions, single and batched, beside gymnasium's
InvertedPendulum-v5 in the same run (issue 3, section 9).

    python -m benchmarks.bench_gripper_envs [--steps 10000] [--batch 64] [--batch-steps 1000] [--repeats 3]

Single env: ``gym.make(id)`` (TimeLimit, OrderEnforcing, PassiveEnvChecker wrappers, as users get it),
actions sampled beforehand so that the sampler is not timed. Batched: ``gym.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` (one compiled call per step, threads over envs). Targets: single
>= 2x InvertedPendulum-v5, 64 batched >= 200,000 env-steps/s on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numba
import numpy as np

import impedance_envs  # noqa: F401
from benchmarks.common import single_env_steps_per_second
from impedance_envs._cli import int_at_least, run_cli

IDS = ["impedance_envs/GripperGrasp-v0", "impedance_envs/GripperTransport-v0", "impedance_envs/GripperPosition-v0"]


def best_of(repeats: int, fn, *args) -> float:
    """Best of several runs (as timeit): other processes on the machine only ever slow a run down."""
    return max(fn(*args) for _ in range(repeats))


def bench_single(env_id: str, steps: int) -> float:
    return single_env_steps_per_second(env_id, steps, repeats=1)


def bench_batched(env_id: str, n: int, steps: int) -> float:
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    rng = np.random.default_rng(0)
    shape = venv.action_space.shape
    actions = rng.uniform(-1, 1, (steps,) + shape).astype(np.float32)
    for a in actions[:50]:
        venv.step(a)
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    return n * steps / (time.perf_counter() - t0)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int_at_least(1), default=10000, help="single-env steps per env")
    ap.add_argument("--batch", type=int_at_least(1), default=64, help="envs in the batched run")
    ap.add_argument("--batch-steps", type=int_at_least(2), default=1000, help="batched steps per env id")
    ap.add_argument("--repeats", type=int_at_least(1), default=3, help="report the best of this many runs")
    return ap


def main(argv: list[str] | None = None) -> None:
    run_cli(build_parser(), bench, argv)


def bench(args: argparse.Namespace) -> None:
    import impedance_envs.gripper.envs  # noqa: F401  (sets OMP_WAIT_POLICY before numba starts its threads)

    print(f"numba threads: {numba.get_num_threads()}, OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}, "
          f"load average {os.getloadavg()[0]:.1f}")
    r = args.repeats
    ref = best_of(r, bench_single, "InvertedPendulum-v5", args.steps)
    print(f"{'InvertedPendulum-v5':36s} single {ref:9,.0f} steps/s")
    threads = numba.get_num_threads()
    for env_id in IDS:
        s = best_of(r, bench_single, env_id, args.steps)
        b = best_of(r, bench_batched, env_id, args.batch, args.batch_steps)
        numba.set_num_threads(1)
        b1 = best_of(r, bench_batched, env_id, args.batch, args.batch_steps // 2)
        numba.set_num_threads(threads)
        print(f"{env_id:36s} single {s:9,.0f} steps/s ({s / ref:4.2f}x InvertedPendulum-v5)   "
              f"batched x{args.batch}: {b:9,.0f} env-steps/s ({threads} threads), {b1:9,.0f} (1 thread)")


if __name__ == "__main__":
    main()
