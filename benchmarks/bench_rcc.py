"""Steps per second of RccContact-v0 and RccDeburr-v0 beside gymnasium's InvertedPendulum-v5.

    python -m benchmarks.bench_rcc [--steps 20000] [--json out/bench_rcc.json]

Each env is made with ``gymnasium.make`` (same wrappers for all), stepped with pre-drawn uniform
random actions, and reset whenever an episode ends (resets are counted in the time). One process,
one env at a time; the best of three repeats is reported. The RCC envs run at their default
frame_skip (2 control periods of 1 ms per step) and, for reference, at frame_skip=1, and batched
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, ``--n-envs``, env-steps/s with the
numba threads available). InvertedPendulum-v5 is timed again just before each row and the row's ratio is to that
(``reference_steps_per_s``). Writes ``--json`` (with the machine and the load average) and a bar plot beside it,
``<json stem>.png``; ``python -m benchmarks.readme_tables`` renders the README's table from the JSON.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import gymnasium as gym

import impedance_envs  # noqa: F401  (registers the ids)
from benchmarks.common import (
    checked_json_path,
    command_line,
    load_average,
    pyplot,
    single_env_steps_per_second,
    write_results,
)
from impedance_envs._cli import UsageError, at_least, run_cli

IDS = ["InvertedPendulum-v5", "impedance_envs/RccContact-v0", "impedance_envs/RccDeburr-v0"]


@dataclass
class Args:
    """Steps per second of RccContact-v0 and RccDeburr-v0 beside gymnasium's InvertedPendulum-v5."""

    steps: Annotated[int, at_least(1)] = 20000
    """steps per repeat"""
    json: Path = Path("out/bench_rcc.json")
    """the results; the plot (steps/s per env) goes beside it as .png"""
    n_envs: list[int] = field(default_factory=lambda: [16, 64])
    """batch sizes of the batched envs (none: skip them)"""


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
    run_cli(Args, lambda args: bench(args, argv), argv, description=__doc__)


def bench(args: Args, argv: list[str] | None = None) -> None:
    json_path = checked_json_path(args.json)
    load0 = load_average()
    for n in args.n_envs:
        if n < 1:
            raise UsageError(f"--n-envs: batch sizes must be >= 1, got {n}")
    runs = [(i, lambda i=i: single_env_steps_per_second(i, args.steps)) for i in IDS[1:]]
    runs += [(f"{i} (frame_skip=1)", lambda i=i: single_env_steps_per_second(i, args.steps, frame_skip=1))
             for i in IDS[1:]]
    runs += [(f"{i} ({n} batched, env-steps/s)", lambda i=i, n=n: batched_env_steps_per_second(i, n, args.steps))
             for i in IDS[1:] for n in args.n_envs]
    ref = single_env_steps_per_second(IDS[0], args.steps)
    rows = [dict(env=IDS[0], steps_per_s=ref, vs_inverted_pendulum=1.0)]
    print(f"{'env':50s} {'steps/s':>10s} {'vs InvertedPendulum-v5 timed just before':>42s}")
    print(f"{IDS[0]:50s} {ref:10.0f} {1.0:41.2f}x")
    for label, run in runs:
        # the yardstick again just before each row: this host's speed drifts by up to 1.5x within minutes (as in
        # bench_gripper_envs), so a ratio is only as good as the reference beside it
        ip = single_env_steps_per_second(IDS[0], args.steps)
        v = run()
        print(f"{label:50s} {v:10.0f} {v / ip:41.2f}x  ({ip:,.0f})", flush=True)
        rows.append(dict(env=label, steps_per_s=v, reference_steps_per_s=ip, vs_inverted_pendulum=v / ip))
    write_results(json_path, command_line("benchmarks.bench_rcc", argv), load0, rows)
    plot(rows, json_path.with_suffix(".png"))
    print(f"wrote {json_path} and {json_path.with_suffix('.png')}")


def plot(rows: list[dict], path: Path) -> None:
    """Steps/s of each env (a bar each), InvertedPendulum-v5 first."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    labels = [r["env"].removeprefix("impedance_envs/") for r in rows]
    ax.barh(range(len(rows)), [r["steps_per_s"] for r in rows], color=[f"C{i}" for i in range(len(rows))])
    ax.set_yticks(range(len(rows)), labels, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("steps/s (single env, random actions)")
    ax.grid(True, axis="x", alpha=0.3)
    ax.set_title("RCC envs beside InvertedPendulum-v5")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
