"""Probe: the shipped policy (HLE8) with its approach action moved by one constant offset, searched on training objects.

    PYTHONPATH=. NUMBA_NUM_THREADS=1 python agents/zoo/GripperGrasp-v0/probes/approach_offset.py   # ~12 min
    PYTHONPATH=. NUMBA_NUM_THREADS=1 python agents/zoo/GripperGrasp-v0/probes/approach_offset.py --objects 1536 \
        --generations 12 --out approach_offset_1536.json   # ~25 min

Why: on the 200 objects of 13,300,000+ (``report_hls60/``) most of the gap between HLE8 (composite 2.321) and the
two-phase oracle (0.918) is the first impact (0.885 against 0.129), and most of that is the stiff objects (log10 k
>= 5.5: first impact 2.80 against the oracle's 0.43 at the same first-impact time, 0.158 s against 0.166 s): their
peak comes within a millisecond or two of the touch-down, long before the hold, so only the approach's gains decide
it. The approach is one constant action per object (the approach model reads the target force only). Here that
action plus one offset delta (clipped to the action box), the same for every object, is searched by CMA-ES
(``eval.tune.cma_search``: ``--popsize``, ``--generations``, sigma ``--sigma``, seed ``--seed``) for the least mean
composite of HLE8 played with it (its detector, window, MLP and robust look-up unchanged: its table was searched at
its own approach's switch, so this measures the approach's lever without re-fitting) on ``--objects`` training
objects of reset seeds 32,000,000+ (used nowhere else), then judged against HLE8 on the probes' five 50-object
sets (development 12,600,000+ and the first 50 of the four evaluation sets, pooled over the four;
``estimate_ensemble.SETS``). Writes ``approach_offset.json`` beside this file.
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
from eval.tune import cma_search, env_timing  # noqa: E402
from hold_oracle import ENV  # noqa: E402

POLICY = HERE.parent / "hold_lookup_policy.json"
SEARCH_SEED = 32_000_000


def played_rows(d: dict, seeds: list[int], approach: np.ndarray, period: float, fpa: float) -> list:
    """(schedule, reset seed) of each object as the policy ``d`` plays it with the approach actions ``approach``: the
    approach throughout where it never holds, else the approach until its switch and its hold from then on."""
    steps, _, holds = hl.first_stage(d, seeds, approach, period, fpa)
    return [(hl.played_schedule(approach[o], holds[o], s, period), seeds[o]) for o, s in enumerate(steps)]


def offset(approach: np.ndarray, delta) -> np.ndarray:
    return np.clip(approach + np.asarray(delta, np.float32), -1.0, 1.0).astype(np.float32)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--objects", type=int, default=512)
    p.add_argument("--popsize", type=int, default=8)
    p.add_argument("--generations", type=int, default=20)
    p.add_argument("--sigma", type=float, default=0.15)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="approach_offset.json")
    args = p.parse_args(argv)
    t0 = time.time()
    period, _ = env_timing(ENV)
    fpa = float(gym.make(ENV).unwrapped.params.force_per_amp)
    d = hl.load_fitted(POLICY)
    seeds = list(range(SEARCH_SEED, SEARCH_SEED + args.objects))
    first = hl.approach_actions(seeds)

    def cost(delta) -> float:
        return float(np.mean(row_composites({"x": played_rows(d, seeds, offset(first, delta), period, fpa)},
                                            len(seeds))["x"]))

    base = cost(np.zeros(5))
    best_x, best, evals = cma_search(lambda xs: [cost(x) for x in xs], np.zeros(5), args.sigma, args.popsize,
                                     args.generations, args.seed)
    print("search", round(base, 4), "->", round(best, 4), np.round(best_x, 3), round(time.time() - t0), flush=True)
    out = {"args": vars(args), "search": {"objects": [SEARCH_SEED, SEARCH_SEED + args.objects - 1],
                                          "evaluations": evals, "HLE8": round(base, 4),
                                          "HLE8 with the offset": round(best, 4),
                                          "offset (a, b, c, e, f)": [round(float(v), 4) for v in best_x]}}
    pooled = {}
    for b in (12_600_000, *SETS):
        sd = list(range(b, b + 50))
        f1 = hl.approach_actions(sd)
        rows = {"HLE8": played_rows(d, sd, f1, period, fpa),
                "HLE8 with the offset": played_rows(d, sd, offset(f1, best_x), period, fpa)}
        comps = row_composites(rows, 50)
        out[str(b)] = set_headroom(b, comps, pooled) | {f"{n} composite": round(float(np.mean(v)), 4)
                                                         for n, v in comps.items()}
        print(b, out[str(b)], round(time.time() - t0), flush=True)
    write_output(out, pooled, HERE / args.out, t0)


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
