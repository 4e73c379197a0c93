"""The paper's analog controllers as policies for the gripper environments (SB3 ``predict`` interface).

``stable_baselines3.common.evaluation.evaluate_policy(AnalogBaseline(env), env)`` scores them with the same
code as a trained agent (single env, gymnasium VectorEnv or SB3 VecEnv).
"""

from __future__ import annotations

import numpy as np

from impedance_envs.gripper.control import naive_gains
from impedance_envs.gripper.envs.base import GripperEnv, GripperVectorEnv
from impedance_envs.gripper.envs.position import PositionTask
from impedance_envs.gripper.envs.sb3 import GripperSB3VecEnv
from impedance_envs.gripper.envs.transport import TransportTask
from impedance_envs.gripper.layout import SLOT
from impedance_envs.gripper.params import FULLY_OPEN


def _core(env):
    """The :class:`~impedance_envs.gripper.envs.base.GripperCore` behind any wrapper of a gripper env."""
    if isinstance(env, GripperSB3VecEnv):
        env = env.venv
    base = getattr(env, "unwrapped", env)
    if not isinstance(base, (GripperEnv, GripperVectorEnv)):
        raise ValueError(f"expected a gripper env (impedance_envs/Gripper*), got {type(base).__name__}")
    return base.core


class _Policy:
    def __init__(self, env):
        self.env = env
        self.core = _core(env)

    def _shape(self, observation, action: np.ndarray):
        obs = np.asarray(observation)
        batched = obs.ndim == 2
        if not batched:
            return action[0], None
        if action.shape[0] != obs.shape[0]:
            action = np.broadcast_to(action[:1], (obs.shape[0], action.shape[1]))
        return np.array(action, dtype=np.float32), None


class AnalogBaseline(_Policy):
    """Brown's best analog configuration (Secs. IV-V) as a policy.

    GripperGrasp-v0: critical damping by (29) at c = 500 A/m, acceleration feedback a = -0.11 A s^2/m (scaled
    to the effective mass for other parameters), 50 ms exponential closing, the high velocity gain only for the
    first 50 ms (and while moving), then close-to-force
    (:class:`~impedance_envs.gripper.control.CloseToForce`). GripperTransport-v0: the same in its holding
    phase plus common-mode feedback (Fig. 9). GripperPosition-v0: "move finger" (step, c = 2000 A/m, b by
    (29) for 50 ms, then b/4). The env itself runs that schedule; in residual mode (the default) this policy
    is the zero action, in absolute mode it encodes the schedule's gains and commands for the next period
    (``env.baseline_action()``; needs the env, so give it the env it acts on).
    """

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if self.core.action_mode == "residual":
            action = np.zeros((1, self.core.n_act), dtype=np.float32)
        else:
            action = self.core.baseline_action()
        return self._shape(observation, action)


class NaiveBaseline(_Policy):
    """Fig. 5a: step input, position and critically damped velocity feedback only (c = 500 A/m,
    b = 14.95 A s/m, a = d = e = f = 0), the same gains throughout.

    It sets the commands, so the env must be built with ``action_mode="absolute", control_reference=True``
    (ValueError otherwise): Grasp steps the commands to the closed position (0, 0); Position steps them to
    the targets of the observation (``position.OBS.TARGET1``, ``TARGET2``), with c = 2000 A/m and b by (29)
    throughout; Transport keeps the commands of the observation (``OBS.U1``, ``OBS.U2``), i.e. the held
    equilibrium.
    """

    def __init__(self, env, position_gain: float | None = None):
        super().__init__(env)
        core = self.core
        if core.action_mode != "absolute" or "u1" not in core.action_names:
            raise ValueError("NaiveBaseline sets gains and commands directly: build the env with "
                             "action_mode='absolute', control_reference=True")
        self.task = core.task
        if position_gain is None:
            position_gain = 2000.0 if isinstance(self.task, PositionTask) else 500.0
        self.gains = naive_gains(position_gain, core.params)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.atleast_2d(np.asarray(observation, dtype=np.float64))
        values = np.zeros((obs.shape[0], len(SLOT)))
        values[:, SLOT.A:] = self.gains.to_array()
        o = self.task.OBS
        if isinstance(self.task, PositionTask):
            values[:, [SLOT.U1, SLOT.U2]] = obs[:, [o.TARGET1, o.TARGET2]] * FULLY_OPEN
        elif isinstance(self.task, TransportTask):
            values[:, [SLOT.U1, SLOT.U2]] = obs[:, [o.U1, o.U2]] * FULLY_OPEN
        action = self.core.encode(values)
        return self._shape(observation, action)
