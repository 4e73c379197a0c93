"""The linearisation utility against a simulated ring-down and the stability margin of Brown's a = -0.11."""

import math

import numpy as np
import pytest

from impedance_envs.gripper import Ball, Gains, GripperParams, simulate
from impedance_envs.gripper.linearize import critical_acceleration_gain, linearize, ring_down

FIG5_BALL = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.01)
G5 = Gains(b=14.95, c=500.0)


def test_critical_acceleration_gain_at_the_fig5b_grip():
    """Fig. 5b's static grip (RC 10 us as the figures): a = -0.11 sits just inside stability. Measured -0.11012
    (listing device), -0.10986 (first-order loop, 10 us), -0.10730 (RC 100 us)."""
    a = critical_acceleration_gain(GripperParams(), G5, FIG5_BALL)
    assert a == pytest.approx(-0.110, rel=0.01)
    assert a < -0.11  # stable at the paper's gain
    assert critical_acceleration_gain(GripperParams(differentiator_tau=1e-4), G5, FIG5_BALL) > -0.11


def test_linearisation_matches_the_simulated_ring_down():
    """The a = -0.11 grip rings at ~158 Hz with a ~0.27 s time constant; the simulation's decaying current
    (0.5-1.5 s, linear regime) agrees with the least-damped eigenvalue: measured 0.004 % on the frequency and
    0.7 % on the time constant."""
    lin = linearize(GripperParams(), G5.replace(a=-0.11), FIG5_BALL)
    lam = lin.least_damped
    assert lin.grip_force == pytest.approx(21.59, abs=0.02)
    tr = simulate(1.5, G5.replace(a=-0.11), FIG5_BALL, (0.0, 0.0), GripperParams(), sample_interval=1e-5)
    m = tr.time > 0.5
    wd, tau = ring_down(tr.time[m], tr.motor_current[m, 0])
    assert wd == pytest.approx(lam.imag, rel=0.01)
    assert tau == pytest.approx(-1.0 / lam.real, rel=0.03)
    # the listing's device has no current pole: the stiffest eigenvalue is the RC differentiators' (1/RC)
    assert abs(lin.stiffest) == pytest.approx(1.1e5, rel=0.05)
    assert lin.jacobian.shape == (18, 18)


def test_stiff_ball_is_unstable_and_soft_ball_stable_at_env_differentiators():
    p = GripperParams(differentiator_tau=1e-4)
    stiff = Ball(radius=0.01, mass=0.5, stiffness=1e5, damping=1.0, position=0.0)
    soft = Ball(radius=0.01, mass=0.5, stiffness=3162.0, damping=1.0, position=0.0)
    assert critical_acceleration_gain(p, G5, stiff, (-0.0095, 0.0095)) == pytest.approx(-0.0638, abs=0.002)
    a_soft = critical_acceleration_gain(p, G5, soft, (-0.0095, 0.0095))
    assert a_soft < -0.11 and math.isfinite(a_soft)
    assert np.isfinite(linearize(p, G5, soft, (-0.0095, 0.0095)).eigenvalues).all()
