"""Impedance control of the active RCC (Kazerooni 1988, Sections V-VI): G, S, S + H, contact forces
(Figs. 12, 14-17) and the stability bounds (8), (11)-(14), simulator against analytic models."""

import math

import numpy as np
import pytest

from impedance_envs.rcc import control as C
from impedance_envs.rcc.params import DEFAULT_PARAMS, IN_PER_LBF, INCH, LBF

P = DEFAULT_PARAMS
GAINS = C.design_gains(P)
W15 = 2 * math.pi * 15.0


def test_gains_reproduce_section_vi_sensitivity_at_dc():
    # kp_i = J_ii^2 / S_i by construction: endpoint stiffness 1/S
    np.testing.assert_allclose(1 / GAINS.stiffness / IN_PER_LBF, [0.7, 0.197], rtol=1e-12)


@pytest.mark.parametrize("axis", [0, 1])
def test_g_is_about_one_within_15_hz(axis):
    w = np.geomspace(0.1, W15, 200)
    G, _, _ = C.transfer_functions(GAINS, w, axis)
    # -3 dB at or beyond 15 Hz, and no more than +1.4 dB of peaking inside the band
    assert np.all(np.abs(G) >= 1 / math.sqrt(2)) and np.all(np.abs(G) <= 1.18)


@pytest.mark.parametrize("axis,freq", [(0, 5.0), (0, 15.0), (1, 5.0), (1, 15.0)])
def test_measured_g_matches_model(axis, freq):
    Gm = C.measure_response(P, axis, freq, "G", periods=4, settle_periods=1)
    Ga, _, _ = C.transfer_functions(GAINS, [2 * math.pi * freq], axis)
    assert abs(Gm) == pytest.approx(abs(Ga[0]), rel=0.02)
    # the continuous model lacks about one period of lag of the sampled loop: < 0.1 rad at 15 Hz
    assert abs(np.angle(Gm / Ga[0])) < 0.12


@pytest.mark.parametrize("axis,paper", [(0, 0.7), (1, 0.197)])
def test_measured_sensitivity_in_band_matches_paper(axis, paper):
    # Fig. 13-14: the rotating mass at 0.25 Hz, well inside the band of S
    Sm = C.measure_response(P, axis, 0.25, "S", periods=2, settle_periods=1)
    assert abs(Sm) / IN_PER_LBF == pytest.approx(paper, rel=0.02)


@pytest.mark.parametrize("axis,freq", [(0, 5.0), (1, 10.0)])
def test_measured_sensitivity_rolloff_matches_model(axis, freq):
    Sm = C.measure_response(P, axis, freq, "S", periods=4, settle_periods=1)
    _, _, Sa = C.transfer_functions(GAINS, [2 * math.pi * freq], axis)
    assert abs(Sm) == pytest.approx(abs(Sa[0]), rel=0.03)


@pytest.mark.parametrize("axis,paper", [(0, 0.71), (1, 0.391)])
def test_endpoint_admittance_s_plus_h_fig15(axis, paper):
    h = (P.paper_tangential_compensator, P.paper_normal_compensator)
    Am = C.measure_response(P, axis, 0.5, "S", h=h, periods=3, settle_periods=1)
    Aa = C.endpoint_admittance(GAINS, [2 * math.pi * 0.5], axis, h[axis])[0]
    assert abs(Am) == pytest.approx(abs(Aa), rel=0.03)
    # S + H in the band (Section VI-B1, our reading): within 3 % at 0.5 Hz (S already rolls off
    # slowly in the tangential direction)
    assert abs(Am) / IN_PER_LBF == pytest.approx(paper, rel=0.03)


def _fig16_h():
    # design rule (S + H)^-1 = K, i.e. F = K x0: H = x0/F - S with x0 = 1 m, F = K * 1 m
    h = (C.compensator_for_force(GAINS, 0, 1.0, P.fig16_tangential_stiffness),
         C.compensator_for_force(GAINS, 1, 1.0, P.fig16_normal_stiffness))
    np.testing.assert_allclose(np.array(h) / IN_PER_LBF, [1 / 0.32 - 0.7, 1 / 4.0 - 0.197], rtol=1e-9)
    return h


