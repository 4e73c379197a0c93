"""Planted faults for the gripper core: each makes the core compute with one constant 2 % off.

A mutant wraps the core's parameter packing (``impedance_envs.gripper.dynamics.pack_params``, which every
``simulate`` call goes through) so that the packed vector is built from a ``GripperParams``/``Ball`` with one
field times 1.02, or scales one feedback gain where ``simulate`` turns ``Gains`` into the kernel's array
(``Gains.to_array``). The test code keeps the true values, so a test that can see the change fails. This is
what a wrong constant, a units slip or a dropped term of that size inside the core would look like, without
editing the package sources (which would recompile every numba kernel per mutant).
"""

from __future__ import annotations

import contextlib
import dataclasses

from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.params import Gains

FACTOR = 1.02

#: GripperParams fields (masses, stiffnesses, dampings, motor and driver constants)
PARAM_FIELDS = ("finger_mass", "armature_inertia", "gear_stiffness", "gear_damping", "finger_damping",
                "armature_damping", "pinion_radius", "backlash", "armature_resistance", "armature_inductance",
                "emf_constant", "torque_constant", "differentiator_tau", "driver_tau", "voltage_limit",
                "current_limit")
#: Ball fields
BALL_FIELDS = ("mass", "stiffness", "damping", "radius")
#: feedback gains (Gains fields)
GAIN_FIELDS = ("a", "b", "c", "d", "e", "f")

MUTANTS = ([f"params.{n}" for n in PARAM_FIELDS] + [f"ball.{n}" for n in BALL_FIELDS]
           + [f"gains.{n}" for n in GAIN_FIELDS])


@contextlib.contextmanager
def planted(mutant: str, factor: float = FACTOR):
    """Within the block, the core computes with ``mutant`` (e.g. "params.finger_mass") times ``factor``."""
    kind, name = mutant.split(".")
    orig_pack = dyn.pack_params
    orig_to_array = Gains.to_array
    if kind == "params":
        def pack(params, ball):
            return orig_pack(dataclasses.replace(params, **{name: getattr(params, name) * factor}), ball)
        dyn.pack_params = pack
    elif kind == "ball":
        def pack(params, ball):
            if ball is not None:
                ball = dataclasses.replace(ball, **{name: getattr(ball, name) * factor})
            return orig_pack(params, ball)
        dyn.pack_params = pack
    elif kind == "gains":
        idx = GAIN_FIELDS.index(name)

        def to_array(self):
            g = orig_to_array(self)
            g[idx] *= factor
            return g
        Gains.to_array = to_array
    else:
        raise ValueError(f"unknown mutant {mutant!r}")
    try:
        yield
    finally:
        dyn.pack_params = orig_pack
        Gains.to_array = orig_to_array
