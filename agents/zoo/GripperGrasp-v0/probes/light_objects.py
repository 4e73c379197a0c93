"""The light-band recipes' training objects: reset seeds of GripperGrasp-v0 whose sampled target force is below 5 N.

    PYTHONPATH=. python agents/zoo/GripperGrasp-v0/probes/light_objects.py            # LB96's three lists
    PYTHONPATH=. python agents/zoo/GripperGrasp-v0/probes/light_objects.py --per-seed 384 --name light384

Reset seeds from 20,000,000 up (a range no evaluation of this project uses), in order; the objects whose target
force (``env.unwrapped.episode["target_force"]``, sampled by ``ObjectDistribution``) is below ``--below`` N are
kept, and training seed k takes the k-th run of ``--per-seed`` of them: ``<name>_s<k>.json`` beside this file, a
list of reset seeds for ``train.cmaes``'s ``fixed_objects``. About 34 % of the sampled objects are below 5 N, so
the three lists of 96 (LB96, LB96G, LB96G1) span 20,000,005..20,000,887 and the three of 384 (LB384G1)
20,000,005..20,003,358: consecutive runs of one sequence, so ``light384_s0`` begins with LB96's three lists.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym

import impedance_envs  # noqa: F401  (registers the ids)

HERE = Path(__file__).resolve().parent
FIRST_SEED = 20_000_000


def light_seeds(count: int, below: float) -> list[int]:
    env = gym.make("impedance_envs/GripperGrasp-v0")
    out, s = [], FIRST_SEED
    while len(out) < count:
        env.reset(seed=s)
        if env.unwrapped.episode["target_force"] < below:
            out.append(s)
        s += 1
    return out


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--per-seed", type=int, default=96, help="objects per training seed (default 96)")
    p.add_argument("--seeds", type=int, default=3, help="training seeds (default 3)")
    p.add_argument("--below", type=float, default=5.0, help="target force bound [N] (default 5)")
    p.add_argument("--name", default="light_objects", help="file name stem (default light_objects)")
    a = p.parse_args(argv)
    if a.per_seed < 1 or a.seeds < 1:
        p.error("--per-seed and --seeds must be >= 1")
    seeds = light_seeds(a.per_seed * a.seeds, a.below)
    for k in range(a.seeds):
        part = seeds[k * a.per_seed:(k + 1) * a.per_seed]
        path = HERE / f"{a.name}_s{k}.json"
        path.write_text(json.dumps(part) + "\n")
        print(f"{path.name}: {len(part)} reset seeds {part[0]}..{part[-1]}")


if __name__ == "__main__":
    main()
