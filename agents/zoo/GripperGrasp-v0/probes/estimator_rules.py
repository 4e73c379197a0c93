"""Probe: with the identifier trained on 16,000 objects, which rule and k? (recipe HLE8's choice)

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/estimator_rules.py   # ~6 min
    PYTHONPATH=. python agents/zoo/GripperGrasp-v0/probes/estimator_rules.py --table runs/hle4096_s0/policy.json \\
        --out estimator_rules_4096.json                                                            # the 4096 table
    (after command_hle8.txt for seeds 0, 1, 2: runs/hle8_s{0,1,2}/policy.json; for --table, that policy file)

HLW12's k = 12 was chosen for an estimate whose radius error (0.33 in centred units) is wider than the
neighbourhood; with the MLP trained on 14,336 more objects (``estimator_data.py``: radius 0.20, log k 0.07) fewer
neighbours may do. Each HLE8 seed's MLP (the seeds differ only there), with the table, neighbours and cost table of
``--table`` (default: the HLE8 files' own, HLW12's 2048 objects; ``runs/hle4096_s0/policy.json``: the 4092 objects
of both policy-step files, fitted by ``command_hle8.txt``'s command on both files), plays the rules robust k = 5 /
8 and wide k = 8 / 12 on the first 50 objects of the probes' development set (12,600,000+) and of the four
evaluation sets (12,800,000+ ... 13,100,000+), as the policy plays them; headroom against analog and the two-phase
oracle of each set's committed oracle subset, pooled over the four. Writes ``estimator_rules.json`` (or ``--out``)
beside this file.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import impedance_envs  # noqa: E402,F401  (registers the ids)
from agents import hold_lookup as hl  # noqa: E402
from estimate_ensemble import SETS, pooled_headroom, set_headroom  # noqa: E402
from estimator_data import features  # noqa: E402
from eval.tune import env_timing, evaluate  # noqa: E402
from hold_oracle import ENV, constant  # noqa: E402

ROOT = HERE.parents[3]
POLICIES = [ROOT / "runs" / f"hle8_s{s}" / "policy.json" for s in (0, 1, 2)]
RULES = {"robust k=5": (5, False), "robust k=8": (8, False), "wide k=8": (8, True), "wide k=12": (12, True)}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--table", default=None, help="a fitted policy whose table is played (default: the HLE8 files')")
    p.add_argument("--out", default="estimator_rules.json", help="the output's name, beside this file")
    args = p.parse_args(argv)
    for f in POLICIES + ([Path(args.table)] if args.table else []):
        if not Path(f).is_file():
            raise SystemExit(f"{f}: missing; run command_hle8.txt for seeds 0, 1, 2 first (and the --table fit)")
    period, _ = env_timing(ENV)
    force_per_amp = float(gym.make(ENV).unwrapped.params.force_per_amp)
    ds = [hl.load_fitted(f) for f in POLICIES]
    t = hl.load_fitted(Path(args.table)) if args.table else ds[0]
    keys, holds, nbr, cost = hl.table_arrays(t)
    names = [f"seed {s}, {r}" for s in range(len(ds)) for r in RULES]
    out, pooled = {"table": str(args.table or POLICIES[0].relative_to(ROOT)), "table_objects": len(keys)}, {}
    for base in (12_600_000, *SETS):
        seeds = list(range(base, base + 50))
        first, steps, feats = features(seeds, ds[0], period, force_per_amp)
        rows = []
        for d in ds:
            for k, wide in RULES.values():
                for o, sd in enumerate(seeds):
                    if steps[o] is None:
                        rows.append((constant(first[o]), sd))
                        continue
                    est = hl.mlp_predict(d["mlp"], feats[o])[0]
                    near = np.argsort(np.linalg.norm(keys - est, axis=1), kind="stable")[:k]
                    hold = holds[hl.robust_choice(near, nbr, cost, wide=wide)]
                    rows.append((hl.hold_schedule(first[o], hold, steps[o], period), sd))
        res = evaluate(ENV, rows, chunk=2048)
        comps = {n: [m["composite"] for m in res[i * 50:(i + 1) * 50]] for i, n in enumerate(names)}
        out[str(base)] = set_headroom(base, comps, pooled)
        print(base, out[str(base)], flush=True)
    out["pooled over the four evaluation sets"] = pooled_headroom(pooled)
    out["pooled, mean over the seeds"] = {
        r: round(float(np.mean([out["pooled over the four evaluation sets"][f"seed {s}, {r}"]
                                for s in range(len(ds))])), 4) for r in RULES}
    (HERE / args.out).write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
