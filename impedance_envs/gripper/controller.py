"""The paper's analog controller and its C routines (Brown 1985, Secs. II, IV, V).

The analog feedback of Fig. 2 itself is part of the state equation (App. B dy[16], dy[17] in
:mod:`impedance_envs.gripper.dynamics`); its gains a-f are :class:`~impedance_envs.gripper.params.Gains`,
optionally rounded to the 8-bit MDAC grid (``Gains.quantized``). This module holds what the SUN computer did
around it (Sec. V): the critical-damping rule (29), command inputs (step, 50 ms exponential, slow incremental
open/close), "move finger" with a high velocity gain for the first 50 ms only, and closing on an object with a
given compliance and grip force. A :class:`Supervisor` is called every ``period`` by
:func:`~impedance_envs.gripper.simulate` (argument ``supervisor``) and by the gripper environments, with what
the hardware measures, and returns the commands and gains for the next period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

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

    def reset(self, m: Measurement) -> None:
        self.start = np.array(m.position, dtype=float)
        self.t0 = m.t
        self.last_move = m.t
        self.closing = exponential_reference(tuple(self.start), self.close_target, self.closing_tau, m.t)
        self.in_contact = np.zeros(2, dtype=bool)
        self.width = None  # command width u2 - u1 once both fingers touch
        self.center = 0.5 * (self.close_target[0] + self.close_target[1])
        self.velocity = np.zeros(2)  # low-passed measurements (the ball rings at ~100 Hz)
        self.current = np.zeros(2)

    def __call__(self, m: Measurement):
        if not hasattr(self, "start"):
            self.reset(m)
        kf = self.params.force_per_amp
        inward = np.array([1.0, -1.0])  # the left finger closes toward +x, the right toward -x
        w = min(1.0, self.period / self.filter_tau)
        self.velocity += w * (m.velocity - self.velocity)
        self.current += w * (m.current - self.current)
        if np.any(np.abs(self.velocity) > self.moving_speed):
            self.last_move = m.t
        if self.width is None:
            u = np.array(self.closing(m.t))
            for s in range(2):
                stopped = abs(self.velocity[s]) < self.contact_speed
                short = inward[s] * (u[s] - m.position[s]) > self.contact_error
                self.in_contact[s] |= stopped and short and m.t - self.t0 > 0.25 * self.closing_tau
            if self.in_contact.all():
                self.width = u[1] - u[0]
                self.center = 0.5 * (u[0] + u[1])
        if self.width is not None:
            # squeeze force of each finger from its armature current (static: gear force = Km/rg * Ia)
            force = float(np.mean(inward * kf * self.current))
            self.width -= self.force_rate * self.period * (self.grip_force - force) / (self.position_gain * kf)
            u = np.array([self.center - 0.5 * self.width, self.center + 0.5 * self.width])
        g = self.full if m.t - self.last_move < self.high_velocity_time else self.hold
        return (float(u[0]), float(u[1])), g


def naive_gains(c: float = PAPER_POSITION_GAIN, params: GripperParams = GripperParams()) -> Gains:
    """Fig. 5a: position and critically damped velocity feedback only, no acceleration feedback."""
    return critical_gains(c, 0.0, params)


__all__ = [
    "EXPONENTIAL_TAU", "HIGH_VELOCITY_TIME", "PAPER_ACCELERATION_GAIN", "PAPER_POSITION_GAIN", "CloseToForce",
    "Measurement", "OpenLoop", "Supervisor", "critical_gains", "exponential_reference", "incremental_reference",
    "move_finger_gains", "naive_gains", "FULLY_OPEN",
]
