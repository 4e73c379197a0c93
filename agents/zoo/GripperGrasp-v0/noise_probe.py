"""The tuned constant action with white Gaussian noise of std s on every action (clipped to the box), scored on
the 20 learning-curve objects (reset seeds 2,000,000..2,000,019) by ``train.curve.HeldoutScorer``.

    NUMBA_NUM_THREADS=1 python agents/zoo/GripperGrasp-v0/noise_probe.py impedance_envs/GripperGrasp-v0
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3]))  # the checkout (train/ is not installed)

from impedance_envs.baselines.tuned import tuned_values  # noqa: E402
from train.curve import HeldoutScorer  # noqa: E402


class NoisyTuned:
    def __init__(self, action, std, seed=0):
        self.action, self.std, self.rng = action, std, np.random.default_rng(seed)

    def get_vec_normalize_env(self):
        return None

    def predict(self, obs, deterministic=True):
        noise = self.std * self.rng.standard_normal((obs.shape[0], self.action.size))
        return np.clip(self.action + noise, -1, 1).astype(np.float32), None


def main(env_id: str) -> None:
    action = np.asarray(tuned_values(env_id)["action"], np.float32)
    scorer = HeldoutScorer(env_id, None, None, 20, 2_000_000)
    for std in (0.0, 0.018, 0.05, 0.135):
        print(env_id, "noise std", std, scorer.score(NoisyTuned(action, std)))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "impedance_envs/GripperGrasp-v0")
