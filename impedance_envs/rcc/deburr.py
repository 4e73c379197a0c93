"""Deburring an edge with the active RCC (Kazerooni 1988, Section III, Figs. 5-6).

Geometry (part frame, metres). The edge runs along Xt. The part lies on the +Xn side of the tool;
the commanded line (the finished 45 deg chamfer face, dashed in Fig. 5) is Xn = 0. The material
boundary is ``s(x)``: material occupies Xn >= s(x). Before the pass

    s0(x) = -(d0 + burr(x)) * ramp(x),   d0 = c / (2 sqrt 2),   b = sqrt(2) c

where c is the chamfer leg (default 1 mm, the issue's target chamfer): the corner triangle of area
c^2/2 removed over the chamfer face of width b is a layer of volume-equivalent depth d0 (0.354 mm).
Burrs are half-sine bumps of thickness 0-0.25 mm (issue), length 0.5-3 mm and gaps 1-5 mm
(*assumption*: "random lengths and spacing"); ``ramp`` is a 1 mm entry ramp.

The robot carries the end effector along the edge (Section III): base position in the part frame

    x_b(t) = x_start + v_f t,    y_b(t) = e_0 + e_1 x_b + A_r sin(2 pi f_r t + phi)

with fixturing error (offset e_0, slope e_1) and robot oscillation (amplitude A_r, frequency f_r: the
omega_r of Section III); the tool is at (x_b + Xt, y_b + Xn), Xt, Xn the endpoint deflections.

Cutting (Section III: "the force necessary to cut in the tangential direction at a constant traverse
speed is approximately proportional to the volume of metal to be removed"). With the depth of cut
d = y_tool - s(x_tool) > 0 and the traverse speed relative to the part v = v_f + dXt/dt:

    removal rate        Q = b d max(v, 0)                       [m^3/s]   (d read one cell ahead:
                                                                           the wheel's cutting front)
    tangential force    F_t = (u / v_s) Q                         (specific cutting energy u, wheel speed v_s)
    normal force        F_n = kappa F_t                           (force ratio kappa)
    material update     s(x_tool) <- max(s(x_tool), y_tool)

The spindle stalls when F_t exceeds ``stall_force``; for ``restart_time`` the wheel does not cut: the
part then pushes back as a rigid surface of stiffness ``part_stiffness`` with Coulomb friction.

Parameter ranges and sources
----------------------------
* burr thickness 0-0.25 mm, chamfer ~1 mm, tolerance 0.07 mm: the issue.
* force ratio kappa in [1.8, 2.2]: grinding normal/tangential force ratios are typically ~2
  (S. Malkin, *Grinding Technology*, 1989, ch. 5). *Assumption* for this tool.
* wheel speed v_s = 15 m/s: a 6 mm mounted point at ~48,000 rpm, typical of light pneumatic grinders.
* specific energy u in [0.15, 0.25] J/mm^3 (the "unknown material hardness"). *Scaled*: handbook grinding
  energies are 7-70 J/mm^3 (Kalpakjian & Schmid, *Manufacturing Engineering and Technology*, table of
  specific energies in grinding: aluminium 7-27, low-carbon steel 14-68). At those values the forces of
  a 1 mm chamfer at 10 mm/s (~5-50 N) are far beyond what this device can hold within its 0.3 in
  workspace (~1-2 N at the paper's stiffnesses, Section VI). The forces depend on the product u v_f,
  so the scaled range is the handbook range at a 30-450x slower feed. The paper gives no process data.
* feed v_f = 10 mm/s, oscillation A_r in [0, 0.1] mm at f_r in [1, 3] Hz, fixturing offset within
  +-0.1 mm and slope within +-0.2 deg: *assumptions* placing omega_r below and the burr frequencies
  (v_f / burr length, 3-20 Hz) inside the 15 Hz band, as Fig. 6 requires.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from impedance_envs.rcc.control import Environment


@dataclass(frozen=True)
class DeburrParams:
    """Process and task parameters (SI); see the module docstring for sources."""

    chamfer: float = 1.0e-3
    """c [m]: chamfer leg of the finished edge (issue: ~1 mm)."""
    pass_length: float = 0.02
    """Length of the edge machined in one pass [m]."""
    lead_in: float = 1.0e-3
    """Tool starts this far before the part [m]; the stock ramps in over the same length."""
    feed_speed: float = 0.010
    """v_f [m/s]: robot traverse speed along the edge."""
    wheel_speed: float = 15.0
    """v_s [m/s]: grinding wheel surface speed."""
    specific_energy_range: tuple[float, float] = (0.15e9, 0.25e9)
    """u [J/m^3]: range of the specific cutting energy (scaled, module docstring)."""
    force_ratio_range: tuple[float, float] = (1.8, 2.2)
    """kappa: normal / tangential cutting force."""
    burr_thickness_range: tuple[float, float] = (0.0, 0.25e-3)
    burr_length_range: tuple[float, float] = (0.5e-3, 3.0e-3)
    burr_gap_range: tuple[float, float] = (1.0e-3, 5.0e-3)
    oscillation_amplitude_range: tuple[float, float] = (0.0, 0.1e-3)
    oscillation_frequency_range: tuple[float, float] = (1.0, 3.0)
    fixture_offset_range: tuple[float, float] = (-0.1e-3, 0.1e-3)
    fixture_slope_range: tuple[float, float] = (-math.radians(0.2), math.radians(0.2))
    stall_force: float = 0.10
    """Tangential force above which the spindle stalls [N] (*assumption*: a light air grinder)."""
    restart_time: float = 0.05
    """Time the stalled spindle takes to cut again [s]."""
    part_stiffness: float = 3.0e4
    """Contact stiffness of the part against a stalled wheel [N/m]."""
    stall_friction: float = 0.3
    """Coulomb friction coefficient of a stalled wheel on the part."""
    tolerance: float = 0.07e-3
    """Final surface tolerance about the commanded line [m] (issue: 0.07 mm)."""
    normal_force_limit: float = 1.0
    """Normal force above which the reward is penalized [N] (*assumption*)."""
    cell: float = 2.0e-5
    """Resolution of the material profile along Xt [m]."""

    def __post_init__(self) -> None:
        for name in ("chamfer", "pass_length", "lead_in", "feed_speed", "wheel_speed", "stall_force",
                     "restart_time", "part_stiffness", "tolerance", "normal_force_limit", "cell"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"DeburrParams.{name} must be finite and positive, got {v!r}")
        for name in ("specific_energy_range", "force_ratio_range", "burr_thickness_range",
                     "burr_length_range", "burr_gap_range", "oscillation_amplitude_range",
                     "oscillation_frequency_range", "fixture_offset_range", "fixture_slope_range"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise ValueError(f"DeburrParams.{name} must be a finite (low, high) pair, got {(lo, hi)!r}")

    @property
    def stock_depth(self) -> float:
        """d0 [m]: volume-equivalent depth of the chamfer triangle."""
        return self.chamfer / (2 * math.sqrt(2))

    @property
    def cut_width(self) -> float:
        """b [m]: width of the chamfer face."""
        return math.sqrt(2) * self.chamfer


@dataclass
class Part:
    """One workpiece: burrs (start, length, thickness) [m] and the process constants of this part."""

    burrs: np.ndarray
    specific_energy: float
    force_ratio: float
    oscillation: tuple[float, float, float]   # amplitude [m], frequency [Hz], phase [rad]
    fixture: tuple[float, float]              # offset [m], slope [rad]

    def as_options(self) -> dict:
        """The reset options that reproduce this part exactly."""
        return {"burrs": self.burrs.copy(), "specific_energy": self.specific_energy,
                "force_ratio": self.force_ratio, "oscillation": tuple(self.oscillation),
                "fixture": tuple(self.fixture)}


def random_part(rng: np.random.Generator, dp: DeburrParams) -> Part:
    burrs = []
    x = rng.uniform(0.0, dp.burr_gap_range[1])
    while x < dp.pass_length:
        length = rng.uniform(*dp.burr_length_range)
        burrs.append((x, length, rng.uniform(*dp.burr_thickness_range)))
        x += length + rng.uniform(*dp.burr_gap_range)
    return Part(burrs=np.array(burrs, dtype=float).reshape(-1, 3),
                specific_energy=float(rng.uniform(*dp.specific_energy_range)),
                force_ratio=float(rng.uniform(*dp.force_ratio_range)),
                oscillation=(float(rng.uniform(*dp.oscillation_amplitude_range)),
                             float(rng.uniform(*dp.oscillation_frequency_range)),
                             float(rng.uniform(0, 2 * math.pi))),
                fixture=(float(rng.uniform(*dp.fixture_offset_range)), float(rng.uniform(*dp.fixture_slope_range))))


def part_from_options(options: dict, dp: DeburrParams) -> Part:
    """A part from reset options; missing keys take the middle of their range (no burrs)."""
    mid = lambda r: 0.5 * (r[0] + r[1])
    burrs = np.asarray(options.get("burrs", np.zeros((0, 3))), dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(burrs)) or np.any(burrs[:, 1:] < 0):
        raise ValueError("options['burrs'] must be finite rows (start, length >= 0, thickness >= 0)")
    part = Part(burrs=burrs,
                specific_energy=float(options.get("specific_energy", mid(dp.specific_energy_range))),
                force_ratio=float(options.get("force_ratio", mid(dp.force_ratio_range))),
                oscillation=tuple(float(v) for v in options.get("oscillation", (0.0, 1.0, 0.0))),
                fixture=tuple(float(v) for v in options.get("fixture", (0.0, 0.0))))
    if not (part.specific_energy > 0 and part.force_ratio >= 0):
        raise ValueError("options['specific_energy'] must be > 0 and options['force_ratio'] >= 0")
    return part


def initial_surface(x: np.ndarray, part: Part, dp: DeburrParams) -> np.ndarray:
    """s0(x) [m] (module docstring): stock plus burrs, entry ramp over the lead-in."""
    burr = np.zeros_like(x)
    for start, length, thick in part.burrs:
        inside = (x >= start) & (x <= start + length)
        if length > 0:
            burr[inside] = np.maximum(burr[inside], thick * np.sin(math.pi * (x[inside] - start) / length))
    ramp = np.clip(x / dp.lead_in + 1.0, 0.0, 1.0)  # 0 at x = -lead_in, 1 from x = 0
    return -(dp.stock_depth + burr) * ramp


class DeburrProcess(Environment):
    """The part as the environment of :class:`~impedance_envs.rcc.control.RccSim` (module docstring)."""

    def __init__(self, dp: DeburrParams, part: Part):
        self.dp = dp
        self.part = part
        self.x = np.arange(-dp.lead_in, dp.pass_length + dp.lead_in, dp.cell)
        self.s0 = initial_surface(self.x, part, dp)
        self.reset()

    def reset(self) -> None:
        self.s = self.s0.copy()
        self.stall_until = -1.0
        self.stalls = 0
        self.tool = (0.0, 0.0)
        self.base = (0.0, 0.0)
        self._i_prev = -1
        self._t = 0.0
        self._x0 = float(self.x[0])
        self._n = len(self.s)
        self.removal_rate = 0.0
        dp, part = self.dp, self.part
        self._k_cut = part.specific_energy / dp.wheel_speed * dp.cut_width
        self._kappa, self._b, self._stall_force = part.force_ratio, dp.cut_width, dp.stall_force
        self._xb0, self._vf, self._inv_cell = -dp.lead_in, dp.feed_speed, 1.0 / dp.cell
        amp, freq, phase = part.oscillation
        self._amp, self._w, self._phase = amp, 2 * math.pi * freq, phase
        self._e0, self._e1 = part.fixture

    def base_position(self, t: float) -> tuple[float, float]:
        xb = self._xb0 + self._vf * t
        return xb, self._e0 + self._e1 * xb + self._amp * math.sin(self._w * t + self._phase)

    @property
    def stalled_now(self) -> bool:
        return self._t < self.stall_until

    def force(self, x, y, vx, vy, t):
        self._t = t
        xb = self._xb0 + self._vf * t                       # base_position(t), inlined
        yb = self._e0 + self._e1 * xb + self._amp * math.sin(self._w * t + self._phase)
        xt, yt = xb + x, yb + y
        self.base, self.tool = (xb, yb), (xt, yt)
        i = int((xt - self._x0) * self._inv_cell)
        self.removal_rate = 0.0
        i_prev, self._i_prev = self._i_prev, i
        n = self._n
        if i < 0 or i >= n:
            return 0.0, 0.0
        s = self.s
        if i_prev >= 0 and i > i_prev + 1 and t >= self.stall_until:
            # the tool sprang forward by more than a cell: it swept the cells in between
            seg = s[i_prev + 1:i]
            np.maximum(seg, yt, out=seg)
        # the wheel's cutting front: the material one cell ahead, not yet written by this pass
        depth = yt - s.item(i + 1 if i + 1 < n else i)
        if depth <= 0.0:
            return 0.0, 0.0
        v_rel = self._vf + vx
        if t < self.stall_until:
            # stalled wheel: rigid part with friction, nothing removed
            fn = self.dp.part_stiffness * depth
            ft = self.dp.stall_friction * fn * (1.0 if v_rel > 0 else -1.0 if v_rel < 0 else 0.0)
            return -ft, -fn
        v_cut = v_rel if v_rel > 0.0 else 0.0
        ft = self._k_cut * depth * v_cut                    # F_t = (u/v_s) b d v
        if ft > self._stall_force:
            self.stalls += 1
            self.stall_until = t + self.dp.restart_time
        self.removal_rate = self._b * depth * v_cut
        s[i] = yt                                           # material below the tool is gone
        return -ft, -self._kappa * ft                       # on the tool: against feed, away from part

    # -- evaluation ----------------------------------------------------------------------------
    def surface_error(self) -> np.ndarray:
        """Final surface minus the commanded line over the machined length [m] (>0: over-cut)."""
        on_part = (self.x >= 0.0) & (self.x <= self.dp.pass_length)
        return self.s[on_part]

    def nominal_normal_force(self) -> float:
        """Normal force of cutting the stock d0 at the feed speed with this part's u and kappa [N]."""
        return self.part.force_ratio * self._k_cut * self.dp.stock_depth * self.dp.feed_speed
