"""The environments the tool of the active RCC meets (the E of Fig. 11, Kazerooni 1988): the force law
of the world on the tool, evaluated by :class:`~impedance_envs.rcc.sim.RccSim` once per physics step.

* :class:`Environment` -- the interface (and free space: no force).
* :class:`SpringWall` -- a flat stiff surface (Figs. 8, 16-17), its law :func:`_wall_force`.
* :class:`~impedance_envs.rcc.deburr.DeburrProcess` -- the grinding process (in ``deburr.py``).

The laws of :class:`SpringWall` and the deburring process are compiled functions on packed arrays, so
the simulator's compiled loop (:func:`~impedance_envs.rcc.sim._periods_kernel`) evaluates the same
implementation as their Python ``force`` methods; any other subclass runs in the Python loop.
"""

from __future__ import annotations

import math

import numba
import numpy as np


class Environment:
    """Force law of the world on the tool. ``force(x, y, vx, vy, t)`` gets the endpoint position and
    velocity (Xt, Xn) [m, m/s] relative to the nominal endpoint and the time [s]; returns the force ON
    THE TOOL (world x, y) [N]. Called once per physics step, so it may integrate its own state.
    ``faulted`` True stops the simulator's multi-period run (:meth:`~impedance_envs.rcc.sim.RccSim.run`)
    after the period in which it was set."""

    faulted = False

    def reset(self) -> None:
        pass

    def force(self, x: float, y: float, vx: float, vy: float, t: float) -> tuple[float, float]:
        return 0.0, 0.0


# the packed parameters of _wall_force
W_STIFFNESS, W_POSITION, W_AXIS, W_SIDE, W_DAMPING, N_WALL = range(6)


@numba.njit(cache=True)
def _wall_force(p, x, y, vx, vy):  # pragma: no cover
    """Force on the tool of the unilateral spring wall packed in ``p`` (:class:`SpringWall`)."""
    s = p[W_SIDE]
    axis = p[W_AXIS] != 0.0
    pen = s * ((y if axis else x) - p[W_POSITION])
    if pen <= 0.0:
        return 0.0, 0.0
    f = p[W_STIFFNESS] * pen + p[W_DAMPING] * s * (vy if axis else vx)
    f = -s * max(f, 0.0)
    return (0.0, f) if axis else (f, 0.0)


class SpringWall(Environment):
    """A stiff flat surface, the E of Fig. 11: a unilateral spring of stiffness E [N/m] (and optional
    damping [N s/m]) whose face is at ``position`` along ``axis`` (0 = Xt, 1 = Xn), the tool pressing
    towards +axis when ``side`` = +1. Figs. 8, 16-17: the edge of a part. The parameters live in one
    packed array (``_p``) read by the compiled law :func:`_wall_force`."""

    def __init__(self, stiffness: float, position: float, axis: int = 1, side: int = 1,
                 damping: float = 0.0):
        if not (math.isfinite(stiffness) and stiffness > 0):
            raise ValueError(f"stiffness must be finite and positive, got {stiffness!r}")
        if axis not in (0, 1) or side not in (-1, 1):
            raise ValueError(f"axis must be 0 or 1 and side +-1, got axis={axis!r}, side={side!r}")
        self._p = np.zeros(N_WALL)
        self._p[W_AXIS], self._p[W_SIDE] = axis, side
        self.stiffness, self.position, self.damping = stiffness, position, damping

    stiffness = property(lambda self: float(self._p[W_STIFFNESS]),
                         lambda self, v: self._p.__setitem__(W_STIFFNESS, v), doc="E [N/m]")
    position = property(lambda self: float(self._p[W_POSITION]),
                        lambda self, v: self._p.__setitem__(W_POSITION, v), doc="face position [m]")
    damping = property(lambda self: float(self._p[W_DAMPING]),
                       lambda self, v: self._p.__setitem__(W_DAMPING, v), doc="damping [N s/m]")
    axis = property(lambda self: int(self._p[W_AXIS]), doc="0 = Xt, 1 = Xn")
    side = property(lambda self: int(self._p[W_SIDE]), doc="+1: the tool presses towards +axis")

    def force(self, x, y, vx, vy, t):
        return _wall_force(self._p, x, y, vx, vy)
