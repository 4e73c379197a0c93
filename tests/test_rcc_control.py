"""Impedance control of the active RCC (Kazerooni 1988, Sections V-VI): the simulator (MuJoCo linkage +
digital controller) against the analytic models of G, S, S + G H, (6) and the sampled-loop stability
boundary. The paper-vs-simulation claims themselves are in tests/test_rcc_reproduction.py."""

import math

import mujoco
import numpy as np
import pytest

from impedance_envs.rcc import control as C
from impedance_envs.rcc import figures as F
from impedance_envs.rcc import sim as S
from impedance_envs.rcc.params import (
    DEFAULT_PARAMS,
    ENV_PARAMS,
    IN_PER_LBF,
    SH_READINGS,
    RccParams,
)

P = DEFAULT_PARAMS
GAINS = C.design_gains(P)
W15 = 2 * math.pi * 15.0


class _ConstantForce(S.Environment):
    """A force step on the tool: ``force`` [N] along ``axis`` from t = 0."""

    def __init__(self, force: float, axis: int):
        self.f, self.axis = force, axis

    def force(self, x, y, vx, vy, t):
        return (0.0, self.f) if self.axis else (self.f, 0.0)


@pytest.mark.parametrize("reading", sorted(SH_READINGS))
@pytest.mark.parametrize("axis", [0, 1])
def test_dc_sensitivity_from_a_simulated_force_step(reading, axis):
    # Fig. 14 at DC, measured on the MuJoCo linkage with the digital controller: a 0.2 N step on the
    # tool, H = 0; the settled endpoint displacement over the force is S(0), which must be the printed
    # S of the direction the reading assigns. 0.2 N deflects the compliant axis 0.8 mm (1 deg of
    # motor), where the linkage is linear to < 0.1 %; sensors unquantized so the resolver step does
    # not enter. 1 % covers the settling left after 1.5 s.
    p = RccParams(sh_reading=reading)
    sim = S.RccSim(p, _ConstantForce(0.2, axis), quantize=False)
    for _ in range(1500):
        sim.tick(0.0, 0.0, 0.0, 0.0)
    x = sim.endpoint()
    assert not sim.diverged
    s_n, s_t = SH_READINGS[reading][:2]  # in/lbf as printed
    assert x[axis] / 0.2 / IN_PER_LBF == pytest.approx((s_t, s_n)[axis], rel=0.01)
    assert abs(x[1 - axis]) < 0.01 * abs(x[axis])  # the other direction does not move


def test_kd_is_critical_damping_unless_a_bandwidth_is_asked_for():
    for kp, kd, j in zip(GAINS.kp, GAINS.kd, GAINS.inertia, strict=True):
        assert kd == pytest.approx(2 * math.sqrt(kp * j), rel=1e-12)
    # the environments' device: kd raised to a 15 Hz bandwidth on its compliant tangential axis
    ge = C.design_gains(ENV_PARAMS)
    assert ge.kd[0] > 1.2 * 2 * math.sqrt(ge.kp[0] * ge.inertia[0])
    Gr, _, _ = C.transfer_functions(ge, [W15], 0)
    # the kd rule places -3 dB for the continuous PD; the half-period hold delay adds ~3 %
    assert abs(Gr[0]) == pytest.approx(1 / math.sqrt(2), rel=0.05)


@pytest.mark.parametrize("axis", [0, 1])
def test_g_is_about_one_within_15_hz(axis):
    w = np.geomspace(0.1, W15, 200)
    G, _, _ = C.transfer_functions(GAINS, w, axis)
    # -3 dB at or beyond 15 Hz, and no more than +1.4 dB of peaking inside the band
    assert np.all(np.abs(G) >= 1 / math.sqrt(2)) and np.all(np.abs(G) <= 1.18)


@pytest.mark.parametrize("axis,freq", [(0, 5.0), (0, 15.0), (1, 5.0), (1, 15.0)])
def test_measured_g_matches_model(axis, freq):
    Gm = F.measure_response(P, axis, freq, "G", periods=4, settle_periods=1)
    Ga, _, _ = C.transfer_functions(GAINS, [2 * math.pi * freq], axis)
    assert abs(Gm) == pytest.approx(abs(Ga[0]), rel=0.02)
    # the continuous model lacks about one period of lag of the sampled loop: < 0.1 rad at 15 Hz
    assert abs(np.angle(Gm / Ga[0])) < 0.12


@pytest.mark.parametrize("axis,freq", [(0, 10.0), (1, 5.0)])
def test_measured_sensitivity_rolloff_matches_model(axis, freq):
    Sm = F.measure_response(P, axis, freq, "S", periods=4, settle_periods=1)
    _, _, Sa = C.transfer_functions(GAINS, [2 * math.pi * freq], axis)
    assert abs(Sm) == pytest.approx(abs(Sa[0]), rel=0.03)


@pytest.mark.parametrize("axis", [0, 1])
def test_endpoint_admittance_s_plus_h_fig15(axis):
    h = (P.paper_tangential_compensator, P.paper_normal_compensator)
    Am = F.measure_response(P, axis, 0.5, "S", h=h, periods=3, settle_periods=1)
    Aa = C.endpoint_admittance(GAINS, [2 * math.pi * 0.5], axis, h[axis])[0]
    assert abs(Am) == pytest.approx(abs(Aa), rel=0.03)
    # in the band it is S + H of the reading (within 3 % at 0.5 Hz: S already rolls off slowly)
    s = (P.tangential_sensitivity, P.normal_sensitivity)[axis]
    assert abs(Am) == pytest.approx(s + h[axis], rel=0.03)


