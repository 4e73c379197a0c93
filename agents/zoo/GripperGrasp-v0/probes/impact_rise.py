"""Probe (zoo README, "How fast the first impact is"): can a policy at the 1 ms agent period react to the first
impact of GripperGrasp-v0, and how much of the tuned constant's gap to the oracle is decided by it?

1. The tuned constant on the 200 objects of recipe FT128's evaluation (reset seeds 7,400,000+): per stiffness
   bin, the agent step in which the ball contact first shows (the privileged contact force at a step's end) and
   the agent step in which the first-impact peak was reached (the last step in which the env's running
   first-impact peak, ``TASK[:, T.FI_PEAK]``, rose; the first contact lasts until that finger separates, so a
   grasp that never bounces keeps raising it while the fingers squeeze). Where the peak lies inside the step in
   which contact began, no observation of the contact reaches the policy before the first impact is over; where
   it comes later, the gains after the touch-down still decide it.

   (Corrected 2026-12-25: the first version of this probe took the env's ``first_impact_time`` for the peak's
   time; that metric is the time the first contact *began*, so its "peak inside the contact step: 100 %" was
   true by construction and said nothing about the peak.)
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
from impedance_envs.gripper.layout import T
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
    first_touch, peak_step, peak, step, done = None, None, 0.0, 0, False
    while not done:
        _, _, terminated, truncated, info = env.step(tuned)
        step += 1
        done = terminated or truncated
        if first_touch is None and max(info["privileged"]["contact_force"]) > 0:
            first_touch = step  # contact began during this step (it shows at its end)
        fi = env.unwrapped.core.TASK[0, T.FI_PEAK]
        if fi > peak:
            peak, peak_step = fi, step  # the first-impact peak rose during this step
    m = info["metrics"]
    rows.append((k, first_touch, peak_step, m["first_impact_error"]))
r = np.array(rows, dtype=float)
later = (r[:, 2] - r[:, 1]) * period  # the peak's step after the contact step [s]
inside = r[:, 2] == r[:, 1]  # the peak inside the step in which contact began: over before the policy sees it
print(f"1. Tuned on {len(SEEDS)} objects {SEEDS[0]:,}+ (agent period {period * 1e3:g} ms)")
print("| stiffness [N/m] | objects | peak inside the contact step | peak's step after it [ms], median (max) "
      "| first_impact_error | of it, objects with the peak later |\n|---|---|---|---|---|---|")
for lo, hi in BINS + [(0.0, np.inf)]:
    s = (r[:, 0] >= lo) & (r[:, 0] < hi * (1 + 1e-12))
    name = "all" if hi == np.inf else f"[{lo:.0e}, {hi:.0e}]"
    print(f"| {name} | {s.sum()} | {inside[s].mean():.0%} | {1e3 * np.median(later[s]):.0f} "
          f"({1e3 * later[s].max():.0f}) | {r[s, 3].mean():.3f} | {r[s & ~inside, 3].sum() / s.sum():.3f} |")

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
