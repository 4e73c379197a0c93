"""Probe (zoo README, after recipe LSRFH256): which gains the hand latch should switch. The oracle's constant gains on
the objects where the latch fires (10 of the first 50 of 10,200,000+) keep e near tuned's (0.82-0.98 on 8 of them)
and lower f; the hand latch lowers both, and its centering was worse than tuned's on 10,200,000+. Here tuned with
the latch of ``load_ratio.py`` at theta 5.5 (the middle of LSR256's feature ramp, 5 to 6), switching (e, f) to
(-0.70, -0.65) or f alone to -0.65 (e kept at tuned's), on the training-range objects 1,000-1,199 of that probe;
paired differences against tuned, 95 % t-interval.

Run from the checkout: ``NUMBA_NUM_THREADS=1 python agents/zoo/GripperTransport-v0/probes/latch_variants.py``
(about a minute and a half).
"""

import numpy as np
import gymnasium as gym

import impedance_envs  # noqa: F401  (registers the ids)
from impedance_envs.baselines.tuned import tuned_values

ID = "impedance_envs/GripperTransport-v0"
KEYS = ("grip_force_std", "grip_force_error", "centering_error")
SEEDS = range(1000, 1200)
env = gym.make(ID)
core = env.unwrapped
kf = core.core.params.force_per_amp
tuned = np.array(tuned_values(ID)["action"], np.float32)


def episode(seed, soft, theta=5.5):
    """Tuned, switched to ``soft`` once the running peak of |i1 + i2| Km / F_target passes ``theta``."""
    obs, _ = env.reset(seed=seed)
    f_t, act, peak, done = core.episode["target_force"], tuned, 0.0, False
    while not done:
        peak = max(peak, abs(obs[6] + obs[7]) * 8.0 * kf / f_t)  # armature currents, obs scale 8 A
        if peak > theta:
            act = soft
        obs, _, terminated, truncated, info = env.step(act)
        done = terminated or truncated
    return [info["metrics"][k] for k in KEYS]


base = np.array([episode(s, tuned) for s in SEEDS])
print("| switched to | grip_force_std [N] | grip_force_error [N] | centering_error [mm] |\n|---|---|---|---|")
for name, changes in (("e, f = -0.70, -0.65", {3: -0.70, 4: -0.65}), ("f = -0.65 (e tuned's)", {4: -0.65})):
    soft = tuned.copy()
    for i, v in changes.items():
        soft[i] = v
    d = np.array([episode(s, soft) for s in SEEDS]) - base
    d[:, 2] *= 1e3
    half = 1.972 * d.std(0, ddof=1) / np.sqrt(len(d))  # t(0.975, 199)
    print(f"| {name} | " + " | ".join(f"{m:+.3f} [{m - h:+.3f}, {m + h:+.3f}]" for m, h in zip(d.mean(0), half,
                                                                                              strict=True)) + " |")
