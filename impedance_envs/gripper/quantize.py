"""The DAC and MDAC grids of Brown (1985) Sec. II, once: used by ``Gains.quantized`` /
``GripperParams.quantize_command`` and by the compiled env step."""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True)
def mdac_round(v: float, full_scale: float, levels: float, signed: bool) -> float:
    """A gain on an MDAC of ``levels`` steps over [0, full_scale] (or [-full_scale, full_scale] if ``signed``):
    clipped to the range, rounded to the nearest step (half to even, as numpy)."""
    lo = -full_scale if signed else 0.0
    if v < lo:
        v = lo
    elif v > full_scale:
        v = full_scale
    step = full_scale / levels
    return np.round(v / step) * step


@nb.njit(cache=True)
def dac_round(u: float, lsb: float) -> float:
    """A position command on the command DAC grid of step ``lsb`` [m]."""
    return np.round(u / lsb) * lsb
