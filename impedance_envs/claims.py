"""The claims mechanism of both papers' paper-vs-simulation tables.

Each device has its claim functions and its ``CLAIMS`` tuple of :class:`Claim` (:mod:`impedance_envs.gripper.claims`
for Brown 1985, :mod:`impedance_envs.rcc.figures` for Kazerooni 1988), each function returning one
:class:`ClaimRow`; a known non-reproduction carries its reason in :attr:`Claim.xfail`. The reproduction scripts
compute the rows with :func:`claim_rows` and write them with :func:`write_table` (the same columns, summary line,
known non-reproductions section and JSON shape for both papers, plus each paper's own sections), and the
reproduction tests parametrize over the same ``CLAIMS`` with :func:`pytest_params` and assert each verdict.

``kind`` is ``"reproduced"`` when the simulated value emerges from simulating the paper's hardware, and
``"design input"`` when it restates an input of the model (arithmetic on the paper's constants, or a setting
chosen to match the paper); design-input rows are shown but not counted as reproductions.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

REPRODUCED = "reproduced"
DESIGN_INPUT = "design input"


@dataclass(frozen=True)
class ClaimRow:
    """One row of the paper-vs-simulation table."""

    claim: str
    paper: str
    simulated: str
    tolerance: str
    """The tolerance and why it is that size."""
    verdict: bool
    kind: str
    """:data:`REPRODUCED` or :data:`DESIGN_INPUT`."""
    source: str

    def __post_init__(self) -> None:
        if self.kind not in (REPRODUCED, DESIGN_INPUT):
            raise ValueError(f"ClaimRow.kind must be {REPRODUCED!r} or {DESIGN_INPUT!r}, got {self.kind!r}")
        object.__setattr__(self, "verdict", bool(self.verdict))  # numpy bools -> bool (JSON)

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Claim:
    """One claim of a paper: its id, the function that checks it and the keyword arguments bound to it.

    ``claim(*args)`` calls ``fn(*args, **kwargs)``: the caller passes the device's parameters, if the
    functions take any (the RCC's take an :class:`~impedance_envs.rcc.params.RccParams`, the gripper's
    none); ``kwargs`` picks the variant of a shared function (e.g. ``{"axis": 0}``). ``slow``: tens of
    seconds or more of simulation (tests: ``-m slow``; the scripts' ``--quick`` leaves it out). ``xfail``:
    why the row is a known non-reproduction (None: it is expected to pass)."""

    id: str
    fn: Callable[..., ClaimRow]
    kwargs: Mapping[str, Any] = field(default_factory=dict, hash=False)
    slow: bool = False
    xfail: str | None = None

    def __call__(self, *args: Any) -> ClaimRow:
        return self.fn(*args, **self.kwargs)


def claims_by_id(claims: Sequence[Claim]) -> dict[str, Claim]:
    """``{id: claim}``; a repeated id raises ValueError."""
    out: dict[str, Claim] = {}
    for c in claims:
        if c.id in out:
            raise ValueError(f"Claim.id {c.id!r} appears twice")
        out[c.id] = c
    return out


Rows = list[tuple[Claim, ClaimRow]]


def claim_rows(claims: Sequence[Claim], *args: Any, include_slow: bool = True) -> Rows:
    """(claim, row) for every claim (the slow ones only with ``include_slow``); ``args`` go to each claim."""
    return [(c, c(*args)) for c in claims if include_slow or not c.slow]


def summary(rows: Rows) -> dict:
    """Counts of the table: reproduced rows passing / all reproduced, design-input rows passing, and the ids
    of the known non-reproductions (xfail) and of unexpected results (a failing row not marked xfail, or a
    passing row marked xfail)."""
    rep = [r for _, r in rows if r.kind == REPRODUCED]
    des = [r for _, r in rows if r.kind == DESIGN_INPUT]
    return dict(reproduced_pass=sum(r.verdict for r in rep), reproduced=len(rep),
                design_input_pass=sum(r.verdict for r in des), design_input=len(des),
                xfail=[c.id for c, r in rows if c.xfail and not r.verdict],
                unexpected=[c.id for c, r in rows if bool(c.xfail) == r.verdict])


def pytest_params(claims: Sequence[Claim]) -> list:
    """One ``pytest.param`` per claim, the way both reproduction tests parametrize: id the claim's id,
    marked ``slow`` if it is, and a known non-reproduction a strict xfail with the claim's reason (a row
    that starts to pass fails the suite as XPASS(strict)). pytest is imported only here."""
    import pytest

    def param(c: Claim):
        marks = [pytest.mark.slow] if c.slow else []
        if c.xfail:
            marks.append(pytest.mark.xfail(strict=True, reason=c.xfail))
        return pytest.param(c, id=c.id, marks=marks)

    return [param(c) for c in claims]


# ----------------------------------------------------------------------------------------------------------
# The table: table.md and table.json, one format for both papers
# ----------------------------------------------------------------------------------------------------------

#: The columns of table.md: the claim's id, then the :class:`ClaimRow` fields, then the result.
COLUMNS = ("id", "source", "claim", "paper", "simulated", "tolerance (why)", "kind", "result")


def _cell(x: Any) -> str:
    return str(x).replace("|", "\\|")


def result(row: ClaimRow) -> str:
    """``"pass"`` or ``"FAIL"``."""
    return "pass" if row.verdict else "FAIL"


def markdown_rows(rows: Rows) -> list[str]:
    """The Markdown table of the rows (:data:`COLUMNS`); a failing xfail row reads ``FAIL (known: xfail)``."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for c, r in rows:
        res = result(r) + (" (known: xfail)" if c.xfail and not r.verdict else "")
        cells = (c.id, r.source, r.claim, r.paper, r.simulated, r.tolerance, r.kind, res)
        lines.append("| " + " | ".join(_cell(x) for x in cells) + " |")
    return lines


