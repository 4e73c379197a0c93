"""Claims of Brown (1985), Secs. II, IV, V, checked against the simulator.

One test per row of :data:`impedance_envs.gripper.claims.CLAIMS`, the same functions
``python -m eval.reproduce_brown1985`` writes the table from: the test asserts the row's verdict. Each row
carries its tolerance and the reason for it (the paper's precision or the model's sensitivity). Known
non-reproductions are strict xfails with the reason from the claim (``impedance_envs.claims.pytest_params``, as
in the RCC's test), so a row that starts failing fails the
suite and a known failure that starts passing is reported (XPASS(strict) fails too). The experiments are
cached per process (``claims`` module), so the rows share one computation; the Fig. 7 rows (a sweep over
15 gains x 7 start positions) are under ``-m slow``. A strict xfail only notices a row that starts to pass;
the model's own Fig. 5 numbers (first impacts 36.8 N and 24.7 N) are pinned in ``tests/test_gripper_core.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from impedance_envs.claims import DESIGN_INPUT, REPRODUCED, Claim, pytest_params
from impedance_envs.gripper import GripperParams
from impedance_envs.gripper import claims as K
from impedance_envs.gripper import figures as F
from impedance_envs.gripper.metrics import first_impact


@pytest.mark.parametrize("claim", pytest_params(K.CLAIMS))
def test_claim(claim: Claim):
    row = claim()
    assert row.kind in (REPRODUCED, DESIGN_INPUT)
    assert row.paper and row.simulated and row.tolerance
    assert row.verdict, f"{claim.id}: {row.claim}: simulated {row.simulated}, tolerance {row.tolerance}"


# ---------------------------------------------------------------------------------------------------------
# measures (checked on analytic signals so the claims rest on correct yardsticks), and numbers beside the rows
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


def test_fig5_static_grip_and_first_contact_side():
    a, b = K.traj("fig5a"), K.traj("fig5b")
    # static grip = servo stiffness x (distance from command to contact): 2753 N/m x ~7.85 mm = 21.6 N (Sec. II)
    assert F.static_grip(a) == pytest.approx(500 * GripperParams().force_per_amp * 7.84e-3, rel=0.02)
    # the ball sits 1 cm toward the right finger, which touches first in both runs
    assert first_impact(a.time, a.contact_force).side == first_impact(b.time, b.contact_force).side == 1


def test_sampling_1khz_loses_the_benefit_and_ripple_falls_with_rate():
    s = K.sampling()
    assert s.impact_change[0] > 0.15  # 1 kHz: first impact > 15 % above analog (simulated +23 %)
    assert np.all(np.diff(s.relative_ripple) < 0)  # ZOH delay T/2 shrinks with the rate


def test_first_contact_touchdown_speed_is_the_finger_speed_at_contact():
    # Fig. 5a's gains closing from fully open, recorded every 5 us step (figures.SWEEP_STEP), against the Fig. 5a
    # page run (same step, coarser record): the same first-impact peak and the same finger speed at the first
    # sample in contact, within 1 % (one record interval of the page run moves the contact by < 1 %)
    g = F.Gains(b=F.PAPER_B, c=F.PAPER_C)
    peak, v = F.first_contact(g, F.PAPER_BALL, 0.08)
    tr = K.traj("fig5a")
    fa = first_impact(tr.time, tr.contact_force)
    assert peak == pytest.approx(fa.peak, rel=0.01)
    i0 = int(np.searchsorted(tr.time, fa.time))
    assert v == pytest.approx(abs(tr.finger_velocity[i0, fa.side]), rel=0.01)


def test_start_offsets_are_seeded_and_bounded():
    o = F.start_offsets()
    assert o.shape == (F.START_SAMPLES + 1, 2) and np.all(o[0] == 0.0)
    assert np.all(np.abs(o) <= F.START_SPREAD)
    np.testing.assert_array_equal(o, F.start_offsets())


@pytest.mark.slow
def test_reproduction_script_writes_pages_and_table(tmp_path):
    # slow: recomputes every claim in a subprocess (the rows themselves are tested above)
    import json
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    subprocess.run([sys.executable, "-m", "eval.reproduce_brown1985", "--out", str(tmp_path), "--quick"],
                   cwd=root, check=True, capture_output=True)
    for key in ("fig4a", "fig4b", "fig5a", "fig5b", "fig6a", "fig6b", "fig8", "fig9", "fig10",
                "sampling", "sec5_acceleration", "stability_map"):
        assert (tmp_path / f"{key}.png").stat().st_size > 10_000  # a drawn page, not an empty canvas
    table = json.loads((tmp_path / "table.json").read_text())
    ids = [r["id"] for r in table["rows"]]
    assert ids == [c.id for c in K.CLAIMS if not c.slow]
    assert table["meta"]["summary"]["unexpected"] == []
    text = (tmp_path / "table.md").read_text()
    assert "| id | source | claim |" in text and "## Known non-reproductions" in text and "## Figures" in text
