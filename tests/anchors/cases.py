"""The anchor cases: one short run per regime of Brown's (1985) gripper model, shared by the anchor tests,
the script that regenerates their frozen numbers (make_reference.py) and the mutation runner.

Each case is a step command from fully open (Sec. IV set-up). Durations are kept short: long enough for the
regime to show (first impacts, rebounds, the slew of the drive current), short enough for the independent
solver to run in about a second.
"""

from __future__ import annotations

import dataclasses
import functools

from anchors.brown_appendix_b import simulate_independent

from impedance_envs.gripper import Ball, Gains, GripperParams, simulate

DEVICES = ("listing", "first_order")

#: Sec. IV, Fig. 5: 2-cm ball of 0.5 kg, 1e4 N/m, 1 N s/m, 1 cm off centre toward the right finger
FIG5_BALL = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.01)
#: Sec. IV: c = 500 A/m with the critical velocity gain 14.95 A s/m
FIG5_GAINS = Gains(b=14.95, c=500.0)


@dataclasses.dataclass(frozen=True)
class Case:
    name: str
    duration: float
    gains: Gains
    ball: Ball | None
    params: GripperParams = GripperParams()
    reference: tuple = (0.0, 0.0)
    what: str = ""


CASES = {c.name: c for c in [
    Case("fig5_a0", 0.06, FIG5_GAINS, FIG5_BALL, what="Fig. 5a: damped closure, first impacts and rebounds"),
    Case("fig5_a-0.11", 0.06, FIG5_GAINS.replace(a=-0.11), FIG5_BALL,
         what="Fig. 5b: positive acceleration feedback, the effective mass down to a few percent"),
    Case("stiff_ball", 0.04, FIG5_GAINS, dataclasses.replace(FIG5_BALL, stiffness=1e6),
         what="Fig. 6a end point: 1e6 N/m ball, contact resonance near 1400 rad/s"),
    Case("damped_ball", 0.04, FIG5_GAINS, dataclasses.replace(FIG5_BALL, damping=1e3),
         what="Fig. 6b end point: 1e3 N s/m ball, the contact force jumps at touch-down"),
    Case("common_mode", 0.06, Gains(b=14.95, c=500.0, d=0.01, e=4.0, f=150.0),
         dataclasses.replace(FIG5_BALL, position=0.008),
         what="common-mode feedback d, e, f on x1 + x2 with the ball off centre"),
    Case("backlash", 0.05, FIG5_GAINS, FIG5_BALL, GripperParams(backlash=1e-3),
         what="Fig. 4: 1 mm backlash, the finger rattles in the band while it approaches"),
    Case("slew", 0.03, Gains(c=4000.0), None,
         what="Fig. 4a: full-travel step with stiff position feedback, voltage-limited current slew"),
]}


def core_params(params: GripperParams, device: str) -> GripperParams:
    """``params`` with the armature-current device selected by name (``GripperParams.current_model``)."""
    return params.replace(current_model=device)


def run_core(case: Case, device: str, **kw):
    return simulate(case.duration, case.gains, case.ball, case.reference, core_params(case.params, device), **kw)


@functools.cache
def run_independent(name: str, device: str, rtol: float = 1e-9):
    """The independent model on a case (cached: it does not depend on the core)."""
    c = CASES[name]
    return simulate_independent(c.duration, c.gains, c.ball, c.reference, c.params, device, rtol=rtol,
                                atol_scale=rtol)
