"""The C routines of Sec. V around the analog feedback: command inputs, "move finger", close to force."""

import math

import numpy as np
import pytest

from impedance_envs.gripper import FULLY_OPEN, Ball, simulate
from impedance_envs.gripper.control import (
    CloseToForce,
    critical_gains,
    exponential_reference,
    incremental_reference,
    move_finger_gains,
)
from impedance_envs.gripper.metrics import first_impact

OPEN = (-FULLY_OPEN, FULLY_OPEN)
FIG5_BALL = Ball(radius=0.01, mass=0.5, stiffness=1e4, damping=1.0, position=0.01)


def test_exponential_reference_is_the_50ms_exponential():
    r = exponential_reference(OPEN, (0.0, 0.0), tau=0.05)
    assert r(0.0) == OPEN
    assert r(0.05)[0] == pytest.approx(-FULLY_OPEN * math.exp(-1))
    assert r(1.0)[1] == pytest.approx(0.0, abs=1e-10)


def test_incremental_reference_steps_one_dac_count_per_interval():
    r = incremental_reference(OPEN, (0.0, 0.0), increment=40e-6, interval=1e-3)
    assert r(0.0)[0] == pytest.approx(-FULLY_OPEN + 40e-6)
    assert r(0.0105)[0] == pytest.approx(-FULLY_OPEN + 11 * 40e-6)
    assert r(10.0) == (0.0, 0.0)  # never past the target


def test_move_finger_drops_the_velocity_gain_after_50ms():
    sched = move_finger_gains(critical_gains(500.0), t0=0.1)
    assert sched(0.149).b == pytest.approx(14.95, abs=0.01)
    assert sched(0.151).b == pytest.approx(14.95 / 4, abs=0.01)
    # Sec. V: at high position gain (here c = 3000 A/m, omega = 163 rad/s, b = 36.8 A s/m) "the dynamic response
    # of the finger is not affected if the high-velocity gain is present for only about 50 ms": critically
    # damped, (1 + omega t) exp(-omega t) = 0.3 % of a 1 cm move is left at 50 ms, and the move with the gain
    # dropped after 50 ms stays within 1 % of the move (0.1 mm) of the full-gain one.
    g = critical_gains(3000.0)
    full = simulate(0.15, g, None, (-0.02175, FULLY_OPEN))
    moved = simulate(0.15, move_finger_gains(g), None, (-0.02175, FULLY_OPEN))
    i50 = np.searchsorted(full.time, 0.05)
    assert abs(full.finger_position[i50, 0] + 0.02175) < 0.005 * 0.01
    assert np.abs(moved.finger_position[:, 0] - full.finger_position[:, 0]).max() < 0.01 * 0.01


@pytest.mark.parametrize("grip", [5.0, 20.0])
def test_close_to_force_reaches_the_grip_force_and_centres(grip):
    """Sec. V: "the gripper is closed on the object and the applied force is increased to the specified
    amount" (the paper gives no increment size or termination). The routine's integral loop drives the force
    it measures (Km/rg times the low-passed armature currents, Sec. II: the current's deviation from zero is
    proportional to the reactive force) to the target, so what it guarantees is the mean grip force, not an
    instantaneous sample: with a = -0.11 the static grip on the Fig. 5 ball keeps a sustained ripple (std
    0.62-0.66 N at 5 N, 0.13-0.47 N at 20 N over 0.1 s windows; a = 0 rings down to < 1e-3 N), see the README's
    stability notes. Fig. 5 ball, 1 cm off-centre: the mean finger force over 0.5-0.6 s is within 2 % of the target
    (measured within 0.3 % over every 0.1 s window from 0.3 s to 1.1 s; the margin covers the 1 kHz sampling of the
    ripple in the force estimate), the ball is within 0.5 mm of the centre, and the first impact is below the step-input
    impact of Fig. 5a (36.8 N)."""
    tr = simulate(0.6, ball=FIG5_BALL, supervisor=CloseToForce(grip_force=grip))
    window = tr.time >= 0.5
    np.testing.assert_allclose(tr.contact_force[window].mean(axis=0), grip, rtol=0.02)
    assert abs(tr.ball_position[window].mean()) < 5e-4
    assert first_impact(tr.time, tr.contact_force).peak < 36.8


def test_close_to_force_without_acceleration_feedback_settles_on_the_target():
    """With a = 0 the grip has no ripple: the force loop's integral action leaves no steady error, so the
    instantaneous force at 0.6 s is on the target to within 1 % (measured 5.000 +- 0.03 N from 0.5 s on)."""
    tr = simulate(0.6, ball=FIG5_BALL, supervisor=CloseToForce(grip_force=5.0, acceleration_gain=0.0))
    np.testing.assert_allclose(tr.contact_force[-1], 5.0, rtol=0.01)


def test_close_to_force_rejects_bad_settings():
    with pytest.raises(ValueError, match="grip_force"):
        CloseToForce(grip_force=-1.0)


def test_config_overrides_equal_a_new_instance():
    """The envs build one CloseToForce per task and set each episode's target force / close target through
    config(): it must pack exactly what a new instance with those values packs (no derived gain depends on
    them), and a Ball's to_dict must round-trip."""
    base = dict(stiffness=3000.0, acceleration_gain=-0.05, cm_velocity_gain=0.4, cm_position_gain=20.0)
    closer = CloseToForce(**base)
    for grip in (2.0, 7.3, 19.9):
        np.testing.assert_array_equal(closer.config(grip_force=grip), CloseToForce(grip_force=grip, **base).config())
    target = (-0.004, 0.012)
    np.testing.assert_array_equal(closer.config(force_phase=False, close_target=target),
                                  CloseToForce(close_target=target, **base).config(force_phase=False))
    assert not np.array_equal(closer.config(grip_force=3.0), closer.config())
    ball = Ball(radius=0.02, mass=0.3, stiffness=5e3, damping=2.0, position=0.001)
    assert Ball.from_dict(ball.to_dict()) == ball
    assert ball.to_dict() == {"radius": 0.02, "mass": 0.3, "stiffness": 5e3, "damping": 2.0, "position": 0.001}
