"""Steps per second of the gripper envs with random actions, single and batched, beside gymnasium's
InvertedPendulum-v5 in the same run (a MuJoCo env of similar size as the yardstick for the step rate).

    python -m benchmarks.bench_gripper_envs [--steps 10000] [--batch 64] [--batch-steps 1000] [--repeats 3]
        [--physics-step auto,2e-5] [--contact-events off,on] [--threads 2 1] [--json out/bench_envs.json]

Single env: ``gym.make(id)`` (TimeLimit, OrderEnforcing, PassiveEnvChecker wrappers, as users get it),
actions sampled beforehand so that the sampler is not timed; InvertedPendulum-v5 is timed again just before each
env and the ratio is to that measurement (the hosts' speed drifts within minutes). Batched:
``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` (one compiled call per step, threads
over envs). Targets: single
>= 4x InvertedPendulum-v5, 64 batched >= 400,000 env-steps/s on 2 cores. ``--physics-step`` times the envs at
each given step ("auto": the per-object default; a number: fixed, e.g. 2e-5, the earlier default), the mean
physics steps per agent period of the run is printed beside. ``--contact-events off,on`` times each env also
with ``GripperParams.contact_events`` (contact on/off located inside the step) on its default params. Writes
``--json`` (with the machine and the load average, :func:`benchmarks.common.write_results`) and a plot beside
it, ``<json stem>.png``: env-steps/s against n_envs and threads; ``python -m benchmarks.readme_tables`` renders
the README's table from the JSON.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import gymnasium as gym
import numba
import numpy as np

import impedance_envs  # noqa: F401
from benchmarks.common import (
    checked_json_path,
    command_line,
    load_average,
    pyplot,
    single_env_steps_per_second,
    write_results,
)
from impedance_envs._cli import UsageError, at_least, blame, run_cli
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


@dataclass
class Args:
    """Steps per second of the gripper envs with random actions, single and batched, beside InvertedPendulum-v5."""

    steps: Annotated[int, at_least(1)] = 10000
    """single-env steps per env"""
    batch: list[Annotated[int, at_least(1)]] = field(default_factory=lambda: [64])
    """envs in the batched runs (several: one run per size, e.g. --batch 16 64 256)"""
    batch_steps: Annotated[int, at_least(2)] = 1000
    """batched steps per env id (half of it with 1 thread)"""
    threads: list[Annotated[int, at_least(1)]] | None = None
    """numba thread counts of the batched runs (None: numba's count, and 1)"""
    repeats: Annotated[int, at_least(1)] = 3
    """report the best of this many runs"""
    physics_step: str = "auto"
    """comma-separated: 'auto' and/or steps [s], e.g. auto,2e-5"""
    contact_events: str = "off"
    """comma-separated: off and/or on (GripperParams.contact_events of the envs' default params)"""
    max_physics_step: float | None = None
    """h_max of the 'auto' rule [s] for every env of this run (their task classes' max_physics_step); None: theirs"""
    json: Path = Path("out/bench_envs.json")
    """the results; the plot (env-steps/s against n_envs and threads) goes beside it as .png"""


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, lambda args: bench(args, argv), argv, description=__doc__)


