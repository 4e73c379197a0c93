"""The paper's analog controller and its C routines (Brown 1985, Secs. II, IV, V).

The analog feedback of Fig. 2 itself is part of the state equation (App. B dy[16], dy[17] in
:mod:`impedance_envs.gripper.dynamics`); its gains a-f are :class:`~impedance_envs.gripper.params.Gains`,
optionally rounded to the 8-bit MDAC grid (``Gains.quantized``). This module holds what the SUN computer did
around it (Sec. V): the critical-damping rule (29), command inputs (step, 50 ms exponential, slow incremental
open/close), "move finger" with a high velocity gain for the first 50 ms only, and closing on an object with a
given compliance and grip force. A :class:`Supervisor` is called every ``period`` by
:func:`~impedance_envs.gripper.simulate` (argument ``supervisor``) with what the hardware measures, and returns
the commands and gains for the next period. The close-to-force schedule itself is the compiled
``close_to_force_step``, which :class:`CloseToForce` and the gripper environments' agent step both call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numba as nb
import numpy as np

from impedance_envs.gripper.layout import CF, CS, SLOT, pack
from impedance_envs.gripper.params import FULLY_OPEN, Gains, GripperParams, critical_velocity_gain

#: Sec. IV: "the 50-ms exponential appeared to yield the best overall results".
EXPONENTIAL_TAU = 0.05
#: Sec. V: "the dynamic response of the finger is not affected if the high-velocity gain is present for only
#: about 50 ms after the 'move finger' command is initiated".
HIGH_VELOCITY_TIME = 0.05
#: Fig. 5b: a = -0.11 A s^2/m ("effective mass to about 5 percent", Sec. IV).
PAPER_ACCELERATION_GAIN = -0.11
#: Fig. 5: c = 500 A/m (about 2750 N/m), critically damped by b = 14.95 A s/m.
PAPER_POSITION_GAIN = 500.0


@dataclass(frozen=True)
class Measurement:
    """What the controller senses at time ``t`` (Sec. II: position sensor and its RC differentiators; the
    drivers' current monitors)."""

    t: float
    position: np.ndarray  #: measured finger positions (left, right) [m], with sensor noise
    velocity: np.ndarray  #: velocity estimates, RC differentiator outputs [m/s]
    current: np.ndarray  #: armature currents [A]


def exponential_reference(start: tuple[float, float], target: tuple[float, float], tau: float = EXPONENTIAL_TAU,
                          t0: float = 0.0):
    """Exponential command input (Sec. IV, Fig. 8): u(t) = target + (start - target)*exp(-(t - t0)/tau)."""
    if not tau > 0:
        raise ValueError(f"tau must be > 0, got {tau!r}")
    s = np.asarray(start, dtype=float)
    g = np.asarray(target, dtype=float)

    def reference(t: float) -> tuple[float, float]:
        if t < t0:
            return float(s[0]), float(s[1])
        w = math.exp(-(t - t0) / tau)
        return float(g[0] + (s[0] - g[0]) * w), float(g[1] + (s[1] - g[1]) * w)

    return reference


def incremental_reference(start: tuple[float, float], target: tuple[float, float], increment: float = 40e-6,
                          interval: float = 1e-3, t0: float = 0.0):
    """Slow open/close (Sec. V): step the command toward ``target`` by ``increment`` (default one 10-bit DAC
    count, about 40 um) every ``interval`` seconds."""
    if not increment > 0 or not interval > 0:
        raise ValueError("increment and interval must be > 0")
    s = np.asarray(start, dtype=float)
    g = np.asarray(target, dtype=float)

    def reference(t: float) -> tuple[float, float]:
        n = max(0.0, math.floor((t - t0) / interval) + 1) if t >= t0 else 0.0
        d = g - s
        moved = np.sign(d) * np.minimum(np.abs(d), n * increment)
        return float(s[0] + moved[0]), float(s[1] + moved[1])

    return reference


def critical_gains(c: float, a: float = 0.0, params: GripperParams = GripperParams(),
                   include_mass_change: bool = False, **common_mode) -> Gains:
    """Gains with position gain ``c`` critically damped by eq. (29); ``a`` acceleration feedback (the paper keeps
    b from (29) at a = 0 also with acceleration feedback, Fig. 5b; ``include_mass_change`` uses the reduced mass).
    ``common_mode`` may give d, e, f."""
    b = critical_velocity_gain(c, params, a if include_mass_change else 0.0)
    return Gains(a=a, b=b, c=c, **common_mode)


def move_finger_gains(gains: Gains, t0: float = 0.0, high_time: float = HIGH_VELOCITY_TIME,
                      hold_velocity_gain: float | None = None):
    """"Move finger" (Sec. V): the full (critical) velocity gain for ``high_time`` after the move starts at
    ``t0``, then ``hold_velocity_gain`` (default b/4, statically stable and quiet under sensor noise)."""
    b_low = gains.b / 4.0 if hold_velocity_gain is None else hold_velocity_gain
    low = replace(gains, b=b_low)

    def schedule(t: float) -> Gains:
        return gains if t - t0 < high_time else low

    return schedule


class Supervisor:
    """A controller called every ``period`` with a :class:`Measurement`; returns ((u1, u2), Gains)."""

    period: float = 1e-3

    def reset(self, measurement: Measurement) -> None:  # pragma: no cover - interface
        pass

    def __call__(self, m: Measurement) -> tuple[tuple[float, float], Gains]:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass
class OpenLoop(Supervisor):
    """Fixed reference and gains schedule (the paper's Sec. IV runs): ``reference`` pair or t -> pair."""

    reference: object = (0.0, 0.0)
    gains: object = field(default_factory=Gains)
    period: float = 1e-3

    def __call__(self, m: Measurement):
        u = self.reference(m.t) if callable(self.reference) else self.reference
        g = self.gains(m.t) if callable(self.gains) else self.gains
        return (float(u[0]), float(u[1])), g


# --- Close-to-force schedule, compiled: one implementation for simulate(), the single and the batched envs ---
# Configuration vector of one supervised gripper (layout CF; rows of an (N, N_CTF_CONFIG) array in the batched
# envs) and its state vector (layout CS): closing start, move time, contact flags, command width.
N_CTF_CONFIG = len(CF)
N_CTF_STATE = len(CS)


@nb.njit(cache=True, error_model="numpy")
def close_to_force_reset(s, cfg, t, y1, y2):
    """Start a closing at time ``t`` from the measured positions (y1, y2): see :class:`CloseToForce`."""
    s[:] = 0.0
    s[CS.START1] = y1
    s[CS.START2] = y2
    s[CS.T0] = t
    s[CS.LAST_MOVE] = t
    s[CS.CENTER] = 0.5 * (cfg[CF.TARGET1] + cfg[CF.TARGET2])


@nb.njit(cache=True, error_model="numpy")
def close_to_force_hold(s, cfg, t, u1, u2, i1, i2):
    """Start in the holding phase (object already grasped, commands (u1, u2), armature currents (i1, i2) at
    rest): the force loop only."""
    s[:] = 0.0
    s[CS.START1] = u1
    s[CS.START2] = u2
    s[CS.T0] = t - 1e3
    s[CS.LAST_MOVE] = t - 1e3
    s[CS.IN1] = 1.0
    s[CS.IN2] = 1.0
    s[CS.HAS_WIDTH] = 1.0
    s[CS.WIDTH] = u2 - u1
    s[CS.CENTER] = 0.5 * (u1 + u2)
    s[CS.CUR1] = i1
    s[CS.CUR2] = i2


@nb.njit(cache=True, error_model="numpy")
def close_to_force_step(s, cfg, t, y1, y2, v1, v2, i1, i2, out):
    """One period of :class:`CloseToForce` on the measurement (positions y, velocity estimates v, armature
    currents i) at time t. Writes (u1, u2, a, b, c, d, e, f) into ``out`` and updates the state ``s``."""
    w = cfg[CF.FILTER_W]
    s[CS.VEL1] += w * (v1 - s[CS.VEL1])
    s[CS.VEL2] += w * (v2 - s[CS.VEL2])
    s[CS.CUR1] += w * (i1 - s[CS.CUR1])
    s[CS.CUR2] += w * (i2 - s[CS.CUR2])
    if abs(s[CS.VEL1]) > cfg[CF.MOVING_SPEED] or abs(s[CS.VEL2]) > cfg[CF.MOVING_SPEED]:
        s[CS.LAST_MOVE] = t
    if s[CS.HAS_WIDTH] == 0.0:
        # exponential closing toward the targets (Sec. IV, Fig. 8); tau <= 0 is a step
        tau = cfg[CF.TAU]
        wexp = 0.0
        if t < s[CS.T0]:
            wexp = 1.0
        elif tau > 0.0:
            wexp = math.exp(-(t - s[CS.T0]) / tau)
        u1 = cfg[CF.TARGET1] + (s[CS.START1] - cfg[CF.TARGET1]) * wexp
        u2 = cfg[CF.TARGET2] + (s[CS.START2] - cfg[CF.TARGET2]) * wexp
        if cfg[CF.FORCE_PHASE] > 0.0 and t - s[CS.T0] > 0.25 * tau:
            # a finger that has stopped short of its command is on the object (left closes toward +x)
            if abs(s[CS.VEL1]) < cfg[CF.CONTACT_SPEED] and (u1 - y1) > cfg[CF.CONTACT_ERROR]:
                s[CS.IN1] = 1.0
            if abs(s[CS.VEL2]) < cfg[CF.CONTACT_SPEED] and -(u2 - y2) > cfg[CF.CONTACT_ERROR]:
                s[CS.IN2] = 1.0
        if s[CS.IN1] > 0.0 and s[CS.IN2] > 0.0:
            s[CS.HAS_WIDTH] = 1.0
            s[CS.WIDTH] = u2 - u1
            s[CS.CENTER] = 0.5 * (u1 + u2)
    if s[CS.HAS_WIDTH] > 0.0:
        # squeeze force from the armature currents (Sec. II: static gear force = Km/rg * Ia), integral action
        kf = cfg[CF.KF]
        force = 0.5 * kf * (s[CS.CUR1] - s[CS.CUR2])
        s[CS.WIDTH] -= cfg[CF.FORCE_STEP] * (cfg[CF.GRIP] - force) / (cfg[CF.C] * kf)
        u1 = s[CS.CENTER] - 0.5 * s[CS.WIDTH]
        u2 = s[CS.CENTER] + 0.5 * s[CS.WIDTH]
    out[SLOT.U1] = u1
    out[SLOT.U2] = u2
    out[SLOT.A] = cfg[CF.A]
    out[SLOT.B] = cfg[CF.B_FULL] if t - s[CS.LAST_MOVE] < cfg[CF.HIGH] else cfg[CF.B_HOLD]
    out[SLOT.C] = cfg[CF.C]
    out[SLOT.D] = 0.0
    out[SLOT.E] = cfg[CF.E]
    out[SLOT.F] = cfg[CF.F]


@dataclass
class CloseToForce(Supervisor):
    """Close on an unknown object with a given compliance and grip force (Sec. V, last paragraph).

    The paper's best configuration (Secs. IV-V): position gain from the requested compliance, velocity gain
    for critical damping by (29), acceleration feedback ``acceleration_gain``, 50 ms exponential closing toward
    the centre, the high velocity gain only for the first 50 ms ("move finger"), then the applied force is
    increased to ``grip_force``: once both fingers have stopped short of their commands (contact), the command
    width closes until the servo force, estimated from the armature currents (F = Km/rg * Ia; Sec. II: the
    current's deviation from zero is proportional to the reactive force), reaches the target. The commands stay
    symmetric about the closing target, so the position servo centres the object there; common-mode gains e, f
    (Sec. II) optionally stiffen that. The high velocity gain is kept while a finger moves and for
    ``high_velocity_time`` after ("move finger", Sec. V), then lowered to avoid gear chatter.

    The paper describes the routine in one sentence ("The gripper is closed on the object and the applied
    force is increased to the specified amount") and gives no increment size or end condition; here the
    width is an integrator (``force_rate``) that runs for as long as the supervisor does, so it guarantees
    the mean of the measured force. Where the static grip rings or limit-cycles (acceleration feedback near
    its stability limit, :mod:`impedance_envs.gripper.linearize`) the instantaneous force ripples about it.

    The schedule itself is the compiled :func:`close_to_force_step` on the vectors :meth:`config` and
    ``state`` (layouts ``layout.CF``, ``layout.CS``), which the gripper environments run for a whole batch; this class
    is its :class:`Supervisor` front end for :func:`~impedance_envs.gripper.simulate`.
    """

    grip_force: float = 10.0  #: target grip force [N]
    stiffness: float = PAPER_POSITION_GAIN * 0.0446 / 0.0081  #: servo compliance^-1 [N/m] (c * Km/rg)
    acceleration_gain: float = PAPER_ACCELERATION_GAIN  #: a [A s^2/m]
    closing_tau: float = EXPONENTIAL_TAU  #: time constant of the closing exponential [s]
    high_velocity_time: float = HIGH_VELOCITY_TIME  #: [s]
    hold_velocity_fraction: float = 0.25  #: b after the first 50 ms, as a fraction of critical
    cm_velocity_gain: float = 0.0  #: e [A s/m]
    cm_position_gain: float = 0.0  #: f [A/m]
    moving_speed: float = 5e-3  #: a finger faster than this [m/s] is moving: keep the high velocity gain
    contact_speed: float = 2e-3  #: a finger slower than this [m/s] ...
    contact_error: float = 1e-3  #: ... and this far from its command [m] is on the object
    filter_tau: float = 0.01  #: low-pass of the velocity and current measurements [s]
    force_rate: float = 50.0  #: integral action of the force loop [1/s]
    close_target: tuple = (0.0, 0.0)  #: where the closing exponential heads (closed, centred)
    params: GripperParams = field(default_factory=GripperParams)
    period: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("grip_force", "stiffness", "closing_tau", "period", "force_rate", "filter_tau"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"CloseToForce.{name} must be a finite number > 0, got {v!r}")
        self.position_gain = self.stiffness / self.params.force_per_amp
        self.full = critical_gains(self.position_gain, self.acceleration_gain, self.params,
                                   e=self.cm_velocity_gain, f=self.cm_position_gain)
        self.hold = replace(self.full, b=self.full.b * self.hold_velocity_fraction)
        self.state = np.zeros(N_CTF_STATE)
        self._out = np.zeros(8)
        self._started = False

    def config(self, force_phase: bool = True, grip_force: float | None = None,
               close_target: tuple | None = None) -> np.ndarray:
        """The configuration vector (layout ``CF``) of :func:`close_to_force_step`; ``grip_force`` and
        ``close_target`` (default: this instance's) give an episode's own, which no derived gain depends on: the
        envs build one validated instance per task and call this at every reset (the caller validates them)."""
        target1, target2 = self.close_target if close_target is None else close_target
        grip = self.grip_force if grip_force is None else grip_force
        return pack(CF, GRIP=grip, KF=self.params.force_per_amp, C=self.position_gain, A=self.full.a,
                    B_FULL=self.full.b, B_HOLD=self.hold.b, E=self.full.e, F=self.full.f, TAU=self.closing_tau,
                    HIGH=self.high_velocity_time, MOVING_SPEED=self.moving_speed,
                    CONTACT_SPEED=self.contact_speed, CONTACT_ERROR=self.contact_error,
                    FILTER_W=min(1.0, self.period / self.filter_tau), FORCE_STEP=self.force_rate * self.period,
                    TARGET1=target1, TARGET2=target2, FORCE_PHASE=1.0 if force_phase else 0.0)

    def reset(self, m: Measurement) -> None:
        self._cfg = self.config()
        close_to_force_reset(self.state, self._cfg, float(m.t), float(m.position[0]), float(m.position[1]))
        self._started = True

    @property
    def in_contact(self) -> np.ndarray:
        return self.state[[CS.IN1, CS.IN2]] > 0.0

    @property
    def width(self) -> float | None:
        """Command width u2 - u1 of the force loop once both fingers touch (None before)."""
        return float(self.state[CS.WIDTH]) if self.state[CS.HAS_WIDTH] > 0.0 else None

    def __call__(self, m: Measurement):
        if not self._started:
            self.reset(m)
        o = self._out
        close_to_force_step(self.state, self._cfg, float(m.t), float(m.position[0]), float(m.position[1]),
                            float(m.velocity[0]), float(m.velocity[1]), float(m.current[0]),
                            float(m.current[1]), o)
        g = Gains(a=float(o[2]), b=float(o[3]), c=float(o[4]), d=0.0, e=float(o[6]), f=float(o[7]))
        return (float(o[0]), float(o[1])), g


def naive_gains(c: float = PAPER_POSITION_GAIN, params: GripperParams = GripperParams()) -> Gains:
    """Fig. 5a: position and critically damped velocity feedback only, no acceleration feedback."""
    return critical_gains(c, 0.0, params)


__all__ = [
    "EXPONENTIAL_TAU", "HIGH_VELOCITY_TIME", "N_CTF_CONFIG", "N_CTF_STATE", "close_to_force_hold",
    "close_to_force_reset", "close_to_force_step", "PAPER_ACCELERATION_GAIN", "PAPER_POSITION_GAIN", "CloseToForce",
    "Measurement", "OpenLoop", "Supervisor", "critical_gains", "exponential_reference", "incremental_reference",
    "move_finger_gains", "naive_gains", "FULLY_OPEN",
]