def summary_line(summ: dict, skipped: Sequence[str] = (), note: str = "") -> str:
    """The one-line count under the table (:func:`summary`), the slow rows not run, then ``note``."""
    text = (f"Reproduced claims passing: {summ['reproduced_pass']}/{summ['reproduced']}; design-input rows "
            f"passing: {summ['design_input_pass']}/{summ['design_input']} (not counted); known "
            f"non-reproductions (xfail): {', '.join(summ['xfail']) or 'none'}; unexpected results: "
            f"{', '.join(summ['unexpected']) or 'none'}")
    if skipped:
        text += f"; slow rows not run (--quick): {', '.join(skipped)}"
    return text + (f". {note}" if note else ".")


def known_non_reproductions(rows: Rows) -> list[str]:
    """The section listing each failing xfail row with its reason."""
    lines = ["## Known non-reproductions", ""]
    known = [f"- `{c.id}`: {c.xfail}" for c, r in rows if c.xfail and not r.verdict]
    return lines + (known or ["none"])


def table_json(rows: Rows, meta: dict) -> dict:
    """``{"meta": meta, "rows": [{id, ClaimRow fields, result, xfail}, ...]}``."""
    return dict(meta=meta, rows=[dict(id=c.id, **r.as_dict(), result=result(r), xfail=c.xfail) for c, r in rows])


def write_table(out: Path, rows: Rows, meta: dict, *, skipped: Sequence[str] = (), note: str = "",
                preamble: Sequence[str] = (), sections: Sequence[str] = ()) -> str:
    """Write ``out/table.md`` and ``out/table.json``; return the Markdown text.

    table.md: the ``preamble`` lines, the table of :func:`markdown_rows`, the :func:`summary_line` (with the
    ids of the slow claims ``skipped`` and the ``note``), the :func:`known_non_reproductions` section, then
    the paper's own ``sections`` (Markdown lines: the hook for what only one paper has, such as a study's
    table or the list of figures). table.json: :func:`table_json`, with ``meta`` extended by ``summary`` and
    ``skipped_slow``."""
    summ = summary(rows)
    lines = [*preamble, *([""] if preamble else []), *markdown_rows(rows), "", summary_line(summ, skipped, note),
             "", *known_non_reproductions(rows), *([""] if sections else []), *sections]
    text = "\n".join(lines) + "\n"
    (out / "table.md").write_text(text)
    full_meta = dict(meta, summary=summ, skipped_slow=list(skipped))
    (out / "table.json").write_text(json.dumps(table_json(rows, full_meta), indent=1))
    return text
