"""The paper-vs-simulation claims of Kazerooni (1988): every row of the reproduction table, computed by
the same claim functions the script calls (impedance_envs.rcc.figures.CLAIMS), default parameters.

A row's verdict is asserted; the known non-reproductions are strict xfails, so a row that starts to
pass (or a passing row that starts to fail) fails the suite. Slow rows run under ``-m slow``."""

import pytest

from impedance_envs.rcc import figures as F
from impedance_envs.rcc.params import DEFAULT_PARAMS, LBF, SH_READINGS, RccParams

KNOWN_NON_REPRODUCTIONS = {
    "g_bandwidth_t": "printed_axes: S_t = 0.197 in/lbf gives the stiffer tangential loop, 25.8 Hz with "
                     "critical damping (the normal axis, 15.6 Hz, matches)",
    "s_plus_h_t": "printed_axes reads the S + H sentence as transposed: tangential S + H = 0.391, printed 0.7",
    "s_plus_h_n": "printed_axes reads the S + H sentence as transposed: normal S + H = 0.71, printed 0.39",
    "fig16_force": "the Figs. 16-17 controller's H_t = 1/0.32 - 0.197 = 2.93 in/lbf exceeds the ~1.1 in/lbf "
                   "at which the H loop through the tool's inertial force in the sensor goes unstable: the "
                   "tangential axis oscillates and drags the normal force",
    "fig16_other_axis": "same tangential instability (H_t = 2.93 in/lbf)",
    "fig17_force": "same tangential instability (H_t = 2.93 in/lbf)",
    "fig17_other_axis": "same tangential instability (H_t = 2.93 in/lbf)",
    "eq14_sufficient_t": "(14) (G ~ 1) exceeds the exact sampled-loop boundary against walls >= 1e5 N/m "
                         "(up to 2.2x at 3e5 N/m)",
    "eq14_sufficient_n": "(14) exceeds the exact sampled-loop boundary against walls >= 1e5 N/m "
                         "(up to 1.9x at 3e5 N/m)",
    "paper_h_stiff_wall_t": "H_t = 0.194 in/lbf lies above the exact bound 0.163 in/lbf against 1e5 N/m "
                            "(1 ms sampling, 100 Hz force filter, tool inertia in the sensor)",
    "eq14_vs_simulated_t": "(14) exceeds the simulated boundary against stiff walls",
    "eq14_vs_simulated_n": "(14) exceeds the simulated boundary against stiff walls",
}


def _param(claim):
    marks = [pytest.mark.slow] if claim.slow else []
    if claim.id in KNOWN_NON_REPRODUCTIONS:
        marks.append(pytest.mark.xfail(strict=True, reason=KNOWN_NON_REPRODUCTIONS[claim.id]))
    return pytest.param(claim, id=claim.id, marks=marks)


def test_known_non_reproductions_name_existing_claims():
    assert set(KNOWN_NON_REPRODUCTIONS) <= set(F.CLAIMS_BY_ID)


@pytest.mark.parametrize("claim", [_param(c) for c in F.CLAIMS])
def test_claim(claim):
    row = claim(DEFAULT_PARAMS)
    assert row.kind in (F.REPRODUCED, F.DESIGN_INPUT)
    assert row.paper and row.simulated and row.tolerance
    assert row.verdict, f"{row.claim}: paper {row.paper}, simulated {row.simulated}, tolerance {row.tolerance}"


def test_sh_reading_scorecard_counts_printed_numbers_kept():
    # params.py docstring: of ten printed numbers, printed_axes keeps 6 and sum_consistent 4
    cards = {r: F.sh_reading_scorecard(r) for r in SH_READINGS}
    assert {r: sum(c.values()) for r, c in cards.items()} == {"printed_axes": 6, "sum_consistent": 4}
    assert all(len(c) == 10 for c in cards.values())
    assert [k for k, v in cards["printed_axes"].items() if not v] == [
        "(S+H)_n", "(S+H)_t", "15 Hz G bandwidth, t", "Kt (Fig. 17)"]
    # the default is the reading that keeps more
    assert DEFAULT_PARAMS.sh_reading == max(cards, key=lambda r: sum(cards[r].values()))


@pytest.mark.parametrize("reading,axis,expected", [("printed_axes", 1, 2.0), ("sum_consistent", 1, 2.0)])
def test_fig16_force_with_a_stable_tangential_h(reading, axis, expected):
    # Fig. 16's normal loop alone: with the paper's VI-B1 tangential H instead of the Fig. 17 one, the
    # end effector moved 0.5 in beyond the edge settles at 2.0 lbf within 10 % in both readings
    p = RccParams(sh_reading=reading)
    out = F.edge_run(p, axis, other_h=p.paper_tangential_compensator)
    assert not out["diverged"]
    assert out["final"] / LBF == pytest.approx(expected, rel=0.10)
    assert out["ripple"] / LBF < 0.05 * expected
