"""Probe: GripperPosition-v0 played with the tuned action until both measured finger positions have stayed within
0.1 mm of their targets for 3 steps (the noisy measurement, as the agent sees it), then tuned + delta.

    PYTHONPATH=. python agents/zoo/GripperPosition-v0/probes/settle_latch.py 8100000 100   # from the checkout

prints, per hand-chosen delta, the means on those reset seeds and the paired differences against tuned (95 %).
The search over delta is settle_latch_cma.py beside it (its output: settle_latch_cma.txt).
"""
import json
import sys

import gymnasium as gym
import numpy as np

import impedance_envs  # noqa: F401
from eval.compare import composite_score

ENV = "impedance_envs/GripperPosition-v0"
TUNED = np.array(json.load(open("impedance_envs/baselines/tuned/GripperPosition-v0.json"))["action"])
SCALE = 0.03175  # the observation's position scale [m]


def run(delta, seeds, thr=1e-4, hold=3):
    """Metrics (with the composite) of each seed's episode under the latched schedule."""
    env = gym.make(ENV)
    out = []
    for s in seeds:
        o, _ = env.reset(seed=s)
        latched, count = False, 0
        while True:
            a = TUNED + (delta if latched else 0.0)
            o, _, terminated, truncated, info = env.step(np.clip(a, -1, 1).astype(np.float32))
            err = max(abs(o[0] - o[18]), abs(o[1] - o[19])) * SCALE
            count = count + 1 if err < thr else 0
            latched = latched or count >= hold
            if terminated or truncated:
                break
        m = dict(info["metrics"])
        m["composite"] = composite_score(ENV, m)
        out.append(m)
    return out


def ci(d):
    """Mean and Student-t 95 % interval (n ~ 100) as text."""
    d = np.asarray(d, float)
    h = 1.984 * d.std(ddof=1) / np.sqrt(len(d))
    return f"{d.mean():+.4g} [{d.mean() - h:+.4g}, {d.mean() + h:+.4g}]"


if __name__ == "__main__":
    seeds = list(range(int(sys.argv[1]), int(sys.argv[1]) + int(sys.argv[2])))
    med2 = np.array([0.77, -0.313, -0.46, -0.002, -0.112])  # the two-phase oracle's median hold action, 7,600,000+
    cands = {"tuned": np.zeros(5), "a2med": med2 - TUNED, "a-0.3": np.array([-0.3, 0, 0, 0, 0]),
             "c-0.2": np.array([0, 0, -0.2, 0, 0]), "b+0.2": np.array([0, 0.2, 0, 0, 0]),
             "b-0.2": np.array([0, -0.2, 0, 0, 0]), "f+0.2": np.array([0, 0, 0, 0, 0.2])}
    res = {k: run(d, seeds) for k, d in cands.items()}
    t = res["tuned"]
    for k, r in res.items():
        print(k, {m: round(float(np.mean([x[m] for x in r])), 5)
                  for m in ("composite", "chatter", "settle_time", "final_position_error")})
        if k != "tuned":
            print("    ", {m: ci([a[m] - b[m] for a, b in zip(r, t, strict=True)])
                           for m in ("chatter", "final_position_error", "composite")})
