"""Probe: what the policy's switch costs -- each object's own hold searched at the switch a window of W
observations after the detection gives, for several W (privileged: the bound of any table keyed at that switch).

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/switch_window_bound.py   # ~6 min

The shipped policy (recipe HLE8 seed 0, ``hold_lookup_policy.json``) detects the touch-down and holds from the
detection + 1 + ``window`` (20) observations on. Here, for windows 0 / 5 / 10 / 20 and every object the detector
finds, the constant hold from that step on is searched on the object itself (``eval.oracle.lockstep_cma``, popsize
8, 16 generations, sigma0 0.3; starts: HLE8's own choice, the approach action, the tuned action), after the
policy's approach; objects it never detects play the approach. On the first 50 objects of the probes' development
set (12,600,000+) and of the four evaluation sets (headroom against each set's committed oracle subset, pooled over
the four, ``estimate_ensemble.set_headroom``). Writes ``switch_window_bound.json`` beside this file.
"""

from __future__ import annotations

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
from eval.oracle import lockstep_cma  # noqa: E402
from eval.tune import env_timing, evaluate  # noqa: E402
from hold_oracle import constant  # noqa: E402
from impedance_envs.baselines.tuned import tuned_values  # noqa: E402

POLICY = HERE.parent / "hold_lookup_policy.json"
WINDOWS = (0, 5, 10, 20)
POPSIZE, GENERATIONS, SIGMA0 = 8, 16, 0.3


def main() -> None:
    period, _ = env_timing(hl.ENV)
    force_per_amp = float(gym.make(hl.ENV).unwrapped.params.force_per_amp)
    d = hl.load_fitted(POLICY)
    table = hl.table_arrays(d)
    thr, w0 = d["detector"]["threshold"], d["window"]
    tuned = np.array(tuned_values(hl.ENV)["action"], dtype=np.float64)
    out, pooled = {"policy": str(POLICY.relative_to(HERE.parents[3]))}, {"analog": [], "oracle": []}
    t0 = time.time()
    for base in (12_600_000, *SETS):
        seeds = list(range(base, base + 50))
        first = hl.approach_actions(seeds)
        trace = hl.constant_action_traces(seeds, first)
        own = {}  # HLE8's own choice per object it holds (a start of every search)
        for o in range(len(seeds)):
            s = hl.policy_step(trace[o], thr, w0)
            if s is not None:
                est = hl.mlp_predict(d["mlp"], hl.window_features(trace[o], s - 1 - w0, w0, period, force_per_amp))[0]
                own[o] = hl.lookup_hold(table, est, d["k"], d.get("rule", "mean"))
        comps = {}
        for w in WINDOWS:
            steps = [hl.policy_step(trace[o], thr, w) for o in range(len(seeds))]
            held = [o for o in range(len(seeds)) if steps[o] is not None]

            def decoder(o, steps=steps, first=first):
                return lambda x: hl.hold_schedule(first[o], np.clip(np.asarray(x, float), -1, 1), steps[o], period)

            best = lockstep_cma([seeds[o] for o in held], [own.get(o, tuned) for o in held],
                                [decoder(o) for o in held], hl.ENV, POPSIZE, GENERATIONS, 0, SIGMA0,
                                extra=[[first[o].astype(float), tuned] for o in held])
            score = {o: b[1] for o, b in zip(held, best, strict=True)}
            rest = iter(evaluate(hl.ENV, [(constant(first[o]), seeds[o]) for o in range(len(seeds))
                                          if o not in score]))
            comps[f"own hold from the detection + 1 + {w}"] = [score[o] if o in score else next(rest)["composite"]
                                                               for o in range(len(seeds))]
        out[str(base)] = set_headroom(base, comps, pooled)
        print(base, out[str(base)], round(time.time() - t0), flush=True)
    out["pooled over the four evaluation sets"] = pooled_headroom(pooled)
    out["search"] = {"popsize": POPSIZE, "generations": GENERATIONS, "sigma0": SIGMA0,
                     "seconds": round(time.time() - t0, 1)}
    (HERE / "switch_window_bound.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    gym.logger.min_level = 40
    main()
