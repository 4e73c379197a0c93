"""Probe: the robust lookup's k and rule chosen on the training objects, each left out in turn.

    PYTHONPATH=. python agents/zoo/GripperGrasp-v0/probes/robust_lookup_loo.py   # seconds
    (after robust_lookup.py and robust_lookup.py --train hold_oracle_train2048_policystep.json: their cost tables)

For each training object the policy holds (1866 of 2045), its k nearest OTHER training objects (true keys; the
cost table's rows, nearest first) vote by ``agents.hold_lookup.robust_choice`` (rule robust, or wide), and its
cost with the chosen action is read from its own row of the cost table (the object left out of the vote, not of
the table: the chosen action is another object's). Objects whose row lacks the chosen action are counted, not
scored. Mean composite per table, rule and k, lower is better; writes ``robust_lookup_loo.json`` beside this file.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from agents import hold_lookup as hl

HERE = Path(__file__).resolve().parent
TABLES = {"hold oracle (HL2048's)": "robust_lookup_costs.npz",
          "at the policy's switch": "robust_lookup_costs_policystep.npz"}
KS = (3, 5, 8, 12, 16)


def leave_one_out(nbr: np.ndarray, cost: np.ndarray, k: int, wide: bool) -> dict:
    vals, missing = [], 0
    for i in np.flatnonzero(np.isfinite(cost[:, 0])):
        j = hl.robust_choice(nbr[i, 1:k + 1], nbr, cost, wide=wide)
        r = np.flatnonzero(nbr[i] == j)
        if r.size and np.isfinite(cost[i, r[0]]):
            vals.append(cost[i, r[0]])
        else:
            missing += 1
    return {"composite": round(float(np.mean(vals)), 4), "scored": len(vals), "missing": missing}


def main() -> None:
    out = {}
    for name, f in TABLES.items():
        z = np.load(HERE / f)
        nbr, cost = z["nbr"], z["cost"]
        own = float(np.nanmean(cost[:, 0]))
        out[name] = {"own_hold": round(own, 4)}
        for rule in ("robust", "wide"):
            out[name][rule] = {str(k): leave_one_out(nbr, cost, k, rule == "wide") for k in KS}
    (HERE / "robust_lookup_loo.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