@pytest.mark.parametrize("axis,paper_lbf", [(1, 2.0), (0, 0.16)])
def test_contact_force_uncoupled_figs16_17(axis, paper_lbf):
    h = _fig16_h()
    E, X0 = 1.0e4, 0.5 * INCH
    out = C.contact_run(P, E, h[axis], axis, duration=1.5, other_h=h[1 - axis],
                        command=lambda t: X0 * min(t / 0.5, 1.0))
    assert not out["diverged"]
    F = out["F"]
    q = P.force_resolution
    # (6) with a spring wall: F = X0 / (S + H + 1/E); (10) is its rigid-wall limit, the paper's value
    expected = C.contact_force_static(GAINS, axis, h[axis], X0, E)
    assert F[-1, axis] == pytest.approx(expected, rel=0.01, abs=q)
    assert C.contact_force_eq10(GAINS, axis, h[axis], X0) / LBF == pytest.approx(paper_lbf, rel=1e-9)
    assert F[-1, axis] / LBF == pytest.approx(paper_lbf, rel=0.08)
    # the other direction stays at zero (within one count of the sensor)
    assert np.max(np.abs(F[:, 1 - axis])) <= q + 1e-12


@pytest.mark.parametrize("axis,E", [(1, 1e4), (1, 1e5), (0, 1e4), (0, 1e5)])
def test_simulated_stability_boundary_matches_sampled_model(axis, E):
    h_star = C.bound_sampled(GAINS, axis, E)
    assert C.contact_is_stable(P, E, 0.9 * h_star, axis)
    assert not C.contact_is_stable(P, E, 1.1 * h_star, axis)


@pytest.mark.parametrize("axis", [0, 1])
def test_eq13_is_sufficient_eq14_is_not_for_stiff_walls(axis):
    for E in (1e3, 1e4, 1e5, 3e5):
        h_star = C.bound_sampled(GAINS, axis, E)
        assert C.bound_eq13(GAINS, axis, E) < h_star  # (13) / (8) in 1 DOF: sufficient
    # (14) (G ~ 1, in-band S) overestimates the bound against a stiff wall in the tangential
    # direction, where the loop's sampling lag and the tool's inertial force matter
    if axis == 0:
        assert C.bound_eq14(GAINS, 0, 1e5) > 1.5 * C.bound_sampled(GAINS, 0, 1e5)


def test_eq8_equals_smaller_of_the_two_eq13_bounds_for_diagonal_matrices():
    E = (1e4, 1e5)
    b8 = C.bound_eq8(GAINS, E)
    b13 = min(C.bound_eq13(GAINS, 0, E[0]), C.bound_eq13(GAINS, 1, E[1]))
    assert b8 <= b13 * (1 + 1e-9)
    assert b8 == pytest.approx(b13, rel=0.05)


def test_paper_compensator_is_stable_against_a_stiff_wall():
    # Section VI-B1: H_n = 0.194 in/lbf sits just below (12), H <= S_n = 0.197 in/lbf
    assert P.paper_normal_compensator < C.bound_eq12(GAINS, 1)
    assert C.contact_is_stable(P, 1e5, P.paper_normal_compensator, axis=1)


def test_spring_wall_rejects_bad_input():
    with pytest.raises(ValueError, match="stiffness"):
        C.SpringWall(-1.0, 0.0)
    with pytest.raises(ValueError, match="axis"):
        C.SpringWall(1.0, 0.0, axis=2)


@pytest.mark.slow
@pytest.mark.parametrize("axis", [0, 1])
def test_full_stability_sweep_matches_sampled_model(axis):
    # the sweep of the reproduction script; near mode crossings slow decay reads as unstable (<= 20 %)
    for E in np.geomspace(1e3, 3e5, 12):
        sim_b = C.stability_boundary(P, E, axis, h_hi=0.1, iterations=10)
        exact = C.bound_sampled(GAINS, axis, E)
        assert sim_b == pytest.approx(exact, rel=0.2)
        assert C.bound_eq13(GAINS, axis, E) < sim_b
