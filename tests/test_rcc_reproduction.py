"""End-to-end smoke run of eval/reproduce_kazerooni1988.py --quick: every figure is written and every
claim of the paper-vs-sim table passes."""

import json
import sys

from eval import reproduce_kazerooni1988 as R


def test_quick_reproduction_writes_figures_and_passing_table(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["reproduce_kazerooni1988", "--quick", "--out", str(tmp_path)])
    R.main()
    for name in ("fig09_manipulability", "eq3_straight_line", "fig12_position_G", "fig14_sensitivity_S",
                 "fig15_admittance", "fig16_17_contact_forces", "fig18_uncoupled_motion", "stability_sweep",
                 "fig06_frequency_shaping", "deburr_pass"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
    rows = json.loads((tmp_path / "table.json").read_text())
    assert len(rows) >= 25
    assert [r["claim"] for r in rows if not r["pass"]] == []
