"""Steps per second of the gripper envs with random actions, single and batched, beside gymnasium's
InvertedPendulum-v5 in the same run (a MuJoCo env of similar size as the yardstick for the step rate).

    python -m benchmarks.bench_gripper_envs [--steps 10000] [--batch 64] [--batch-steps 1000] [--repeats 3]
        [--physics-step auto,2e-5] [--json out/bench_envs.json]

Single env: ``gym.make(id)`` (TimeLimit, OrderEnforcing, PassiveEnvChecker wrappers, as users get it),
actions sampled beforehand so that the sampler is not timed. Batched: ``gym.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` (one compiled call per step, threads over envs). Targets: single
>= 4x InvertedPendulum-v5, 64 batched >= 400,000 env-steps/s on 2 cores. ``--physics-step`` times the envs at
each given step ("auto": the per-object default; a number: fixed, e.g. 2e-5, the earlier default), the mean
physics steps per agent period of the run is printed beside.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np

import impedance_envs  # noqa: F401
from benchmarks.common import checked_json_path, single_env_steps_per_second
from impedance_envs._cli import blame, int_at_least, run_cli
from impedance_envs.gripper.layout import T

IDS = ["impedance_envs/GripperGrasp-v0", "impedance_envs/GripperTransport-v0", "impedance_envs/GripperPosition-v0"]


def best_of(repeats: int, fn, *args, **kw) -> float:
    """Best of several runs (as timeit): other processes on the machine only ever slow a run down."""
    return max(fn(*args, **kw) for _ in range(repeats))


def bench_single(env_id: str, steps: int, **kw) -> float:
    return single_env_steps_per_second(env_id, steps, repeats=1, **kw)


def mean_substeps(env_id: str, n: int = 256, **kw) -> float:
    """Mean physics steps per agent period over ``n`` resets (the per-object rule varies it)."""
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    venv.reset(seed=0)
    return float(venv.unwrapped.core.TASK[:, T.NSUB].mean())


def bench_batched(env_id: str, n: int, steps: int, **kw) -> float:
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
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
    ap.add_argument("--physics-step", default="auto", help="comma-separated: 'auto' and/or steps [s]")
    ap.add_argument("--json", type=Path, default=None, help="also write the results here")
    return ap


def main(argv: list[str] | None = None) -> None:
    run_cli(build_parser(), bench, argv)


def bench(args: argparse.Namespace) -> None:
    import impedance_envs.gripper.envs  # noqa: F401  (sets OMP_WAIT_POLICY before numba starts its threads)

    json_path = checked_json_path(args.json)

    print(f"numba threads: {numba.get_num_threads()}, OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}, "
          f"load average {os.getloadavg()[0]:.1f}")
    r = args.repeats
    ref = best_of(r, bench_single, "InvertedPendulum-v5", args.steps)
    print(f"{'InvertedPendulum-v5':36s} single {ref:9,.0f} steps/s")
    rows = [dict(env="InvertedPendulum-v5", single_steps_per_s=ref, load_average=os.getloadavg()[0])]
    threads = numba.get_num_threads()
    steps = args.physics_step.split(",")
    with blame("--physics-step"):
        steps = [s if s == "auto" else float(s) for s in steps]
    for step in steps:
        kw = {"physics_step": step}
        for env_id in IDS:
            s = best_of(r, bench_single, env_id, args.steps, **kw)
            b = best_of(r, bench_batched, env_id, args.batch, args.batch_steps, **kw)
            numba.set_num_threads(1)
            b1 = best_of(r, bench_batched, env_id, args.batch, args.batch_steps // 2, **kw)
            numba.set_num_threads(threads)
            print(f"{env_id:36s} step {str(step):>5s} ({mean_substeps(env_id, **kw):5.1f} substeps) single {s:9,.0f} "
                  f"steps/s ({s / ref:4.2f}x InvertedPendulum-v5)   batched x{args.batch}: {b:9,.0f} env-steps/s "
                  f"({threads} threads), {b1:9,.0f} (1 thread)", flush=True)
            rows.append(dict(env=env_id, physics_step=step, mean_substeps=mean_substeps(env_id, **kw),
                             single_steps_per_s=s, vs_inverted_pendulum=s / ref, batch=args.batch,
                             batched_env_steps_per_s=b, batched_threads=threads, batched_1_thread=b1,
                             load_average=os.getloadavg()[0]))
        print(f"load average {os.getloadavg()[0]:.1f}")
    if json_path is not None:
        json_path.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
