"""Gymnasium environments of Brown's gripper (issue 3): GripperGrasp-v0, GripperTransport-v0,
GripperPosition-v0, their batched VectorEnvs and an SB3 VecEnv adapter (:class:`GripperSB3VecEnv`)."""

from impedance_envs.gripper.envs.base import (DEFAULT_PERIOD, DEFAULT_PHYSICS_STEP, GripperEnv, GripperVectorEnv,
                                              steps_per_period)
from impedance_envs.gripper.envs.grasp import GripperGraspEnv, GripperGraspVectorEnv
from impedance_envs.gripper.envs.position import GripperPositionEnv, GripperPositionVectorEnv
from impedance_envs.gripper.envs.sb3 import GripperSB3VecEnv, make_sb3_vec_env
from impedance_envs.gripper.envs.transport import GripperTransportEnv, GripperTransportVectorEnv

__all__ = [
    "DEFAULT_PERIOD", "DEFAULT_PHYSICS_STEP", "GripperEnv", "GripperVectorEnv", "GripperGraspEnv",
    "GripperGraspVectorEnv", "GripperPositionEnv", "GripperPositionVectorEnv", "GripperSB3VecEnv",
    "GripperTransportEnv", "GripperTransportVectorEnv", "make_sb3_vec_env", "steps_per_period",
]
