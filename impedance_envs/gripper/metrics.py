"""Measures of a gripper run used by the paper's figures, the tests and the environments.

Brown (1985) Sec. IV takes "the ratio of peak impact force applied by the first contact between a gripper
finger and the ball with and without acceleration feedback" as the measure of acceleration feedback.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FirstImpact:
    side: int  #: 0 left finger, 1 right finger (the one that touched first)
    time: float  #: time of first contact [s]
    peak: float  #: peak force of that first contact, until it first separates [N]


def first_impact(time: np.ndarray, contact_force: np.ndarray) -> FirstImpact | None:
    """The first contact of either finger with the ball and its peak force (Sec. IV, Figs. 6-7).

    The first contact lasts from the first sample with force > 0 on that finger to the first sample after
    it with force == 0 (the finger bounces off), or to the end of the record if it never separates."""
    touching = contact_force > 0.0
    starts = [int(np.argmax(touching[:, s])) if touching[:, s].any() else None for s in range(2)]
    if starts[0] is None and starts[1] is None:
        return None
    side = min((s for s in range(2) if starts[s] is not None), key=lambda s: starts[s])
    i0 = starts[side]
    off = np.flatnonzero(~touching[i0:, side])
    i1 = i0 + int(off[0]) if off.size else len(time)
    return FirstImpact(side=side, time=float(time[i0]), peak=float(contact_force[i0:i1, side].max()))


def settle_time(time: np.ndarray, signal: np.ndarray, target: float, tolerance: float) -> float:
    """First time after which ``signal`` stays within ``tolerance`` of ``target`` to the end (inf if never)."""
    outside = np.abs(signal - target) > tolerance
    if not outside.any():
        return float(time[0])
    last = int(np.flatnonzero(outside)[-1])
    if last == len(time) - 1:
        return float("inf")
    return float(time[last + 1])
