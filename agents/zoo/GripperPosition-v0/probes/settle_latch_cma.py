"""Probe: CMA-ES (popsize 8, sigma 0.1, 12 generations, the best kept) over the delta of settle_latch.py on 64 fixed
training objects (reset seeds 0..63, their own noise), judged on 100 validation objects 8,100,000+ against tuned.

    PYTHONPATH=. python agents/zoo/GripperPosition-v0/probes/settle_latch_cma.py   # ~6.5 min; settle_latch_cma.txt
"""
import sys
from pathlib import Path

import cma
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from settle_latch import ci, run  # noqa: E402

train = list(range(0, 64))
val = list(range(8100000, 8100100))


def f(d):
    return float(np.mean([m["composite"] for m in run(np.asarray(d), train)]))


t0 = f(np.zeros(5))
print("tuned train", t0, flush=True)
es = cma.CMAEvolutionStrategy(np.zeros(5), 0.1, {"popsize": 8, "seed": 1, "bounds": [-1, 1]})
best = (t0, np.zeros(5))
for g in range(12):
    X = es.ask()
    F = [f(x) for x in X]
    es.tell(X, F)
    i = int(np.argmin(F))
    if F[i] < best[0]:
        best = (F[i], np.asarray(X[i]))
    print(g, round(min(F), 4), round(float(np.mean(F)), 4), "best", round(best[0], 4), np.round(best[1], 3), flush=True)
rv, rt = run(best[1], val), run(np.zeros(5), val)
print("val tuned", np.mean([m["composite"] for m in rt]), "latch", np.mean([m["composite"] for m in rv]))
for m in ("chatter", "settle_time", "final_position_error", "composite"):
    print(m, ci([a[m] - b[m] for a, b in zip(rv, rt, strict=True)]))
