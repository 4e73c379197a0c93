"""Probe: does the identifier improve with more objects than the hold table has?

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/estimator_data.py   # ~10 min
    (after command_hlw12.txt for seed 0: runs/hlw12_s0/policy.json)

The MLP of recipes HL2048 / HLR5 / HLW12 is fitted on the 2048 objects of the hold table (it needs their true
parameters only, not their hold-oracle actions), and the estimate is half of what the policy loses against the
same table keyed by the true parameters (zoo README, HLW12). An identifier's training objects cost one approach
episode each (the approach's constant action, the detection and the window's features), so here the MLP is fitted
on the table's objects plus ``--extra`` objects of reset seeds 30,000,000+ (never used by this project), and recipe
HLW12's seed-0 table, rule and k play the first 50 objects of the probes' development set (12,600,000+) and of the
four evaluation sets (12,800,000+ ... 13,100,000+) with each MLP -- and, to see which parameter's error costs, with
the estimate's target force, stiffness or radius replaced by the true one (the largest MLP), and with all three true.
Reported: the held-out RMSE of each estimated parameter on those 250 objects (centred units, ``FEATURE_NAMES``), and
the headroom per set and pooled over the four (analog and the two-phase oracle of each set's committed oracle
subset). Writes ``estimator_data.json`` beside this file (``--hidden 128 --epochs 4000 --extra 14336 --out
estimator_data_h128.json``: a wider MLP trained longer).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import impedance_envs  # noqa: E402,F401  (registers the ids)
from agents import hold_lookup as hl  # noqa: E402
from eval.tune import env_timing, evaluate  # noqa: E402
from estimate_ensemble import SETS, pooled_headroom, set_headroom  # noqa: E402
from hold_oracle import ENV, agent_actions  # noqa: E402
from robust_lookup import switch_steps  # noqa: E402

ROOT = HERE.parents[3]
POLICY = ROOT / "runs" / "hlw12_s0" / "policy.json"


def features(seeds: list[int], d: dict, period: float, force_per_amp: float):
    """(approach actions, traces' hold steps, {object: window features}) of the policy ``d`` on ``seeds``."""
    first = agent_actions(seeds)
    trace = hl.constant_action_traces(seeds, first)
    steps = switch_steps(trace, d)
    feats = {o: hl.window_features(trace[o], s - 1 - d["window"], d["window"], period, force_per_amp)
             for o, s in enumerate(steps) if s is not None}
    return first, steps, feats


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--extra", type=int, nargs="+", default=[6144, 14336],
                   help="estimator-only objects added to the table's (one MLP per value; 0 is the recipe's MLP)")
    p.add_argument("--seed", type=int, default=0, help="the MLP's torch seed")
    p.add_argument("--hidden", type=int, default=64, help="the extra MLPs' hidden width (the recipe's: 64)")
    p.add_argument("--epochs", type=int, default=2000, help="the extra MLPs' full-batch epochs (the recipe's: 2000)")
    p.add_argument("--out", default="estimator_data.json", help="the output's name, beside this file")
    args = p.parse_args(argv)
    if not POLICY.is_file():
        raise SystemExit(f"{POLICY}: missing; run command_hlw12.txt for seed 0 first")
    period, _ = env_timing(ENV)
    force_per_amp = float(gym.make(ENV).unwrapped.params.force_per_amp)
    d = hl.load_fitted(POLICY)
    table = hl.table_arrays(d)
    _, seeds, first, _ = hl.training_objects([ROOT / f for f in d["training"]["files"]])

    t0 = time.time()
    thr, w = d["detector"]["threshold"], d["window"]
    x, y, _ = hl.mlp_samples(seeds, first, thr, w, period, force_per_amp)  # the recipe's MLP data (fit's)
    extra_seeds = list(range(hl.ESTIMATOR_SEED, hl.ESTIMATOR_SEED + max(args.extra)))
    xe, ye, e_used = hl.mlp_samples(extra_seeds, hl.approach_actions(extra_seeds), thr, w, period, force_per_amp)
    print(f"{len(xe)} MLP samples of {len(extra_seeds)} extra objects, {time.time() - t0:.0f} s", flush=True)
    mlps = {0: d["mlp"]}
    for n in args.extra:
        if n == 0:
            continue
        take = np.asarray(e_used) < n  # the samples of the first n extra objects
        xa, ya = np.vstack([x, xe[take]]), np.vstack([y, ye[take]])
        t1 = time.time()
        mlps[n] = hl.fit_mlp(xa, ya, args.seed, args.hidden, args.epochs)
        print(f"MLP on {len(xa)} objects: loss {mlps[n]['final_loss']:.4f}, {time.time() - t1:.0f} s", flush=True)

    out = {}
    pooled, errs = {"analog": [], "oracle": []}, {}
    for base in (12_600_000, *SETS):
        sd = list(range(base, base + 50))
        fa, st, fe = features(sd, d, period, force_per_amp)
        truth = hl.object_parameters(sd)
        comps = {}
        variants = {str(n): (mlp, ()) for n, mlp in mlps.items()}
        variants |= {f"{n}, exact target": (mlp, (2,)) for n, mlp in mlps.items()}
        variants |= {f"{n}, true log k": (mlp, (0,)) for n, mlp in mlps.items() if n == max(mlps)}
        variants |= {f"{n}, true radius": (mlp, (1,)) for n, mlp in mlps.items() if n == max(mlps)}
        variants["true parameters"] = (mlps[0], (0, 1, 2))
        for name, (mlp, true_cols) in variants.items():
            def choose(o, mlp=mlp, true_cols=true_cols, name=name, fe=fe, truth=truth):
                est = hl.mlp_predict(mlp, fe[o])[0]
                errs.setdefault(name, []).append(est - truth[o])
                est[list(true_cols)] = truth[o][list(true_cols)]
                return hl.lookup_hold(table, est, d["k"], d.get("rule", "mean"))
            scheds = [hl.played_schedule(fa[o], None if st[o] is None else choose(o), st[o], period)
                      for o in range(len(sd))]
            comps[name] = [m["composite"] for m in evaluate(ENV, list(zip(scheds, sd, strict=True)))]
        out[str(base)] = set_headroom(base, comps, pooled)
        print(base, out[str(base)], flush=True)
    out["pooled over the four evaluation sets"] = pooled_headroom(pooled)
    rmse = {str(n): np.sqrt(np.mean(np.square(errs[str(n)]), axis=0)).round(4).tolist() for n in mlps}
    out["rmse"] = {n: dict(zip(d["parameters"], r, strict=True)) for n, r in rmse.items()}
    out["mlp_samples"] = {str(n): len(x) + int(np.sum(np.asarray(e_used) < n)) for n in mlps}
    (HERE / args.out).write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
