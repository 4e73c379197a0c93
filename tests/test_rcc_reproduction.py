"""The paper-vs-simulation claims of Kazerooni (1988): every row of the reproduction table, computed by
the same claim functions the script calls (impedance_envs.rcc.figures.CLAIMS), default parameters.

A row's verdict is asserted; the known non-reproductions (``Claim.xfail`` in ``figures.CLAIMS``) are strict
xfails with the claim's reason (``impedance_envs.claims.pytest_params``, as in the gripper's test), so a row
that starts to pass (or a passing row that starts to fail) fails the suite. Slow rows run under ``-m slow``."""

import pytest

from impedance_envs.claims import DESIGN_INPUT, REPRODUCED, Claim, pytest_params
from impedance_envs.rcc import figures as F
from impedance_envs.rcc.params import DEFAULT_PARAMS, LBF, SH_READINGS, RccParams

@pytest.mark.parametrize("claim", pytest_params(F.CLAIMS))
def test_claim(claim: Claim):
    row = claim(DEFAULT_PARAMS)
    assert row.kind in (REPRODUCED, DESIGN_INPUT)
    assert row.paper and row.simulated and row.tolerance
    assert row.verdict, f"{claim.id}: {row.claim}: simulated {row.simulated}, tolerance {row.tolerance}"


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