def bench(args: Args, argv: list[str] | None = None) -> None:
    import impedance_envs.gripper.envs  # noqa: F401  (sets OMP_WAIT_POLICY before numba starts its threads)

    json_path = checked_json_path(args.json)
    with blame("--physics-step"):
        steps = [s if s == "auto" else float(s) for s in args.physics_step.split(",")]
    modes = args.contact_events.split(",")
    if not modes or set(modes) - {"off", "on"}:
        raise UsageError(f"--contact-events: give off and/or on, got {args.contact_events!r}")
    if not args.batch:
        raise UsageError("--batch: give at least one batch size")
    most = numba.get_num_threads()
    threads = list(dict.fromkeys(args.threads or [most, 1]))
    if max(threads) > most:
        raise UsageError(f"--threads: numba has {most} threads here, got {max(threads)}")

    if args.max_physics_step is not None:
        if not 0 < args.max_physics_step < 1e-3:
            raise UsageError(f"--max-physics-step: must be in (0, 1e-3) s, got {args.max_physics_step!r}")
        for env_id in IDS:
            type(gym.make(env_id).unwrapped).task_class.max_physics_step = args.max_physics_step
    load0 = load_average()
    print(f"numba threads: {most}, OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}, "
          f"load average {load0[0]:.1f}")
    r = args.repeats
    ref = best_of(r, bench_single, "InvertedPendulum-v5", args.steps)
    print(f"{'InvertedPendulum-v5':36s} single {ref:9,.0f} steps/s")
    rows = [dict(env="InvertedPendulum-v5", single_steps_per_s=ref, load_average=os.getloadavg()[0])]
    for step, mode in ((st, m) for st in steps for m in modes):
        for env_id in IDS:
            kw = {"physics_step": step}
            if mode == "on":
                kw["params"] = gym.make(env_id).unwrapped.params.replace(contact_events=True)
            # the yardstick again just before each env: this host's speed drifts by up to 1.5x within minutes, so
            # a ratio is only as good as the reference beside it
            ip = best_of(r, bench_single, "InvertedPendulum-v5", args.steps)
            s = best_of(r, bench_single, env_id, args.steps, **kw)
            batched = []
            for n in args.batch:
                for t in threads:
                    numba.set_num_threads(t)
                    n_steps = args.batch_steps if t == most else args.batch_steps // 2
                    batched.append(dict(n_envs=n, threads=t,
                                        env_steps_per_s=best_of(r, bench_batched, env_id, n, n_steps, **kw)))
                    numba.set_num_threads(most)
            sub = mean_substeps(env_id, **kw)
            cells = ", ".join(f"x{b['n_envs']} {b['threads']} thr {b['env_steps_per_s']:,.0f}" for b in batched)
            print(f"{env_id:36s} step {str(step):>5s} contact events {mode:3s} ({sub:5.1f} substeps) single {s:9,.0f} "
                  f"steps/s ({s / ip:4.2f}x InvertedPendulum-v5 at {ip:,.0f} just before)   batched env-steps/s: "
                  f"{cells}", flush=True)
            rows.append(dict(env=env_id, physics_step=step, contact_events=mode == "on", mean_substeps=sub,
                             single_steps_per_s=s, reference_steps_per_s=ip, vs_inverted_pendulum=s / ip,
                             batched=batched, load_average=os.getloadavg()[0]))
        print(f"load average {os.getloadavg()[0]:.1f}")
    write_results(json_path, command_line("benchmarks.bench_gripper_envs", argv), load0, rows)
    plot(rows, json_path.with_suffix(".png"))
    print(f"wrote {json_path} and {json_path.with_suffix('.png')}")


def plot(rows: list[dict], path: Path) -> None:
    """Env-steps/s against n_envs, one line per env, physics step and thread count; the single env at
    n_envs = 1 and InvertedPendulum-v5 as a dotted line."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ref = next(r["single_steps_per_s"] for r in rows if r["env"] == "InvertedPendulum-v5")
    ax.axhline(ref, color="k", ls=":", lw=1, label="InvertedPendulum-v5 (single)")
    for i, r in enumerate(row for row in rows if "batched" in row):
        name = f"{r['env'].split('/')[-1]} {r['physics_step']}" + (" events" if r.get("contact_events") else "")
        for j, t in enumerate(sorted({b["threads"] for b in r["batched"]}, reverse=True)):
            bs = sorted((b for b in r["batched"] if b["threads"] == t), key=lambda b: b["n_envs"])
            ax.plot([1] + [b["n_envs"] for b in bs], [r["single_steps_per_s"]] + [b["env_steps_per_s"] for b in bs],
                    ("o-", "s--", "^:")[j % 3], color=f"C{i}", label=f"{name}, {t} thread{'s' * (t > 1)}")
    ax.set_xscale("log", base=2)
    sizes = sorted({1} | {b["n_envs"] for r in rows for b in r.get("batched", [])})
    ax.set_xticks(sizes, [str(n) for n in sizes])
    ax.set_yscale("log")
    ax.set_xlabel("n_envs (1: the single env through gym.make)")
    ax.set_ylabel("env-steps/s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    ax.set_title("Gripper envs, random actions")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
