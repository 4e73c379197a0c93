"""Probe: a second estimate and look-up once the second finger has touched (not the true parameters).

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/second_lookup.py   # 6-12 min
    (361 s alone, 715 s beside another probe; after command_hle8.txt for seed 0: runs/hle8_s0/policy.json)

``delayed_identification.py --policy <HLE8>`` bounded it: HLE8's hold from its switch, then the rule's hold for the
TRUE parameters 10 / 30 / 60 ms later, pooled 0.733 / 0.731 / 0.728 against HLE8's 0.717 -- the radius, most of the
estimate's error, shows only when the second finger touches (a median 49 ms after the detection, 29 ms after the
switch). Here the later hold is looked up (the same table and rule) for a second estimate: an MLP (as HLE8's: two
tanh layers of 64, 2000 epochs) on the first window's features and those of the ``--window`` observations ending
``--delay`` steps after the switch, played with HLE8's own hold from the switch; fitted on the table's objects and
the 14,336 estimator objects of HLE8 (reset seeds 30,000,000+), their episodes played as HLE8 plays them. Evaluated
on the first 50 objects of the probes' development set and of the four evaluation sets (pooled over the four), each
delay beside HLE8 itself. Writes ``second_lookup.json`` beside this file.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import impedance_envs  # noqa: E402,F401  (registers the ids)
from agents import hold_lookup as hl  # noqa: E402
from estimate_ensemble import SETS, row_composites, set_headroom, write_output  # noqa: E402
from eval.tune import env_timing  # noqa: E402
from hold_oracle import ENV  # noqa: E402

ROOT = HERE.parents[3]
POLICY = ROOT / "runs" / "hle8_s0" / "policy.json"


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--delays", type=int, nargs="+", default=[30, 60], help="[steps] after the switch")
    p.add_argument("--window", type=int, default=20)
    p.add_argument("--estimator-objects", type=int, default=14336)
    p.add_argument("--seed", type=int, default=0, help="the second MLP's torch seed")
    p.add_argument("--out", default="second_lookup.json")
    args = p.parse_args(argv)
    t0 = time.time()
    period, _ = env_timing(ENV)
    fpa = float(gym.make(ENV).unwrapped.params.force_per_amp)
    d = hl.load_fitted(POLICY)
    table = hl.table_arrays(d)
    w = d["window"]
    _, t_seeds, t_first, _ = hl.training_objects([ROOT / f for f in d["training"]["files"]])
    e_seeds = list(range(hl.ESTIMATOR_SEED, hl.ESTIMATOR_SEED + args.estimator_objects))
    seeds = list(t_seeds) + e_seeds
    first = np.vstack([t_first, hl.approach_actions(e_seeds)])
    labels = hl.object_parameters(seeds)
    mlps = {}
    for delay in args.delays:  # the fit's second stage (agents.hold_lookup.fit with --second-delay)
        x2, used = hl.second_samples(seeds, first, d, delay, args.window, period, fpa)
        mlps[delay] = hl.fit_mlp(x2, labels[used], args.seed)
        print("delay", delay, "samples", len(used), "loss", mlps[delay]["final_loss"], round(time.time() - t0),
              flush=True)
    out, pooled = {"args": vars(args)}, {}
    for base in (12_600_000, *SETS):
        sd = list(range(base, base + 50))
        f1 = hl.approach_actions(sd)
        st, q1, h1, pl = hl.first_stage_play(d, sd, f1, period, fpa)
        rows = {"HLE8": []} | {f"second look-up {D} ms after the switch": [] for D in args.delays}
        for o, s in enumerate(st):
            for name in rows:
                rows[name].append((hl.played_schedule(f1[o], h1[o], s, period), sd[o]))
            if s is None:
                continue
            for D in args.delays:
                q = hl.second_features(pl[o], s, q1[o], D, args.window, fpa, s - 1 - w)
                if q is None:
                    continue
                h2 = hl.lookup_hold(table, hl.mlp_predict(mlps[D], q)[0], d["k"], d["rule"])
                a0 = [float(v) for v in f1[o]]
                rows[f"second look-up {D} ms after the switch"][-1] = (
                    {"kind": "phases", "actions": [a0, [float(v) for v in h1[o]], [float(v) for v in h2]],
                     "switch_times": [s * period, (s + D) * period]}, sd[o])
        comps = row_composites(rows, 50)
        out[str(base)] = set_headroom(base, comps, pooled)
        print(base, out[str(base)], round(time.time() - t0), flush=True)
    write_output(out, pooled, HERE / args.out, t0)


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
