"""Section V hardware effects (off by default): each named option changes the response the way the paper
describes, by the amount its closed form predicts."""

import numpy as np
import pytest

from impedance_envs.gripper import FULLY_OPEN, Gains, GripperParams, critical_velocity_gain, simulate

C_SOFT = 50.0  # A/m: a soft spring (275 N/m), where Sec. V says friction and detents matter
GAINS = Gains(b=critical_velocity_gain(C_SOFT), c=C_SOFT)
K_SOFT = C_SOFT * GripperParams().force_per_amp


def left_error(params, u=-0.02, duration=1.0):
    tr = simulate(duration, GAINS, None, (u, FULLY_OPEN), params)
    return tr.finger_position[-1, 0] - u


def test_defaults_have_no_hardware_effects():
    assert abs(left_error(GripperParams())) < 1e-6


def test_static_friction_leaves_the_error_it_takes_to_overcome_it():
    """Sec. V: "the force necessary to overcome the static friction is proportional to the spring constant":
    the finger sticks where the servo force k*error equals the friction force, error = Fs/k (0.73 mm)."""
    err = left_error(GripperParams(static_friction=0.2))
    assert err == pytest.approx(-0.2 / K_SOFT, rel=0.02)  # approached from the open side: short of the command


def test_dither_frees_the_slide():
    """Sec. V: dither "of sufficient amplitude can reduce the effect of static friction": 0.2 A (1.1 N at the
    rack) exceeds the 0.2 N friction; the residual error drops below 2 % of Fs/k."""
    p = GripperParams.hardware(dither=True).replace(
        finger_mass=0.6, armature_inertia=1.54e-6, detent_force=0.0, sensor_snr_db=float("inf"), command_bits=0,
        gain_bits=0, travel_limits=False, differentiator_tau=1e-5)
    assert p.dither_amplitude > 0 and p.static_friction == 0.2
    assert abs(left_error(p)) < 0.02 * 0.2 / K_SOFT


@pytest.mark.parametrize("u, sign", [(-0.019, -1.0), (-0.021, 1.0)])
def test_detent_pulls_toward_the_nearest_well(u, sign):
    """Sec. V: detents every ~4 mm; a command 1 mm from the well at -20 mm (a quarter period, where the detent
    force is largest) is pulled toward it, by less than F_detent/k."""
    err = left_error(GripperParams(detent_force=0.2), u=u)
    assert np.sign(err) == sign
    assert 0.3 * 0.2 / K_SOFT < abs(err) < 0.2 / K_SOFT


def test_travel_limits_stop_the_finger_at_38_mm():
    """Sec. IV: each finger moves 3.8 cm from fully open; the end stop holds a command beyond it to within the
    stop's compliance (servo force / stop stiffness, ~40 um at c = 500 A/m). The impact overshoot is bounded
    by v*sqrt(m_eff/k_stop) with v < 0.65 m/s: 0.5 mm."""
    p = GripperParams(travel_limits=True)
    tr = simulate(0.3, Gains(b=14.95, c=500.0), None, (0.02, FULLY_OPEN), p)
    limit = -FULLY_OPEN + 0.038
    overshoot = tr.finger_position[:, 0].max() - limit
    assert 0 < overshoot < 5e-4
    assert tr.finger_position[-1, 0] == pytest.approx(limit, abs=5e-5)
    free = simulate(0.3, Gains(b=14.95, c=500.0), None, (0.02, FULLY_OPEN), GripperParams())
    assert free.finger_position[-1, 0] == pytest.approx(0.02, abs=1e-5)


def test_hardware_preset_masses_give_section_v_total():
    """Sec. V: finger + slide 137 g and motor + gear 1.77e-6 kg m^2 make 164 g at the rack, k/omega1^2 with
    k = 3900 N/m and omega1 = 154.2 rad/s."""
    hw = GripperParams.hardware()
    assert hw.effective_mass == pytest.approx(3900 / 154.2**2, rel=0.01)