@pytest.mark.parametrize("axis,E", [(1, 1e4), (0, 1e4), (1, 1e5)])
def test_static_contact_force_matches_eq6(axis, E):
    # (6) at DC against a spring wall, F = x0 / (S + H + 1/E) with the paper's VI-B1 H: the simulator's
    # settled force (command 1 mm beyond the wall) within 1 % or one sensor count
    h = (P.paper_tangential_compensator, P.paper_normal_compensator)
    x0 = 1.0e-3
    out = F.contact_run(P, E, h[axis], axis, preload=x0, duration=1.0, other_h=h[1 - axis],
                        command=lambda t: x0 * min(t / 0.3, 1.0))
    assert not out["diverged"]
    expected = C.contact_force_static(GAINS, axis, h[axis], x0, E)
    assert out["F"][-1, axis] == pytest.approx(expected, rel=0.01, abs=P.force_resolution)
    assert np.max(np.abs(out["F"][:, 1 - axis])) <= P.force_resolution + 1e-12


@pytest.mark.parametrize("axis,E", [(1, 1e4), (1, 1e5), (0, 1e4), (0, 1e5)])
def test_simulated_stability_boundary_matches_sampled_model(axis, E):
    h_star = C.bound_sampled(GAINS, axis, E)
    assert F.contact_is_stable(P, E, 0.9 * h_star, axis)
    assert not F.contact_is_stable(P, E, 1.1 * h_star, axis)


def test_sampled_loop_radius_accepts_negative_h():
    # Fig. 16 under printed_axes needs H_n = 0.25 - 0.7 = -0.45 in/lbf: stable (the H path feeds the
    # proportional term only, |H_n| < S_n), and the simulator agrees
    h = F.figs16_17_compensator(P, 1)
    assert h / IN_PER_LBF == pytest.approx(1 / 4.0 - 0.7, rel=1e-9)
    assert C.sampled_loop_radius(GAINS, 1, F.STIFF_WALL, h) < 1.0
    assert C.sampled_loop_radius(GAINS, 1, F.STIFF_WALL, -1.2 * P.normal_sensitivity) > 1.0


def test_eq8_equals_smaller_of_the_two_eq13_bounds_for_diagonal_matrices():
    E = (1e4, 1e5)
    b8 = C.bound_eq8(GAINS, E)
    b13 = min(C.bound_eq13(GAINS, 0, E[0]), C.bound_eq13(GAINS, 1, E[1]))
    assert b8 <= b13 * (1 + 1e-9)
    assert b8 == pytest.approx(b13, rel=0.05)


def test_spring_wall_rejects_bad_input():
    with pytest.raises(ValueError, match="stiffness"):
        S.SpringWall(-1.0, 0.0)
    with pytest.raises(ValueError, match="axis"):
        S.SpringWall(1.0, 0.0, axis=2)
    with pytest.raises(ValueError, match="motor_limit"):
        S.RccSim(P, motor_limit=2.0)


@pytest.mark.parametrize("force", [1e301, 2e6, math.inf, math.nan])
def test_absurd_or_non_finite_environment_force_is_flagged_not_applied(force):
    # a force law returning 1e301 N, 2e6 N (beyond RccSim.FORCE_LIMIT = 1e6 N) or a non-finite value is
    # flagged as divergence from the first physics step on, and not applied: the linkage stays where
    # it was (within the few um the servo moves it in 10 ms), MuJoCo meets no bad acceleration and
    # does not reset, and the force the sim reports is finite.
    sim = S.RccSim(P, _ConstantForce(force, 1))
    x0 = sim.endpoint()
    for _ in range(10):
        sim.tick(0.0, 0.0, 0.0, 0.0)
    assert sim.diverged
    assert sim.state_finite() and sim.env_force == (0.0, 0.0)
    assert sim.endpoint() == pytest.approx(x0, abs=1e-5)
    assert sim.data.time == pytest.approx(sim.time, abs=1e-12) and sim.time == pytest.approx(10 * P.control_period)
    assert sim.data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)].number == 0


def test_force_just_below_the_limit_is_applied():
    # 0.9e6 N is below FORCE_LIMIT: applied, and the linkage leaves the workspace (flagged by the motor limit)
    sim = S.RccSim(P, _ConstantForce(0.9e6, 1))
    sim.tick(0.0, 0.0, 0.0, 0.0)
    assert sim.diverged and sim.env_force == (0.0, 0.9e6)


@pytest.mark.slow
@pytest.mark.parametrize("axis", [0, 1])
def test_full_stability_sweep_matches_sampled_model(axis):
    # the sweep of the reproduction script; near mode crossings slow decay reads as unstable (<= 20 %)
    for E in np.geomspace(1e3, 3e5, 12):
        sim_b = F.stability_boundary(P, E, axis, h_hi=0.1, iterations=10)
        exact = C.bound_sampled(GAINS, axis, E)
        assert sim_b == pytest.approx(exact, rel=0.2)
