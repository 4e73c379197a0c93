"""The claims mechanism shared by both papers (impedance_envs.claims): calling a claim with its bound
keyword arguments, the summary counts, the table writer's Markdown and JSON, and the test parametrization."""

from __future__ import annotations

import json

import pytest

from impedance_envs.claims import (
    COLUMNS,
    DESIGN_INPUT,
    REPRODUCED,
    Claim,
    ClaimRow,
    claim_rows,
    claims_by_id,
    pytest_params,
    summary,
    write_table,
)

OK = ClaimRow("c", "p", "s", "t", True, REPRODUCED, "x")
BAD = ClaimRow("c", "p", "s", "t", False, REPRODUCED, "x")
DESIGN = ClaimRow("c", "p", "s", "t", False, DESIGN_INPUT, "x")
ROWS = [(Claim("a", lambda: OK), OK), (Claim("b", lambda: BAD, xfail="known"), BAD),
        (Claim("c", lambda: BAD), BAD), (Claim("d", lambda: OK, xfail="known"), OK),
        (Claim("e", lambda: DESIGN), DESIGN)]


def test_rows_reject_a_bad_kind():
    with pytest.raises(ValueError, match="kind"):
        ClaimRow("c", "p", "s", "t", True, "reproduced-ish", "Sec. IV")


def test_claim_passes_the_device_args_then_its_bound_keywords():
    def fn(p, axis=1):
        return ClaimRow(f"{p}/{axis}", "p", "s", "t", axis == 0, REPRODUCED, "x")

    c = Claim("fn_t", fn, {"axis": 0}, slow=True)
    assert c("P").claim == "P/0" and Claim("fn_n", fn)("P").claim == "P/1"
    rows = claim_rows([c, Claim("fn_n", fn)], "Q", include_slow=False)
    assert [(k.id, r.claim) for k, r in rows] == [("fn_n", "Q/1")]


def test_claims_by_id_rejects_a_repeated_id():
    with pytest.raises(ValueError, match="'a' appears twice"):
        claims_by_id([Claim("a", lambda: OK), Claim("a", lambda: OK)])


def test_summary_counts_xfails_and_unexpected_results():
    s = summary(ROWS)
    assert (s["reproduced_pass"], s["reproduced"], s["design_input_pass"], s["design_input"]) == (2, 4, 0, 1)
    assert s["xfail"] == ["b"] and s["unexpected"] == ["c", "d", "e"]


def test_write_table_markdown_and_json(tmp_path):
    text = write_table(tmp_path, ROWS, {"command": "cmd"}, skipped=["slow_one"], note="3 s",
                       preamble=["Reading: x."], sections=["## Extra", "", "- more"])
    assert text == (tmp_path / "table.md").read_text()
    lines = text.splitlines()
    assert lines[0] == "Reading: x." and lines[2] == "| " + " | ".join(COLUMNS) + " |"
    assert lines[4] == "| a | x | c | p | s | t | reproduced | pass |"
    assert lines[5].endswith("| FAIL (known: xfail) |") and lines[7].endswith("| pass |")
    assert ("Reproduced claims passing: 2/4; design-input rows passing: 0/1 (not counted); known "
            "non-reproductions (xfail): b; unexpected results: c, d, e; slow rows not run (--quick): slow_one. "
            "3 s") in lines
    i = lines.index("## Known non-reproductions")
    assert lines[i + 2] == "- `b`: known" and lines[-3:] == ["## Extra", "", "- more"]
    table = json.loads((tmp_path / "table.json").read_text())
    assert table["meta"]["command"] == "cmd" and table["meta"]["skipped_slow"] == ["slow_one"]
    assert table["meta"]["summary"] == summary(ROWS)
    assert table["rows"][1] == dict(id="b", **BAD.as_dict(), result="FAIL", xfail="known")
    assert [r["id"] for r in table["rows"]] == list("abcde")


def test_pytest_params_mark_slow_and_strict_xfail():
    p = pytest_params([Claim("a", lambda: OK), Claim("b", lambda: BAD, slow=True, xfail="why")])
    assert [x.id for x in p] == ["a", "b"] and list(p[0].marks) == []
    names = {m.name: m for m in p[1].marks}
    assert set(names) == {"slow", "xfail"}
    assert names["xfail"].kwargs == {"strict": True, "reason": "why"}
