"""Design probe of recipe LR256 (zoo README, "The load ratio"): where adaptation matters on GripperTransport-v0,
and whether the fingers' common-mode current over the target force tells those objects apart.

Run from the checkout: ``NUMBA_NUM_THREADS=1 python agents/zoo/GripperTransport-v0/probes/load_ratio.py``
(about 2 minutes); prints the three tables of the README. Not an evaluation: objects 8,300,000+ (the earlier
oracle file) and 1,000-1,199 (training-range reset seeds) are used by no evaluation of a recipe.
"""

import json
import pathlib

import gymnasium as gym
import numpy as np

import impedance_envs  # noqa: F401  (registers the ids)
from impedance_envs.baselines.tuned import tuned_values

ID = "impedance_envs/GripperTransport-v0"
HERE = pathlib.Path(__file__).parent
BINS = [(0, 0.25), (0.25, 0.5), (0.5, 1), (1, 2), (2, 4), (4, 100)]
env = gym.make(ID)
core = env.unwrapped
kf = core.core.params.force_per_amp
tuned = np.array(tuned_values(ID)["action"], np.float32)
SOFT = tuned.copy()
SOFT[3:5] = (-0.7, -0.65)  # e, f: about the oracle's on the objects tuned loses (README, recipe PK128)


def episode(seed, theta=np.inf):
    """Tuned, with e, f latched to SOFT's once the running peak of the load-ratio estimate
    |i1 + i2| Km / F_target passes ``theta``. Returns (rho, peak |v1+v2|, peak estimate, metrics)."""
    obs, _ = env.reset(seed=seed)
    ep = core.episode
    f_t = ep["target_force"]
    rho = ep["ball"].mass * ep["acceleration"] / f_t
    act, pv, pe, done = tuned, 0.0, 0.0, False
    while not done:
        pv = max(pv, abs(obs[2] + obs[3]) * 0.5)  # velocity estimates, obs scale 0.5 m/s
        pe = max(pe, abs(obs[6] + obs[7]) * 8.0 * kf / f_t)  # armature currents, obs scale 8 A
        if pe > theta:
            act = SOFT
        obs, _, term, trunc, info = env.step(act)
        done = term or trunc
    return rho, pv, pe, info["metrics"]


def bins(rho):
    return [(lo, hi, (rho >= lo) & (rho < hi)) for lo, hi in BINS]


print("1. Objects 8,300,000+ (100): grip-force std [N] of tuned and of the per-object oracle's constant action")
orc = json.loads((HERE / "oracle_8300k.json").read_text())
rows = []
for o in orc["objects"]:
    rho, _, _, m = episode(o["seed"])
    rows.append((rho, m["grip_force_std"], o["constant"]["metrics"]["grip_force_std"]))
r = np.array(rows)
print("| m*alpha/F_target | objects | tuned | oracle constant | oracle - tuned |\n|---|---|---|---|---|")
for lo, hi, s in bins(r[:, 0]):
    diff = np.mean(r[s, 2] - r[s, 1])
    print(f"| [{lo}, {hi}) | {s.sum()} | {r[s, 1].mean():.3f} | {r[s, 2].mean():.3f} | {diff:+.3f} |")

print("\n2. Objects 1,000-1,199 under tuned: running peaks at the episode's end, min / median / max")
rows = [episode(s) for s in range(1000, 1200)]
r = np.array([x[:3] for x in rows])
print("| m*alpha/F_target | objects | peak abs(v1 + v2) [m/s] | peak abs(i1 + i2) Km / F_target |\n|---|---|---|---|")
def spread(col):
    return " / ".join(f"{v:.2f}" for v in (col.min(), np.median(col), col.max()))


for lo, hi, s in bins(r[:, 0]):
    print(f"| [{lo}, {hi}) | {s.sum()} | {spread(r[s, 1])} | {spread(r[s, 2])} |")

print("\n3. Objects 1,000-1,199: tuned with e, f latched to (-0.7, -0.65) once the estimate passes theta;"
      " paired differences against tuned, 95 % t-interval")
keys = ("grip_force_std", "grip_force_error", "centering_error")
base = np.array([[x[3][k] for k in keys] for x in rows])
print("| theta | grip_force_std [N] | grip_force_error [N] | centering_error [mm] |\n|---|---|---|---|")
print("| tuned | " + " | ".join(f"{v:.3f}" for v in base.mean(0) * [1, 1, 1e3]) + " |")
for theta in (3.0, 4.5, 7.0):
    d = np.array([[episode(s, theta)[3][k] for k in keys] for s in range(1000, 1200)]) - base
    d[:, 2] *= 1e3
    half = 1.972 * d.std(0, ddof=1) / np.sqrt(len(d))  # t(0.975, 199)
    cells = [f"{m:+.3f} [{m - h:+.3f}, {m + h:+.3f}]" for m, h in zip(d.mean(0), half, strict=True)]
    print(f"| {theta} | " + " | ".join(cells) + " |")
