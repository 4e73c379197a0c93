"""Probe (zoo README, "How fast the first impact is"): can a policy at the 1 ms agent period react to the first
impact of GripperGrasp-v0, and how much of the tuned constant's gap to the oracle is decided by it?

1. The tuned constant on the 200 objects of recipe FT128's evaluation (reset seeds 7,400,000+): per stiffness
   bin, the agent step in which the ball contact first shows (the privileged contact force at a step's end) and
   the time of the first-impact peak (the env's ``first_impact_time``). Where the peak lies inside the step in
   which contact began, no observation of the contact reaches the policy before the first impact is over.
2. The composite by term (``impedance_envs.registry.composite_terms``) of analog, tuned and the oracle on the
   same objects, read from ``report_cmaes_ft128/results.json`` (eval.compare's rows; the oracle searched there).

Run from the checkout: ``NUMBA_NUM_THREADS=1 python agents/zoo/GripperGrasp-v0/probes/impact_rise.py`` (about a
minute); prints the README's two tables.
"""

import json
import pathlib

import gymnasium as gym
import numpy as np

import impedance_envs  # noqa: F401  (registers the ids)
from impedance_envs.baselines.tuned import tuned_values
from impedance_envs.registry import composite_terms

ID = "impedance_envs/GripperGrasp-v0"
HERE = pathlib.Path(__file__).parent
SEEDS = range(7_400_000, 7_400_200)
BINS = [(1e2, 1e3), (1e3, 1e4), (1e4, 1e5), (1e5, 1e6)]

env = gym.make(ID)
period = env.unwrapped.core.period
tuned = np.array(tuned_values(ID)["action"], np.float32)
rows = []
for seed in SEEDS:
    _, info = env.reset(seed=seed)
    k = info["privileged"]["ball"]["stiffness"]
    first_touch, step, done = None, 0, False
    while not done:
        _, _, terminated, truncated, info = env.step(tuned)
        step += 1
        done = terminated or truncated
        if first_touch is None and max(info["privileged"]["contact_force"]) > 0:
            first_touch = step  # contact began during this step (it shows at its end)
    m = info["metrics"]
    rows.append((k, first_touch * period, m["first_impact_time"], m["first_impact_error"]))
r = np.array(rows)
after = r[:, 2] - (r[:, 1] - period)  # the peak's time after the start of the step in which contact began
inside = r[:, 2] <= r[:, 1] + 1e-12  # the peak before that step's end, where the policy first sees the contact
print(f"1. Tuned on {len(SEEDS)} objects {SEEDS[0]:,}+ (agent period {period * 1e3:g} ms)")
print("| stiffness [N/m] | objects | peak after the start of the contact step [ms], median (max) "
      "| peak inside that step | first_impact_error |\n|---|---|---|---|---|")
for lo, hi in BINS:
    s = (r[:, 0] >= lo) & (r[:, 0] < hi * (1 + 1e-12))
    print(f"| [{lo:.0e}, {hi:.0e}] | {s.sum()} | {1e3 * np.median(after[s]):.2f} ({1e3 * after[s].max():.2f}) "
          f"| {inside[s].mean():.0%} | {r[s, 3].mean():.3f} |")
print(f"| all | {len(r)} | {1e3 * np.median(after):.2f} ({1e3 * after.max():.2f}) | {inside.mean():.0%} "
      f"| {r[:, 3].mean():.3f} |")

print("\n2. The composite by term on the same objects (report_cmaes_ft128/results.json), means")
res = json.loads((HERE.parent / "report_cmaes_ft128" / "results.json").read_text())
labels = ("analog", "tuned", "oracle_constant", "oracle")
terms = {label: [composite_terms(ID, row["metrics"]) for row in res["policies"][label]["rows"]] for label in labels}
names = list(terms["tuned"][0])
print("| term | " + " | ".join(labels) + " | tuned - oracle |\n|---|" + "---|" * (len(labels) + 1))
for name in names + ["composite"]:
    mean = {label: np.mean([sum(t.values()) if name == "composite" else t[name] for t in terms[label]])
            for label in labels}
    print(f"| {name} | " + " | ".join(f"{mean[label]:.3f}" for label in labels)
          + f" | {mean['tuned'] - mean['oracle']:+.3f} |")
