"""Probe: a correction of the looked-up hold, searched on the objective itself -- does the lookup leave an
error a gain vector common to all objects (or affine in the estimate) can take back?

    PYTHONPATH=. NUMBA_NUM_THREADS=1 python agents/zoo/GripperGrasp-v0/probes/hold_residual.py \\
        --inputs affine --objects 256 --generations 40 --popsize 12      # ~6 min; also --inputs bias --objects 512

The shipped policy (recipe HLE8 seed 0, ``hold_lookup_policy.json``) chooses its hold from a table made on the
training objects' TRUE parameters; on a new object it looks up its estimate. Here its hold becomes
clip(hold + W [1, estimate]) (``affine``: W 5 x 4, 20 numbers) or clip(hold + w) (``bias``: 5), W = 0.5 x the
CMA-ES point in [-1, 1] (``eval.tune.cma_search``, seed 1, sigma0 0.3, the zero correction evaluated first),
minimizing the mean composite on ``--objects`` new objects (reset seeds 31,000,000+, never used elsewhere; the
approach, the detection and the estimate are the policy's and do not depend on W, so each candidate is one batched
rollout of two-phase schedules). Then the policy with and without the correction on the probes' first 50 objects
of the development set (12,600,000+) and of the four evaluation sets (headroom against each set's committed
oracle subset, pooled over the four, ``estimate_ensemble.set_headroom``). Writes ``hold_residual_<inputs>.json``.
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
from estimate_ensemble import SETS, pooled_headroom, set_headroom  # noqa: E402
from eval.tune import cma_search, env_timing, evaluate  # noqa: E402

POLICY = HERE.parent / "hold_lookup_policy.json"
FIRST_SEED = 31_000_000
SCALE = 0.5


def prepare(seeds: list[int], d: dict, period: float, force_per_amp: float) -> list[tuple]:
    """Per object (seed, approach action, policy step or None, estimate, looked-up hold), as the policy plays it."""
    table = hl.table_arrays(d)
    thr, w = d["detector"]["threshold"], d["window"]
    first = hl.approach_actions(seeds)
    trace = hl.constant_action_traces(seeds, first)
    out = []
    for o, sd in enumerate(seeds):
        s = hl.policy_step(trace[o], thr, w)
        if s is None:
            out.append((sd, first[o], None, None, None))
            continue
        est = hl.mlp_predict(d["mlp"], hl.window_features(trace[o], s - 1 - w, w, period, force_per_amp))[0]
        out.append((sd, first[o], s, est, hl.lookup_hold(table, est, d["k"], d.get("rule", "mean"))))
    return out


def rows(objs: list[tuple], x: np.ndarray, inputs: str, period: float) -> list[tuple[dict, int]]:
    """eval.tune rows of the objects with the correction ``x`` (CMA-ES units)."""
    out = []
    for sd, a0, s, est, hold in objs:
        if s is None:
            out.append(({"kind": "constant", "action": [float(v) for v in a0]}, sd))
            continue
        z = np.r_[1.0, est] if inputs == "affine" else np.ones(1)
        out.append((hl.hold_schedule(a0, np.clip(hold + SCALE * np.asarray(x).reshape(5, -1) @ z, -1, 1), s, period),
                    sd))
    return out


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--inputs", choices=("affine", "bias"), default="affine")
    p.add_argument("--objects", type=int, default=256)
    p.add_argument("--generations", type=int, default=40)
    p.add_argument("--popsize", type=int, default=12)
    args = p.parse_args(argv)
    period, _ = env_timing(hl.ENV)
    force_per_amp = float(gym.make(hl.ENV).unwrapped.params.force_per_amp)
    d = hl.load_fitted(POLICY)
    t0 = time.time()
    train = [o for o in prepare(list(range(FIRST_SEED, FIRST_SEED + args.objects)), d, period, force_per_amp)
             if o[2] is not None]

    def objective(xs):
        c = [m["composite"] for m in evaluate(hl.ENV, [r for x in xs for r in rows(train, x, args.inputs, period)],
                                              chunk=2048)]
        return np.array(c).reshape(len(xs), len(train)).mean(axis=1)

    n = 5 * (4 if args.inputs == "affine" else 1)
    x0 = np.zeros(n)
    before = float(objective([x0])[0])
    best, after, evals = cma_search(objective, x0, 0.3, args.popsize, args.generations, 1)
    out = {"policy": str(POLICY.relative_to(HERE.parents[3])), "inputs": args.inputs,
           "training": {"seeds": [FIRST_SEED, FIRST_SEED + args.objects - 1], "held_objects": len(train),
                        "composite_without": round(before, 4), "composite_with": round(after, 4),
                        "evaluations": evals, "popsize": args.popsize, "generations": args.generations,
                        "wall_time_s": round(time.time() - t0, 1)},
           "correction": (SCALE * best.reshape(5, -1)).round(4).tolist()}
    pooled: dict = {"analog": [], "oracle": []}
    for base in (12_600_000, *SETS):
        objs = prepare(list(range(base, base + 50)), d, period, force_per_amp)
        comps = {name: [m["composite"] for m in evaluate(hl.ENV, rows(objs, x, args.inputs, period), chunk=2048)]
                 for name, x in (("the policy", x0), ("the policy, corrected", best))}
        out[str(base)] = set_headroom(base, comps, pooled)
        print(base, out[str(base)], flush=True)
    out["pooled over the four evaluation sets"] = pooled_headroom(pooled)
    (HERE / f"hold_residual_{args.inputs}.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
