"""Training throughput of PPO and SAC on the batched gripper env, and where the time goes.

    python -m benchmarks.bench_training [--env impedance_envs/GripperGrasp-v0] [--algos ppo sac]
        [--n-envs 16 64 256] [--threads 1 2] [--steps 65536] [--out out/bench_training]

Each run builds its model exactly as ``train.train`` does (``resolve_config`` + ``build_model``: the env's
hyperparameters from ``train/hyperparams/<algo>.yml``, VecNormalize, the env's own batched VectorEnv through
the SB3 adapter), overriding only ``n_envs`` and the rollout/minibatch sizes named below, and then times
``model.learn`` for ``--steps`` env steps. The profile splits the wall time into

* ``env``: the SB3 VecEnv's ``step_wait`` (the compiled batched step plus the adapter's info dicts),
* ``policy``: the policy's forward passes while collecting (PPO: ``policy.forward``; SAC: ``model.predict``),
* ``buffer``: ``rollout_buffer.add`` / ``replay_buffer.add``,
* ``update``: ``model.train`` (the gradient steps; PPO: all epochs over the rollout),
* ``other``: the rest of the collection loop (VecNormalize, tensor conversions, callbacks, SB3 bookkeeping).

PPO's rollout is ``n_envs * n_steps`` with ``n_steps = --ppo-rollout // n_envs`` and minibatch
``--ppo-batch``; SAC does ``--sac-gradient-steps`` gradient steps of batch ``--sac-batch`` per vector step
(so its ratio of updates to env steps falls as ``n_envs`` grows: read its numbers with that in mind).
Writes ``<out>/results.json`` (with the machine and the load average; ``python -m benchmarks.readme_tables``
renders the README's table from it) and ``<out>/training_fps.png`` (env-steps/s against n_envs per algo and torch
thread count). Speed is measured, never asserted: report the output with the machine's load.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

from benchmarks.common import command_line, cpu_model, load_average, write_results
from impedance_envs._cli import UsageError, at_least, output_dir, run_cli


class _Timer:
    """Accumulates wall time of wrapped callables by category."""

    def __init__(self):
        self.total: dict[str, float] = {}

    def wrap(self, category: str, fn):
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.total[category] = self.total.get(category, 0.0) + time.perf_counter() - t0

        return timed


def _innermost_venv(venv):
    while hasattr(venv, "venv"):
        inner = venv.venv
        if not hasattr(inner, "step_wait"):
            break
        venv = inner
    return venv


def run_one(env_id: str, algo: str, n_envs: int, threads: int, steps: int, hp: dict, warmup: int,
            seed: int = 0) -> dict:
    import torch

    from train.train import Args, build_model, resolve_config

    torch.set_num_threads(threads)
    args = Args(env=env_id, algo=algo, seed=seed, n_envs=n_envs, vectorization="batched",
                total_timesteps=steps, hp=[f"{k}={json.dumps(v)}" for k, v in hp.items()], progress_bar=False)
    config = resolve_config(args)
    with tempfile.TemporaryDirectory() as tmp:
        model = build_model(config, Path(tmp))
        timer = _Timer()
        inner = _innermost_venv(model.get_env())
        inner.step_wait = timer.wrap("env", inner.step_wait)
        if algo == "ppo":
            model.policy.forward = timer.wrap("policy", model.policy.forward)
            model.rollout_buffer.add = timer.wrap("buffer", model.rollout_buffer.add)
        else:
            model.predict = timer.wrap("policy", model.predict)  # what _sample_action calls while collecting
            model.replay_buffer.add = timer.wrap("buffer", model.replay_buffer.add)
        model.train = timer.wrap("update", model.train)
        # Warm-up (kernel loading, first torch calls, one full rollout + update), then reset the clock.
        model.learn(total_timesteps=warmup, progress_bar=False)
        start = int(model.num_timesteps)
        timer.total.clear()
        t0 = time.perf_counter()
        model.learn(total_timesteps=steps, progress_bar=False, reset_num_timesteps=False)
        wall = time.perf_counter() - t0
        done = int(model.num_timesteps) - start
        model.get_env().close()
    parts = dict(timer.total)
    parts["other"] = max(wall - sum(parts.values()), 0.0)
    return {"env": env_id, "algo": algo, "n_envs": n_envs, "torch_threads": threads, "env_steps": done,
            "wall_s": wall, "env_steps_per_s": done / wall, "hyperparams": hp,
            "profile_s": parts}


def _plot(results: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    keys = sorted({(r["algo"], r["torch_threads"]) for r in results})
    for algo, threads in keys:
        rs = sorted((r for r in results if r["algo"] == algo and r["torch_threads"] == threads),
                    key=lambda r: r["n_envs"])
        ax.plot([r["n_envs"] for r in rs], [r["env_steps_per_s"] for r in rs], "o-",
                label=f"{algo.upper()}, torch threads {threads}")
    ax.set_xscale("log", base=2)
    ax.set_xlabel("n_envs (batched gripper env)")
    ax.set_ylabel("training env-steps/s")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(results[0]["env"].split("/")[-1] + " training throughput")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


@dataclass
class Args:
    """Training throughput of PPO and SAC on the batched gripper env, and where the time goes."""

    env: str = "impedance_envs/GripperGrasp-v0"
    """an id with a batched env and an SB3 adapter (the gripper and RCC ids)"""
    algos: list[Literal["ppo", "sac"]] = field(default_factory=lambda: ["ppo", "sac"])
    """algorithms"""
    n_envs: list[Annotated[int, at_least(1)]] = field(default_factory=lambda: [16, 64, 256])
    """batch sizes to time"""
    threads: list[Annotated[int, at_least(1)]] = field(default_factory=lambda: [1, 2])
    """torch thread counts to time"""
    steps: Annotated[int, at_least(1)] = 65536
    """env steps per PPO run"""
    sac_steps: Annotated[int, at_least(1)] = 8192
    """env steps per SAC run"""
    ppo_rollout: Annotated[int, at_least(1)] = 8192
    """PPO rollout size n_envs * n_steps"""
    ppo_batch: Annotated[int, at_least(1)] = 2048
    """PPO minibatch size"""
    ppo_epochs: Annotated[int, at_least(1)] = 5
    """PPO epochs per rollout"""
    sac_batch: Annotated[int, at_least(1)] = 256
    """SAC minibatch size"""
    sac_gradient_steps: Annotated[int, at_least(1)] = 1
    """SAC gradient steps per vector step"""
    out: str = "out/bench_training"
    """output directory (results.json, training_fps.png)"""


def main(argv: list[str] | None = None) -> None:
    run_cli(Args, lambda args: bench(args, argv), argv, description=__doc__)


def bench(args: Args, argv: list[str] | None = None) -> None:
    for name in ("algos", "n_envs", "threads"):
        if not getattr(args, name):
            raise UsageError(f"--{name.replace('_', '-')}: give at least one value")
    out = output_dir(args.out, "--out")
    load0 = load_average()
    results = []
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'algo':4} {'n_envs':>6} {'thr':>3} {'steps/s':>9} {'env':>6} {'policy':>6} {'buffer':>6} "
          f"{'update':>6} {'other':>6}   (fractions of wall)")
    for algo in args.algos:
        for threads in args.threads:
            for n in args.n_envs:
                if algo == "ppo":
                    n_steps = max(args.ppo_rollout // n, 1)
                    hp = {"n_steps": n_steps, "batch_size": min(args.ppo_batch, n * n_steps),
                          "n_epochs": args.ppo_epochs}
                    steps, warmup = args.steps, n * n_steps
                else:
                    hp = {"batch_size": args.sac_batch, "gradient_steps": args.sac_gradient_steps,
                          "learning_starts": 0, "buffer_size": max(args.sac_steps, 1)}
                    steps, warmup = args.sac_steps, 4 * n
                r = run_one(args.env, algo, n, threads, steps, hp, warmup)
                r["load_average"] = os.getloadavg()[0]
                results.append(r)
                f = {k: v / r["wall_s"] for k, v in r["profile_s"].items()}
                print(f"{algo:4} {n:6d} {threads:3d} {r['env_steps_per_s']:9.0f} {f.get('env', 0):6.2f} "
                      f"{f.get('policy', 0):6.2f} {f.get('buffer', 0):6.2f} {f.get('update', 0):6.2f} "
                      f"{f.get('other', 0):6.2f}", flush=True)
    write_results(out / "results.json", command_line("benchmarks.bench_training", argv), load0, results)
    _plot(results, out / "training_fps.png")
    print(f"wrote {out / 'results.json'} and {out / 'training_fps.png'}")


if __name__ == "__main__":
    main()
