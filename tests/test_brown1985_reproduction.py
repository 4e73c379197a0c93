"""Claims of Brown (1985), Secs. II, IV, V, checked against the simulator (issue 2, section 5).

Every test reads its settings and measures from :mod:`impedance_envs.gripper.figures`, the same code that
``python -m eval.reproduce_brown1985`` uses to write the table. Tolerances are justified next to each assert.
The paper's figures are plots without printed values, so most claims are shapes ("several times", "little
more than", "smallest at"): the tolerances test the shape with a margin, not a digitised curve.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from impedance_envs.gripper import FULLY_OPEN, GripperParams, critical_velocity_gain
from impedance_envs.gripper import figures as F
from impedance_envs.gripper.metrics import first_impact, settle_time

RUNS = F.paper_runs()


@pytest.fixture(scope="module")
def traj():
    cache = {}

    def get(key):
        if key not in cache:
            cache[key] = RUNS[key].simulate()
        return cache[key]
    return get


# ---------------------------------------------------------------------------------------------------------
# measures (checked on analytic signals so the claims below rest on correct yardsticks)
# ---------------------------------------------------------------------------------------------------------

def test_resonance_measure_recovers_a_damped_sinusoid():
    t = np.linspace(0.0, 0.2, 20001)
    wn, zeta = 154.2, 0.05
    sigma, wd = zeta * wn, wn * math.sqrt(1 - zeta**2)
    x = 0.01 + 0.003 * np.exp(-sigma * t) * np.cos(wd * t)
    w, s = F.resonance(t, x, 0.01)
    # 10 us sampling with linear interpolation of crossings: error O((wd dt)^2) ~ 1e-6; 1e-4 leaves margin
    assert w == pytest.approx(wn, rel=1e-4)
    assert s == pytest.approx(sigma, rel=1e-2)  # peaks taken at samples: relative error ~ (wd dt)^2 / ln ratio


def test_eq27_with_the_papers_measurements():
    # Sec. V data: m1 = 33.12 g, omega1 = 154.2, omega2 = 172.6 rad/s -> k = 3900 N/m (three printed digits)
    assert F.spring_from_two_masses(0.03312, 154.2, 172.6) == pytest.approx(3900.0, rel=2e-3)


# ---------------------------------------------------------------------------------------------------------
# Fig. 4 (backlash H = 1 mm)
# ---------------------------------------------------------------------------------------------------------

def test_fig4a_driver_saturates_then_current_ramps_down_with_back_emf(traj):
    tr = traj("fig4a")
    v, i = tr.motor_voltage[:, 1], tr.motor_current[:, 1]
    first = tr.time < tr.time[np.flatnonzero(tr.finger_position[:, 1] <= 0.0)[0]]
    sat = first & (np.abs(v) >= 50.0 - 1e-6)
    # the right finger closes toward -x: "initially the voltage is saturated at -50 volts"
    assert v[first].min() == pytest.approx(-50.0, abs=1e-6)
    end = int(np.flatnonzero(sat)[-1])
    peak = np.abs(i[:end + 1]).max()
    # "the current goes to nearly -8 amps": the driver limit is 8 A, 50 V / 6.12 ohm = 8.17 A at stall
    assert 7.5 <= peak <= 8.0 + 1e-9
    # "...but then decreases": at the end of saturation back-EMF has taken >= 10 % off (simulated: 15 %)
    assert abs(i[end]) / peak < 0.9


def test_fig4a_position_feedback_alone_is_underdamped(traj):
    tr = traj("fig4a")
    # mechanical damping only (zeta = 0.54 / (2 sqrt(2753 * 0.6235)) = 0.007): overshoot ~ the full step;
    # "obviously inadequate" is asserted as more than half the 3.175 cm step
    assert -tr.finger_position[:, 1].min() / FULLY_OPEN > 0.5


def test_fig4b_gear_keeps_switching_faces_after_settling(traj):
    tr = traj("fig4b")
    over = -tr.finger_position[:, 1].min() / FULLY_OPEN
    assert 0.003 <= over <= 0.05  # "a very slight amount of overshoot (a few percent)"
    ts = settle_time(tr.time, tr.finger_position[:, 1], 0.0, 0.02 * FULLY_OPEN)
    switches = F.gear_face_switch_times(tr, 1)
    # "the gear must continually switch faces": several switches after settling (simulated: 6 in 0.16 s)
    assert (switches > ts).sum() >= 3
    # "a small oscillation in the drive current": visible (> 5 mA) yet small next to the 8 A swing (< 0.5 A)
    ripple = tr.motor_current[tr.time >= ts, 1].std()
    assert 0.005 <= ripple <= 0.5


# ---------------------------------------------------------------------------------------------------------
# Fig. 5
# ---------------------------------------------------------------------------------------------------------

def test_fig5a_peak_impact_several_times_static_grip(traj):
    tr = traj("fig5a")
    grip = F.static_grip(tr)
    # static grip = servo stiffness x (distance from command to contact): 2753 N/m x ~7.85 mm = 21.6 N (Sec. II)
    assert grip == pytest.approx(500 * GripperParams().force_per_amp * 7.84e-3, rel=0.02)
    assert tr.contact_force.max() / grip >= 2.0  # "several times" (simulated 2.95)


def test_fig5_acceleration_feedback_cuts_first_impact_and_settles_ball_faster(traj):
    a, b = traj("fig5a"), traj("fig5b")
    fa, fb = first_impact(a.time, a.contact_force), first_impact(b.time, b.contact_force)
    assert fa.side == fb.side == 1  # the ball sits 1 cm toward the right finger
    cut = 1 - fb.peak / fa.peak
    # "impact forces can be reduced by almost 50 percent", Fig. 5: 50 -> 20 N; "tens of percent": 20-60 %
    assert 0.2 <= cut <= 0.6
    band = 2e-4  # 0.2 mm, 2 % of the ball's 1 cm offset
    ta = settle_time(a.time, a.ball_position, a.ball_position[-1], band)
    tb = settle_time(b.time, b.ball_position, b.ball_position[-1], band)
    assert tb < 0.85 * ta  # "stabilizes the ball position much more rapidly" (simulated 0.12 vs 0.18 s)


def test_fig5b_effective_mass_fraction():
    p = GripperParams()
    left = (p.effective_mass + F.PAPER_A * p.force_per_amp) / p.effective_mass
    # Sec. IV says "about 10 percent" (Fig. 5) and "about 5 percent" (Fig. 6a) for the same a = -0.11; the
    # paper's own constants give 2.9 %. Accept the paper's range widened by a factor 2 below.
    assert 0.025 <= left <= 0.10


# ---------------------------------------------------------------------------------------------------------
# Figs. 6a, 6b, 7 (coarse grids; the script runs the fine ones)
# ---------------------------------------------------------------------------------------------------------

def test_fig6a_ratio_smallest_at_moderate_stiffness():
    s = F.sweep_ball_stiffness(np.logspace(2, 6, 5))
    r = s.ratio
    # "substantial at moderate stiffness (10^4 N/m)": the minimum of the 5 decades is at 1e4
    assert s.x[int(np.argmin(r))] == pytest.approx(1e4)
    assert r.min() <= 0.75  # substantial: at least 25 % reduction (simulated 33 %)
    # "only slightly reduced for very large or very small stiffnesses": >= 0.15 closer to 1 at both ends
    assert r[0] >= r.min() + 0.15 and r[-1] >= r.min() + 0.15


def test_fig6b_damping_matters_only_above_about_10():
    s = F.sweep_ball_damping(np.array([0.01, 1.0, 10.0, 100.0, 1000.0]))
    r = s.ratio
    # "little effect on the impact ratio until it exceeds about 10 N-s/m": spread < 0.06 over 0.01-10
    assert np.ptp(r[:3]) < 0.06
    # beyond, acceleration feedback loses its effect: ratio up by >= 0.1 (simulated 0.67 -> 0.86)
    assert r[3:].min() >= r[1] + 0.1


def test_fig7_high_position_gain_defeats_acceleration_feedback():
    s = F.sweep_position_gain((100, 500, 5000))
    r = s.ratio
    # "Position feedback gains in the range of 50 to 200 A/m have the greatest effect": at 100, >= 40 % cut
    assert r[0] <= 0.6
    # "very ... high gains appear to adversely influence": monotone loss, near 1 at 5000 (simulated 0.93)
    assert r[0] < r[1] < r[2] and r[2] >= 0.85


# ---------------------------------------------------------------------------------------------------------
# Figs. 8, 9, 10
# ---------------------------------------------------------------------------------------------------------

def test_fig8_exponential_inputs_impact_little_more_than_static_grip(traj):
    tr = traj("fig8")
    r = tr.contact_force.max() / F.static_grip(tr)
    # "reduced to little more than the final static gripping force": at most 20 % above (simulated 3 %)
    assert r >= 1.0 and r <= 1.2


def test_fig9_common_mode_feedback_removes_common_mode_oscillation(traj):
    a, c = traj("fig5a"), traj("fig9")
    # "compared to Fig. 5a ... almost entirely eliminated": the common-mode residual after the closing
    # transient at most half (after 0.1 s; simulated 0.44) and a quarter (after 0.15 s; simulated 0.17)
    assert F.common_mode_residual(c, 0.1) <= 0.5 * F.common_mode_residual(a, 0.1)
    assert F.common_mode_residual(c, 0.15) <= 0.25 * F.common_mode_residual(a, 0.15)
    # "the object is then forced to the center": final ball position within 0.1 mm of centre
    assert abs(c.ball_position[-1]) < 1e-4


def test_fig10_differentiator_poles_10ms_distort_100us_do_not(traj):
    fast, slow = traj("fig10_100us"), traj("fig10")
    ev, ea = F.typical_differentiator_error(fast)
    # "errors are typically no more than about 10 percent for ... 100 us" (90th percentile over the run)
    assert max(ev, ea) <= 0.10
    ev, ea = F.typical_differentiator_error(slow)
    assert min(ev, ea) >= 0.3  # 10 ms: "obvious distortion" (simulated 0.37 / 0.41)
    ideal = F.FigureRun("ideal", "", RUNS["fig9"].gains, RUNS["fig9"].ball, (0.0, 0.0),
                        GripperParams(differentiator_tau=1e-5)).simulate()
    # "virtually identical to responses obtained with smaller time constants": within 0.1 mm (1 % of the
    # ball's offset); 10 ms moves the fingers by more than 0.5 mm
    assert np.abs(fast.finger_position - ideal.finger_position).max() <= 1e-4
    assert np.abs(slow.finger_position - ideal.finger_position).max() >= 5e-4


# ---------------------------------------------------------------------------------------------------------
# Sampling study
# ---------------------------------------------------------------------------------------------------------

def test_zero_order_hold_drivers_need_about_5khz():
    s = F.sampling_study((1000.0, 2000.0, 5000.0, 20000.0))
    # Criterion (ours; the paper gives none): first impact within 10 % of analog and static-grip ripple
    # <= 5 % of the grip. The paper's "at least 5000 samples per second": accept 2.5-10 kHz.
    need = F.required_sample_rate(s)
    assert 2500 <= need <= 10000
    # 1 kHz loses the acceleration-feedback benefit: first impact > 15 % above analog (simulated +22 %)
    assert s.impact_change[0] > 0.15
    # ripple falls with the rate (ZOH delay T/2)
    assert np.all(np.diff(s.relative_ripple) < 0)


# ---------------------------------------------------------------------------------------------------------
# Section V with the measured masses
# ---------------------------------------------------------------------------------------------------------

def test_sec5_resonances_and_eq27_recover_k():
    mm = F.measured_mass_params()
    w1, _ = F.step_resonance(mm)
    w2, _ = F.step_resonance(mm.replace(finger_mass=mm.finger_mass - F.SEC5_FINGER))
    # eq. (24) with 164 g and 131 g gives 154.2 and 172.6 rad/s; the driver and RC poles shift the simulated
    # resonance by ~0.1 %: 1 % tolerance
    assert w1 == pytest.approx(154.2, rel=0.01)
    assert w2 == pytest.approx(172.6, rel=0.01)
    k = F.spring_from_two_masses(F.SEC5_FINGER, w1, w2)
    # (27) amplifies relative frequency errors ~10x (1/(1 - w1^2/w2^2) = 4.9, twice for the square): 5 %
    assert k == pytest.approx(3900.0, rel=0.05)
    assert (k / w1**2 - F.SEC5_FINGER) == pytest.approx(0.131, rel=0.05)  # eq. (26): m2 = 131 g


def test_sec5_acceleration_feedback_resonance_rise_and_noise_limit():
    s = F.acceleration_study((1.0, 0.8, 0.64, 0.5, 0.4, 0.2))
    i = int(np.argmin(np.abs(s.mass_ratio - 0.64)))
    # eq. (28): mass ratio 0.64 <-> omega up by 1/sqrt(0.64) = 1.25 ("about 20 percent"); the RC and driver
    # lags add a few percent: 1.15-1.35
    assert s.frequency_ratio[i] >= 1.15 and s.frequency_ratio[i] <= 1.35
    # with 90 dB sensor noise (hardware preset) gear chatter at rest sets in below a mass ratio of about 0.5
    # (simulated 0.5-0.55 over seeds 0-4); the paper's measured limit is 0.64: accept 0.45-0.8
    nl = s.noise_limited_ratio()
    assert 0.45 <= nl <= 0.8
    # "The simulation predicted a somewhat higher mass reduction (about 55 percent)": the noiseless model
    # stays stable to a larger reduction than the noise allows, and to at least 55 %
    il = s.ideal_limit_ratio()
    assert il < nl and 1 - il >= 0.55


def test_sec5_settling_about_30ms_at_high_position_gain():
    ts = F.high_gain_settling(c=2000.0)
    # "Typical step response settling times of 30 ms ... for high-position feedback gains": one significant
    # figure and no gain given; our 2 % settling over c = 1000-4177 A/m spans 19-34 ms: accept 15-45 ms
    assert 0.015 <= ts <= 0.045


def test_stiffness_0_to_23000_in_90_n_per_m_steps():
    ks = F.stiffness_steps()
    assert ks[0] == 0.0 and ks[-1] == pytest.approx(23000.0, rel=1e-9)  # Sec. II: "from zero to about 23,000"
    assert np.diff(ks) == pytest.approx(90.2, rel=1e-3)  # 23000 / 255 = 90.2: "increments of about 90 N/m"
    p = GripperParams.hardware()
    k10 = F.measured_static_stiffness(10 * p.max_position_gain / 255)
    # static grip / deflection in simulation: 10 levels = 902 N/m; the ball's 1e6 N/m contact and the
    # finger's slide damping leave < 1 % error: 3 %
    assert k10 == pytest.approx(10 * 23000.0 / 255, rel=0.03)


def test_critical_damping_and_spring_rate_of_the_paper():
    p = GripperParams()
    assert 500 * p.force_per_amp == pytest.approx(2750.0, rel=0.01)  # Sec. IV: "about 2750 N/m"
    assert critical_velocity_gain(500.0, p) == pytest.approx(14.95, rel=5e-3)  # Sec. IV, eq. (29)


def test_reproduction_script_writes_pages_and_table(tmp_path):
    import json
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    subprocess.run([sys.executable, "-m", "eval.reproduce_brown1985", "--out", str(tmp_path), "--quick"],
                   cwd=root, check=True, capture_output=True)
    for key in ("fig4a", "fig4b", "fig5a", "fig5b", "fig6a", "fig6b", "fig7", "fig8", "fig9", "fig10",
                "sampling", "sec5_acceleration"):
        assert (tmp_path / f"{key}.png").stat().st_size > 10_000  # a drawn page, not an empty canvas
    table = json.loads((tmp_path / "table.json").read_text())
    assert len(table["rows"]) >= 40 and all(r["result"] in ("pass", "FAIL") for r in table["rows"])
    assert "| where | claim |" in (tmp_path / "table.md").read_text()
