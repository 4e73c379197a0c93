"""Gymnasium environments of Brown's (1985) gripper: GripperGrasp-v0, GripperTransport-v0,
GripperPosition-v0, their batched VectorEnvs and an SB3 VecEnv adapter (:class:`GripperSB3VecEnv`)."""

import os

# The batched envs thread over envs with numba's OpenMP layer. GNU OpenMP's default active spin-waiting turns
# into a 10-30x slowdown as soon as the cores are oversubscribed (e.g. two training runs on two cores:
# measured 11 ms instead of 0.44 ms per 64-env step); passive waiting costs little when the cores are free.
# Read by libgomp when numba first starts its thread pool; set OMP_WAIT_POLICY yourself to override.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from impedance_envs.gripper.dynamics import steps_per_period
from impedance_envs.gripper.envs.base import DEFAULT_PERIOD, DEFAULT_PHYSICS_STEP, GripperEnv, GripperVectorEnv
from impedance_envs.gripper.envs.grasp import GripperGraspEnv, GripperGraspVectorEnv
from impedance_envs.gripper.envs.position import GripperPositionEnv, GripperPositionVectorEnv
from impedance_envs.gripper.envs.sb3 import GripperSB3VecEnv, make_sb3_vec_env
from impedance_envs.gripper.envs.transport import GripperTransportEnv, GripperTransportVectorEnv

__all__ = [
    "DEFAULT_PERIOD", "DEFAULT_PHYSICS_STEP", "GripperEnv", "GripperVectorEnv", "GripperGraspEnv",
    "GripperGraspVectorEnv", "GripperPositionEnv", "GripperPositionVectorEnv", "GripperSB3VecEnv",
    "GripperTransportEnv", "GripperTransportVectorEnv", "make_sb3_vec_env", "steps_per_period",
]
