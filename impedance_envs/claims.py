"""The row type of both papers' paper-vs-simulation tables.

Each device has its claim functions (:mod:`impedance_envs.gripper.claims` for Brown 1985,
:mod:`impedance_envs.rcc.figures` for Kazerooni 1988), each returning one :class:`ClaimRow`; the reproduction
scripts write the rows, and the reproduction tests parametrize over the same functions and assert each verdict.

``kind`` is ``"reproduced"`` when the simulated value emerges from simulating the paper's hardware, and
``"design input"`` when it restates an input of the model (arithmetic on the paper's constants, or a setting
chosen to match the paper); design-input rows are shown but not counted as reproductions.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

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
