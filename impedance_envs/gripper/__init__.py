"""Brown (1985) controlled-impedance gripper: parameters, state equation, simulator, analog controller."""

from impedance_envs.gripper.params import (
    FULLY_OPEN,
    TRAVEL,
    Ball,
    Gains,
    GripperParams,
    critical_damping_constants,
    critical_velocity_gain,
)
from impedance_envs.gripper.sim import SimulationDiverged, Trajectory, simulate

__all__ = [
    "FULLY_OPEN", "TRAVEL", "Ball", "Gains", "GripperParams", "SimulationDiverged", "Trajectory",
    "critical_damping_constants", "critical_velocity_gain", "simulate",
]
