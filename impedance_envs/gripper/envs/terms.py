"""Reward terms, caps and the chatter metric shared by the gripper tasks.

The task modules' compiled reward helpers (``grasp.reward``, ``transport.reward``, ``position.reward``) build
their terms from these, so a term two tasks share is written once. Per-step terms carry ``inv_n`` = 1/n
(n = steps of the episode), so that their episode sums are episode means.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from impedance_envs.gripper.layout import H

#: Relative force (and position) errors are clipped to this in the reward and the metrics; diverged = the cap.
FORCE_ERROR_CAP = 2.0
#: |ball position| / centring scale is clipped to this in the reward.
CENTERING_CAP = 5.0
#: Gear chatter metrics [switches/s] are clipped to this (above any baseline's: 120-370 /s); diverged = the cap.
CHATTER_CAP = 1000.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def grip_force_term(w, fl, fr, target, inv_n):
    """-w * min(|F - F_target| / F_target, FORCE_ERROR_CAP) / n, F the mean of the two contact forces."""
    return -w * min(abs(0.5 * (fl + fr) - target) / target, FORCE_ERROR_CAP) * inv_n


@nb.njit(cache=True, inline="always", error_model="numpy")
def centering_term(w, xb, scale, inv_n):
    """-w * min(|ball position| / scale, CENTERING_CAP) / n."""
    return -w * min(abs(xb) / scale, CENTERING_CAP) * inv_n


@nb.njit(cache=True, inline="always", error_model="numpy")
def chatter_term(w, switches):
    """-w * gear-face switches in the step."""
    return -w * switches


def holding_chatter(hist: np.ndarray) -> float:
    """Gear-face switches per second over the steps in which both fingers touch the object (clipped to
    ``CHATTER_CAP``)."""
    held = (hist[1:, H.FL] > 0) & (hist[1:, H.FR] > 0)
    if not held.any():
        return 0.0
    dt = float(np.diff(hist[:, H.TIME])[0])
    return min(float(hist[1:, H.SWITCHES][held].sum() / (held.sum() * dt)), CHATTER_CAP)
