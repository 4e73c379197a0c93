"""Recipe L's calibration on parts 900-919 (the seeds recipe K used): the means of the kept observations
(Xn, Ft, Fn) under the tuned constant, and its peak normal force, at frame_skip 10.

    PYTHONPATH=. python agents/zoo/RccDeburr-v0/probes/recipe_l_calibration.py
"""

import gymnasium as gym
import numpy as np

import impedance_envs  # noqa: F401  (registers the ids)
from impedance_envs.baselines import TunedFixedBaseline

obs_all, peaks = [], []
for s in range(900, 920):
    env = gym.make("impedance_envs/RccDeburr-v0", frame_skip=10)
    pol = TunedFixedBaseline(env)
    o, _ = env.reset(seed=s)
    done, seen = False, [o]
    while not done:
        o, _, term, trunc, info = env.step(pol.predict(o)[0])
        done = term or trunc
        seen.append(o)
    obs_all.append(np.array(seen))
    peaks.append(info["metrics"]["peak_normal_force"])
kept = np.concatenate(obs_all)[:, [1, 4, 5]]
print("offsets (Xn, Ft, Fn):", np.round(kept.mean(0), 3))
print(f"tuned peak_normal_force: mean {np.mean(peaks):.4f} std {np.std(peaks, ddof=1):.4f} "
      f"min {min(peaks):.4f} max {max(peaks):.4f}")
