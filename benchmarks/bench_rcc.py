"""Steps per second of RccContact-v0 and RccDeburr-v0 beside gymnasium's InvertedPendulum-v5.

    python -m benchmarks.bench_rcc [--steps 20000] [--json out/bench_rcc.json]

Each env is made with ``gymnasium.make`` (same wrappers for all), stepped with pre-drawn uniform
random actions, and reset whenever an episode ends (resets are counted in the time). One process,
one env at a time; the best of three repeats is reported. The RCC envs run at their default
frame_skip (2 control periods of 1 ms per step) and, for reference, at frame_skip=1.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import impedance_envs  # noqa: F401  (registers the ids)
from benchmarks.common import checked_json_path, single_env_steps_per_second
from impedance_envs._cli import int_at_least, run_cli

IDS = ["InvertedPendulum-v5", "impedance_envs/RccContact-v0", "impedance_envs/RccDeburr-v0"]


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int_at_least(1), default=20000, help="steps per repeat")
    ap.add_argument("--json", type=Path, default=None, help="also write the results here")
    return ap


def main(argv: list[str] | None = None) -> None:
    run_cli(build_parser(), bench, argv)


def bench(args: argparse.Namespace) -> None:
    json_path = checked_json_path(args.json)
    results = {i: single_env_steps_per_second(i, args.steps) for i in IDS}
    for i in IDS[1:]:
        results[f"{i} (frame_skip=1)"] = single_env_steps_per_second(i, args.steps, frame_skip=1)
    ref = results[IDS[0]]
    print(f"{'env':50s} {'steps/s':>10s} {'vs InvertedPendulum-v5':>24s}")
    for i, v in results.items():
        print(f"{i:50s} {v:10.0f} {v / ref:23.2f}x")
    if json_path is not None:
        json_path.write_text(json.dumps([dict(env=i, steps_per_s=v, vs_inverted_pendulum=v / ref,
                                              load_average=os.getloadavg()[0]) for i, v in results.items()], indent=1))


if __name__ == "__main__":
    main()
