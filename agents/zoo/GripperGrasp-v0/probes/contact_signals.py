"""Probe: can the policy see the touch-down in the first observation after it?

    PYTHONPATH=. NUMBA_NUM_THREADS=2 python agents/zoo/GripperGrasp-v0/probes/contact_signals.py   # ~20 s
    (after hold_lookup.py, whose hold_oracle_train512.json it reads)

The hold-lookup probes take the touch-down's agent step from the env's ``first_impact_time`` (privileged). On the
512 training objects with the shipped agent's approach, this prints the percentiles of three observed signals in
the 5 observations before the contact and in the first one after it (observation scales of the env docstring):
the closing speed (velocity estimates, entries 3 - 2), the acceleration estimates' difference (5 - 4) and the
measured currents (|6| + |7|), and, second, the approach's own largest magnitude of each (from step 20 to the
contact) against the magnitude 1-5 steps after the contact. Where the ranges overlap, a detector of the
touch-down from these signals needs more steps.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from eval.tune import env_timing, evaluate  # noqa: E402
from hold_lookup_obs import contact_step, observations  # noqa: E402
from hold_oracle import ENV, constant  # noqa: E402

SIGNALS = {"closing speed (v2 - v1)": lambda ob: ob[:, 3] - ob[:, 2],
           "acceleration estimates (a2 - a1)": lambda ob: ob[:, 5] - ob[:, 4],
           "currents (|I1| + |I2|)": lambda ob: np.abs(ob[:, 6]) + np.abs(ob[:, 7])}


def main() -> None:
    period, _ = env_timing(ENV)
    train = json.loads((HERE / "hold_oracle_train512.json").read_text())["objects"]
    seeds = [o["seed"] for o in train]
    first = np.array([o["schedule"].get("action1", o["schedule"].get("action")) for o in train], np.float32)
    rows = evaluate(ENV, [(constant(a), s) for a, s in zip(first, seeds, strict=True)])
    c, obs = contact_step(rows, period), observations(seeds, first)
    ok = [o for o in range(len(seeds)) if c[o] is not None]
    print("contact step, percentiles 0/5/50/95/100:", np.percentile([c[o] for o in ok], [0, 5, 50, 95, 100]))
    print("| signal (observation units) | 5 observations before the contact: p1 / p50 / p99 | first after it |")
    print("|---|---|---|")
    for name, fn in SIGNALS.items():
        pre = np.concatenate([fn(obs[o])[max(c[o] - 4, 0):c[o] + 1] for o in ok])
        post = np.array([fn(obs[o])[c[o] + 1] for o in ok])
        fmt = " / ".join
        print(f"| {name} | {fmt(f'{v:.3f}' for v in np.percentile(pre, [1, 50, 99]))} | "
              f"{fmt(f'{v:.3f}' for v in np.percentile(post, [1, 50, 99]))} |")
    print("\nThe approach's own largest value (from step 20 to the contact step) against the value d steps after it")
    print("| signal (magnitude) | approach max: p50 / p99 / max | d = 1 | 2 | 3 | 5 (each p1 / p10 / p50) |")
    print("|---|---|---|---|---|---|")
    for name, fn in SIGNALS.items():
        pre = np.array([np.abs(fn(obs[o]))[20:c[o] + 1].max() for o in ok])
        cells = [" / ".join(f"{v:.3f}" for v in np.percentile([abs(fn(obs[o])[c[o] + d]) for o in ok], [1, 10, 50]))
                 for d in (1, 2, 3, 5)]
        print(f"| {name} | {' / '.join(f'{v:.3f}' for v in (np.median(pre), np.percentile(pre, 99), pre.max()))} | "
              + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
