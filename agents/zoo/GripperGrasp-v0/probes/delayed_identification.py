"""Probe: what a second, later identification could be worth -- the hold switched to the true object's later.

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/delayed_identification.py   # ~2 min
    (after command_hlw12.txt for seed 0: runs/hlw12_s0/policy.json)
    PYTHONPATH=. python agents/zoo/GripperGrasp-v0/probes/delayed_identification.py \\
        --policy agents/zoo/GripperGrasp-v0/hold_lookup_policy.json --out delayed_identification_hle8.json   # HLE8

Recipe HLW12's estimate misses mostly the radius (``estimator_data.py``: with the true radius in the key the pooled
headroom rises by ~0.04, with the true stiffness not at all): at the policy's switch (20 ms after the detection)
the first finger has touched, the other often not -- the ball lies off centre by up to 1 cm, so the measured width
holds the radius plus an unknown offset until the second touch, tens of ms later. A policy could look the hold up
again then. Its best case is measured here: the policy (``--policy``; recipe HLW12 seed 0) holds with its own
choice from its switch ``s``, and from ``s + D`` with the hold its rule picks for the TRUE parameters (privileged;
eval.tune's ``phases`` schedule), for several delays D, on the first 50 objects of the probes' development set
(12,600,000+) and of the
four evaluation sets (12,800,000+ ... 13,100,000+); headroom against analog and the two-phase oracle of each set's
committed oracle subset, pooled over the four. D = 0 is the true parameters from the switch on. Also, on the
development set's stiff balls (k > 10^4.5 N/m, where the squeeze hardly compresses the ball): the measured width at
the detection minus the ball's diameter, and the steps from the detection until the measured width first comes
within 0.2 mm of the diameter (the second finger's touch). Writes ``delayed_identification.json`` beside this file.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import impedance_envs  # noqa: E402,F401  (registers the ids)
from agents import hold_lookup as hl  # noqa: E402
from estimate_ensemble import SETS, row_composites, set_headroom, write_output  # noqa: E402
from estimator_data import POLICY, features  # noqa: E402
from eval.tune import env_timing  # noqa: E402
from hold_oracle import ENV, constant  # noqa: E402

DELAYS = (10, 30, 60, 100, 150)


def second_touch(seeds: list[int], first: np.ndarray, truth: np.ndarray, d: dict) -> dict:
    """The measured width at the detection above the diameter [mm] and the steps until it comes within 0.2 mm of
    it, on the objects with log10 k > 4.5 (the approach played throughout; the width is the observation's)."""
    trace = hl.constant_action_traces(seeds, first)
    gap, later = [], []
    for o in range(len(seeds)):
        c = hl.detected_step(trace[o], d["detector"]["threshold"])
        if c is None or truth[o, 0] * 2 + 4 <= 4.5:
            continue
        width = (trace[o][:, 1] - trace[o][:, 0]) * hl.OBS_POSITION_SCALE
        diameter = 2 * (truth[o, 1] * 0.01 + 0.015)
        gap.append(1e3 * (width[c] - diameter))
        hit = np.flatnonzero(width[c:] <= diameter + 2e-4)
        later.append(int(hit[0]) if hit.size else None)
    return {"objects": len(gap), "width_above_diameter_mm": [round(float(v), 2) for v in gap],
            "steps_to_second_touch": later}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", type=Path, default=POLICY,
                   help="the fitted hold_lookup policy (default: recipe HLW12 seed 0's)")
    p.add_argument("--out", default="delayed_identification.json", help="the output's name, beside this file")
    args = p.parse_args(argv)
    if not args.policy.is_file():
        raise SystemExit(f"{args.policy}: missing; run its recipe's command (e.g. command_hlw12.txt) for seed 0 first")
    period, _ = env_timing(ENV)
    force_per_amp = float(gym.make(ENV).unwrapped.params.force_per_amp)
    d = hl.load_fitted(args.policy)
    table = hl.table_arrays(d)
    steps_total = gym.spec(ENV).max_episode_steps

    def pick(key):
        return [float(v) for v in hl.lookup_hold(table, key, d["k"], d.get("rule", "mean"))]

    out, pooled = {}, {"analog": [], "oracle": []}
    for base in (12_600_000, *SETS):
        seeds = list(range(base, base + 50))
        first, steps, feats = features(seeds, d, period, force_per_amp)
        truth = hl.object_parameters(seeds)
        if base == 12_600_000:
            out["stiff balls of the development set"] = second_touch(seeds, first, truth, d)
        rows: dict[str, list] = {}
        for o, sd in enumerate(seeds):
            s = steps[o]
            variants = {"the policy (estimate)": None, "true parameters from the switch": 0,
                        **{f"true parameters from the switch + {D} ms": D for D in DELAYS}}
            for name, delay in variants.items():
                if s is None:
                    sched = constant(first[o])
                else:
                    own, true = pick(hl.mlp_predict(d["mlp"], feats[o])[0]), pick(truth[o])
                    a0 = [float(v) for v in first[o]]
                    if delay is None:
                        sched = hl.hold_schedule(a0, own, s, period)
                    elif delay == 0:
                        sched = hl.hold_schedule(a0, true, s, period)
                    else:
                        sched = {"kind": "phases", "actions": [a0, own, true],
                                 "switch_times": [s * period, min(s + delay, steps_total - 1) * period]}
                rows.setdefault(name, []).append((sched, sd))
        comps = row_composites(rows, 50)
        out[str(base)] = set_headroom(base, comps, pooled)
        print(base, out[str(base)], flush=True)
    write_output(out, pooled, HERE / args.out)


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
