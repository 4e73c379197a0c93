"""Recipe L's calibration on parts 900-919 (the seeds recipe K used): the means of the kept observations
(Xn, Ft, Fn) under the tuned constant, and its peak normal force, at frame_skip 10."""
import numpy as np, gymnasium as gym, impedance_envs
from impedance_envs.baselines import TunedFixedBaseline
obs_all, peaks = [], []
for s in range(900, 920):
    env = gym.make("impedance_envs/RccDeburr-v0", frame_skip=10)
    pol = TunedFixedBaseline(env)
    o, _ = env.reset(seed=s); d = False; os_ = [o]
    while not d:
        o, r, te, tr, info = env.step(pol.predict(o)[0]); d = te or tr; os_.append(o)
    obs_all.append(np.array(os_)); peaks.append(info["metrics"]["peak_normal_force"])
O = np.concatenate(obs_all)
print("offsets (Xn, Ft, Fn):", np.round(O[:, [1, 4, 5]].mean(0), 3))
print("tuned peak_normal_force: mean %.4f std %.4f min %.4f max %.4f" % (np.mean(peaks), np.std(peaks, ddof=1), min(peaks), max(peaks)))
