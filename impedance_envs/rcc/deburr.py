"""Deburring an edge with the active RCC (Kazerooni 1988, Section III, Figs. 5-6): a grinding process
with handbook specific energies, a wheel of finite radius, a compliant wheel-part contact and an
air-motor spindle whose speed is a state.

Geometry (part frame, metres). The edge runs along Xt over ``[0, pass_length]``; there is no material
before or after the part. The commanded line (the finished 45 deg chamfer face, dashed in Fig. 5) is
Xn = 0 and the material lies on its +Xn side. The task is a light edge break of leg c (default
0.25 mm, a "0.25 x 45 deg" callout): the raw square corner's apex lies at Xn = y_a = -c / sqrt(2)
(0.177 mm before the line). Cut at the level y >= y_a, the corner's cross-section (normal Xn,
across the chamfer face) has width 2 (y - y_a), so removing it down to the line takes c^2/2
(0.031 mm^2). A burr is a fin of width w_b (``burr_width``, 0.1 mm) on the apex, protruding h(x) beyond
it: a half-sine of height 0-0.25 mm over 0.5-3 mm with gaps of 1-5 mm (*assumption*: "random
lengths and spacing"), up to 0.025 mm^2 more. The profile state is the cut level ``s(x)`` (material
at Xn >= s; s0 = y_a - h(x)). The removed cross-section from s to y is W(y) - W(s) with

    W(y) = w_b clip(y - (y_a - h), 0, h) + max(y - y_a, 0)^2                                  (1)

The robot carries the end effector along the edge (Section III): base position in the part frame

    x_b(t) = -lead_in + v_f t,    y_b(t) = e_0 + e_1 x_b + A_r sin(2 pi f_r t + phi)          (2)

with fixturing error (offset e_0, slope e_1) and robot oscillation (amplitude A_r, frequency f_r: the
omega_r of Section III). The tool point (the wheel's front) is at (x_b + Xt, y_b + Xn); the wheel
is a disk of radius R behind it, envelope y_w(x) = y_tool - R + sqrt(R^2 - (x - x_tool)^2).

Cutting. Section III: "the force necessary to cut in the tangential direction at a constant traverse
speed is approximately proportional to the volume of metal to be removed" per unit time. The
grinding law (:func:`grinding_forces`, the one implementation) is the definition of the specific
grinding energy u = P / Q with the spindle power P = F_t v_s (S. Malkin and C. Guo, *Grinding
Technology*, 2nd ed., 2008, ch. 6) and the grinding force ratio kappa:

    F_t = u Q / v_s,    F_n = kappa F_t,    v_s = omega R                                     (3)

The wheel meets the part through a contact of stiffness k_c (``contact_stiffness``): with e the
interference left after the cut, F_n = k_c e, and the material inside the envelope pulled back by
e is removed, at the rate (3) allows. Each physics step solves (implicitly, by bisection) for e in

    sum_cells dx [W(y_w - e) - W(s)]^+ = Q dt,    Q = F_n v_s / (kappa u),    F_n = k_c e    (4)

and sets s <- max(s, y_w - e). The removal rate thus includes the normal feed: plunging at v_n over a
contact length L removes Q = v_n L w and costs F_n = kappa u Q / v_s; a slow wheel (small v_s) or a
hard part removes little and the contact turns into the spring k_c. Steady traverse at speed v and
depth a gives the handbook law F_n = kappa u v A(a) / v_s, the cut pulled back by F_n / k_c.

Spindle (air motor). Vane air motors have a nearly linear torque-speed line from the stall torque T_s
at rest to zero at the free speed omega_f. With the load torque F_t R and rotor inertia J,

    J d(omega)/dt = T_s (1 - omega / omega_f) - F_t R,   omega >= 0                            (5)

(semi-implicit Euler). The spindle stalls (omega = 0) when F_t R exceeds T_s; a stalled wheel removes
nothing and rubs: F_t = F_n / kappa on the spring k_c. It restarts once the load falls below T_s.

Parameter values and sources
----------------------------
* Part material: low-carbon (mild) steel. Handbook specific energies for grinding: 14-68 J/mm^3 for
  low-carbon steel (aluminium 7-27, cast iron 12-60, titanium 16-55; S. Kalpakjian and S. R. Schmid,
  *Manufacturing Engineering and Technology*, table "Approximate specific-energy requirements in
  surface grinding"); Malkin & Guo give about 13.8 J/mm^3 as the chip-formation energy of steels, the
  floor of the range. The handbook spread covers coarse to fine grinding conditions; for one wheel,
  speed and feed we take the part-to-part uncertainty (the "unknown material hardness") as u uniform
  in [20, 40] J/mm^3 (30 +- 33 %, inside the handbook range, no scaling).
* Force ratio kappa = F_n / F_t in [1.8, 2.2]: grinding force ratios are typically about 2 (Malkin &
  Guo, ch. 6). *Assumption* for this wheel.
* Spindle: a light straight air pencil grinder, 60,000 rpm free speed, 0.13 hp (100 W) maximum power,
  which a linear line reaches at half the free speed: T_s = 4 P_max / omega_f = 0.064 N m. Typical
  catalogue values of 1/8-1/4 in collet pencil grinders (0.1-0.3 hp, 40,000-65,000 rpm free speed),
  not a particular model. Rotor inertia J = 2e-7 kg m^2 (*assumption*: a steel vane rotor of about
  10 mm diameter, 20 mm length with a 6 mm mounted point; spin-up time constant J omega_f / T_s = 20 ms).
* Wheel: a 6 mm vitrified mounted point, R = 3 mm, v_s = 18.8 m/s at free speed.
* Contact stiffness k_c = 1e5 N/m (*assumption*: the 3 mm shank of the mounted point at 20 mm overhang
  bends at 3 E I / L^3 = 3e5 N/m, in series with the collet, the spindle bearings and the wheel-part
  contact). The stability projection of the env uses it as the stiffness of the part (a stalled wheel).
* At these values the nominal edge break (c = 0.25 mm, mid-range u and kappa, no burr) at 10 mm/s
  takes F_n = 1.0 N, F_t = 0.5 N and 9.4 W of spindle power; the largest burr adds 0.8 N. These sit in
  the device's force range: at F_t = 0.5 N the tangential servo compliance S_t alone (0.7 in/lbf,
  ``params.py``) lets the tool lag 2 mm, motor 1's +-5 deg of Section IV. Stalling the spindle needs
  F_t = T_s / R = 21 N, far beyond what the device can press (the tool can gouge, it cannot stall a
  100 W grinder).
* Feed v_f = 10 mm/s, oscillation A_r in [0, 0.1] mm at f_r in [1, 3] Hz, fixturing offset within
  +-0.1 mm and slope within +-0.2 deg: *assumptions* placing omega_r below and the burr frequencies
  (v_f / burr length, 3-20 Hz) inside the 15 Hz band, as Fig. 6 requires.
* Tolerance 0.07 mm on the face normal (+-0.1 mm on the chamfer leg, a common edge-break callout).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import ClassVar

import numba
import numpy as np

from impedance_envs.rcc.environment import Environment

RPM = 2 * math.pi / 60.0
FORCE_RATIO_LIMITS = (0.1, 100.0)  # kappa = F_n / F_t accepted (grinding: about 1.5-5)
MAX_PROFILE_CELLS = 1_000_000


@numba.njit(cache=True)
def grinding_forces(specific_energy: float, removal_rate: float, wheel_speed: float,
                    force_ratio: float) -> tuple[float, float]:
    """(F_t, F_n) [N] of removing ``removal_rate`` Q [m^3/s] at the wheel surface speed v_s [m/s]:
    eq. (3) of the module docstring, F_t = u Q / v_s (u = P / Q, P = F_t v_s; Malkin & Guo ch. 6),
    F_n = kappa F_t. The only implementation of the cutting-force law (process, env and tests)."""
    ft = specific_energy * removal_rate / wheel_speed
    return ft, force_ratio * ft


@numba.njit(cache=True)
def _cum_area(y: float, apex: float, fin_top: float, fin_w: float) -> float:
    """W(y) of eq. (1): cross-section [m^2] of the material below the level y (fin, then corner)."""
    a = 0.0
    if y > fin_top:
        a += fin_w * (min(y, apex) - fin_top)
    if y > apex:
        a += (y - apex) * (y - apex)
    return a


#: unit roundoff of float64 (round to nearest), for the error bounds of :func:`_contact_kernel`
_U = 2.0 ** -53
#: [m] a cell's surface this far above the wheel's parabolic bound is not overlapped (far beyond rounding)
_SKIP_MARGIN = 1.0e-12
#: bisection steps of eq. (4) (the solve's resolution is the interference range / 2^48)
BISECTION_STEPS = 48


@numba.njit(cache=True)
def _contact_kernel(s, fin_top, apex, fin_w, cell, xt, yt, radius, k_c, dt, fn_per_q):  # pragma: no cover
    """One physics step of eq. (4): returns (F_n [N], removed volume [m^3]) and updates ``s``.
    ``fn_per_q`` = kappa u / v_s [N s/m^3] (inf: stalled wheel, no removal).

    The interference e solves eq. (4) by bisection on [0, max interference]: ``BISECTION_STEPS`` halvings of
    the bracket by the sign of P(e) = removed(e) dx > Q dt (:func:`_removed_area`, summed in cell order), the
    result the bracket's top. Fewer evaluations of P, the same bits: a safeguarded Newton iteration estimates
    the root, and two evaluations certify points e_a < root < e_b at which P holds (fails) with a margin beyond
    the rounding error of the computed sum (bounded over the bracket: the terms' rounding, their cancellation
    W(y) - W(s), the summation; comments below). The exact removed area is non-increasing in e, so the computed P
    holds at every e <= e_a and fails at every e >= e_b; the bisection takes those steps without evaluating and
    evaluates P only in between (everywhere when a certificate fails)."""
    n = s.shape[0]
    i0 = max(int(math.ceil((xt - radius) / cell)), 0)
    i1 = min(int(math.floor((xt + radius) / cell)), n - 1)
    if i1 < i0:
        return 0.0, 0.0
    m = i1 - i0 + 1
    idx = np.empty(m, dtype=np.int64)  # the cells the envelope overlaps, compacted
    env = np.empty(m)
    n_ov = 0
    dmax = 0.0
    r2 = radius * radius
    half_curv = 0.5 / radius
    for k in range(m):
        j = i0 + k
        dx = j * cell - xt
        # the envelope lies below yt - dx^2 / 2R (sqrt(R^2 - dx^2) <= R - dx^2 / 2R): a cell whose surface is above
        # that by far more than the rounding of y (1e-12 m) is not overlapped; skip its square root
        if s[j] - (yt - dx * dx * half_curv) > _SKIP_MARGIN:
            continue
        q = r2 - dx * dx
        if q <= 0.0:
            continue
        y = yt - radius + math.sqrt(q)
        d = y - s[j]
        if d > 0.0:
            idx[n_ov] = j
            env[n_ov] = y
            n_ov += 1
            if d > dmax:
                dmax = d
    if n_ov == 0:
        return 0.0, 0.0
    if not math.isfinite(fn_per_q):
        return k_c * dmax, 0.0  # stalled: the spring k_c, nothing removed
    c_rhs = k_c * dt / fn_per_q  # Q dt per metre of interference
    # the overlapped cells' surface, fin top and W(s) (gathered once), and the error bound of the computed sum
    sj, ftj, ws, terms = np.empty(n_ov), np.empty(n_ov), np.empty(n_ov), np.empty(n_ov)
    w_sum = lip_sum = 0.0
    for k in range(n_ov):
        j = idx[k]
        sj[k], ftj[k] = s[j], fin_top[j]
        ws[k] = _cum_area(s[j], apex, fin_top[j], fin_w)
        # W at e = 0 (its largest over the bracket) and the slope of W times |y| (largest over the bracket)
        w_sum += _cum_area(env[k], apex, fin_top[j], fin_w) + ws[k]
        lip_sum += max(fin_w, 2.0 * max(env[k] - apex, 0.0)) * max(abs(env[k]), abs(env[k] - dmax))
    # The computed sum a(e) against the exact A(e) (terms W(y) - W(s) >= 0 of the inputs, y = env - e exactly), for
    # every e in [0, dmax]: each term is off by at most 5u (W(y) + W(s)) (the arithmetic of W(y), W(s) and their
    # difference, 4u + 4u + u) + L u |y| (rounding y; L the slope of W), together at most b (below: 4x that, for the
    # second-order terms); the sum of the n terms adds at most g sum|term| <= g (A + b), g = 2 n u. So
    # |a - A| <= b + g (A + b).
    b = 4.0 * _U * (6.0 * w_sum + 2.0 * lip_sum)
    g = 2.0 * n_ov * _U
    root = _root_estimate(env, sj, ftj, ws, n_ov, apex, fin_w, cell, c_rhs, dmax)
    slope = cell * _removal_slope(env, sj, ftj, n_ov, root, apex, fin_w) + c_rhs  # -dg/de at the estimate
    delta = 8.0 * (b + g * c_rhs * root / cell) * cell / slope + 16.0 * _U * root
    # Certificates. P holds at every e <= e_a if (a(e_a) (1 - 2g) - 3b) dx (1 - u) > Q dt(e_a) (1 + u): there
    # a(e) >= A(e) (1 - g) - b (1 + g) >= A(e_a) (1 - g) - b (1 + g) >= a(e_a) (1 - 2g) - 3b. P fails at every
    # e >= e_b if (max(a(e_b), 0) (1 + 3g) + 3b) dx (1 + u) < Q dt(e_b) (1 - u), likewise. Margins 16u for the
    # rounding of the certificates' own arithmetic.
    e_true, e_false = -1.0, math.inf
    for _ in range(3):
        e_a = root - delta
        if e_true < 0.0 and e_a > 0.0:
            a = _removed_area(env, sj, ftj, ws, terms, n_ov, e_a, apex, fin_w)
            if (a * (1.0 - 2.0 * g) - 3.0 * b) * cell * (1.0 - 16.0 * _U) > c_rhs * e_a * (1.0 + 16.0 * _U):
                e_true = e_a
        e_b = root + delta
        if e_false == math.inf and e_b < dmax:
            a = max(_removed_area(env, sj, ftj, ws, terms, n_ov, e_b, apex, fin_w), 0.0)
            if (a * (1.0 + 3.0 * g) + 3.0 * b) * cell * (1.0 + 16.0 * _U) < c_rhs * e_b * (1.0 - 16.0 * _U):
                e_false = e_b
        if e_true >= 0.0 and e_false < math.inf:
            break
        delta *= 16.0
    if e_true > 0.0:
        # every e the solve still evaluates (and its result) exceeds e_true: the cells not cut at e_true add
        # nothing there (y = env - e only falls), so drop them, keeping the order of the others
        live = 0
        for k in range(n_ov):
            if env[k] - e_true > sj[k]:
                idx[live], env[live], sj[live], ftj[live], ws[live] = idx[k], env[k], sj[k], ftj[k], ws[k]
                live += 1
        n_ov = live
    lo, hi = 0.0, dmax
    for _ in range(BISECTION_STEPS):
        e = 0.5 * (lo + hi)
        if e <= e_true:
            lo = e
        elif e >= e_false:
            hi = e
        elif _removed_area(env, sj, ftj, ws, terms, n_ov, e, apex, fin_w) * cell > c_rhs * e:
            lo = e
        else:
            hi = e
    e = hi
    area = 0.0
    for k in range(n_ov):  # the cut at e: the sum of _removed_area, lowering s
        y = env[k] - e
        if y > sj[k]:
            area += _cum_area(y, apex, ftj[k], fin_w) - ws[k]
            s[idx[k]] = y
    return k_c * e, area * cell


@numba.njit(cache=True, inline="always")
def _removed_area(env, sj, ftj, ws, terms, n, e, apex, fin_w):  # pragma: no cover
    """Sum in cell order of the cross-section W(y) - W(s) [m^2 per cell width] the wheel's envelope ``env``, pulled
    back by the contact interference ``e`` to y = env - e, cuts below the surface ``sj`` of each overlapped cell
    (eqs. (1), (4); ``ftj`` the fin tops, ``ws`` = W(sj)). The terms go through ``terms`` first (branch-free),
    then one sum in order: the bits of adding them one by one."""
    for k in range(n):
        y = env[k] - e
        # W(y) as _cum_area: fin part (y above the fin top), then the corner (y above the apex)
        a = fin_w * ((apex if apex < y else y) - ftj[k]) if y > ftj[k] else 0.0
        dd = y - apex
        a = a + (dd * dd if y > apex else 0.0)
        terms[k] = a - ws[k] if y > sj[k] else 0.0
    area = 0.0
    for k in range(n):
        area += terms[k]
    return area


@numba.njit(cache=True, inline="always")
def _removal_slope(env, sj, ftj, n, e, apex, fin_w):  # pragma: no cover
    """-d/de of the exact removed area at ``e`` [m^2/m per cell width]: sum of W'(y) over the cells still cut."""
    d = 0.0
    for k in range(n):
        y = env[k] - e
        if y > sj[k]:
            if y > apex:
                d += 2.0 * (y - apex)
            elif y > ftj[k]:
                d += fin_w
    return d


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def _root_estimate(env, sj, ftj, ws, n, apex, fin_w, cell, c_rhs, dmax):  # pragma: no cover
    """An estimate of the root of g(e) = removed(e) dx - Q dt on [0, dmax] (safeguarded Newton, bisection when a
    step leaves the bracket). Only where the certificates of :func:`_contact_kernel` are placed depends on it, so
    its sums may be reordered (vectorized)."""
    lo, hi = 0.0, dmax
    r = 0.5 * dmax
    for _ in range(12):
        area = 0.0
        slope = 0.0
        for k in range(n):
            y = env[k] - r
            live = y > sj[k]
            a = fin_w * ((apex if apex < y else y) - ftj[k]) if y > ftj[k] else 0.0
            dd = y - apex
            a = a + (dd * dd if y > apex else 0.0)
            area += a - ws[k] if live else 0.0
            slope += (2.0 * dd if y > apex else (fin_w if y > ftj[k] else 0.0)) if live else 0.0
        g = area * cell - c_rhs * r
        if g > 0.0:
            lo = r
        else:
            hi = r
        rn = r + g / (cell * slope + c_rhs)
        if not lo < rn < hi:
            rn = 0.5 * (lo + hi)
        if abs(rn - r) <= 1e-13 * dmax:
            return rn
        r = rn
    return r


def _mid(r: tuple[float, float]) -> float:
    """Midpoint of a (low, high) range."""
    return 0.5 * (r[0] + r[1])


def _check_positive(owner: str, name: str, v) -> None:
    if not (isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
        raise ValueError(f"{owner}.{name} must be a finite positive number, got {v!r}")


@dataclass(frozen=True)
class DeburrParams:
    """Process and task parameters (SI); values and sources in the module docstring."""

    chamfer: float = 0.25e-3
    """c [m]: leg of the edge break (the finished 45 deg chamfer)."""
    pass_length: float = 0.016
    """Length of the part's edge machined in one pass [m]."""
    lead_in: float = 3.0e-3
    """The tool starts this far before the part and the pass ends this far after it [m] (>= R)."""
    feed_speed: float = 0.010
    """v_f [m/s]: robot traverse speed along the edge."""
    wheel_radius: float = 3.0e-3
    """R [m]: radius of the mounted point (6 mm diameter), the contact envelope."""
    free_speed: float = 60000.0 * RPM
    """omega_f [rad/s]: spindle free speed (60,000 rpm, catalogue class of air pencil grinders)."""
    spindle_stall_torque: float = 4 * 100.0 / (60000.0 * RPM)
    """T_s [N m]: air-motor stall torque, 4 P_max / omega_f for P_max = 100 W (0.064 N m)."""
    spindle_inertia: float = 2.0e-7
    """J [kg m^2]: rotor and mounted point (*assumption*, module docstring)."""
    contact_stiffness: float = 1.0e5
    """k_c [N/m]: wheel-part contact (tool shank, collet, bearings; *assumption*)."""
    specific_energy_range: tuple[float, float] = (20.0e9, 40.0e9)
    """u [J/m^3]: mild steel, inside the handbook 14-68 J/mm^3 (module docstring)."""
    force_ratio_range: tuple[float, float] = (1.8, 2.2)
    """kappa: normal / tangential grinding force."""
    burr_height_range: tuple[float, float] = (0.0, 0.25e-3)
    """Protrusion of a burr beyond the apex along Xn [m]."""
    burr_width: float = 0.1e-3
    """w_b [m]: width of the burr fin across the chamfer face (*assumption*)."""
    burr_length_range: tuple[float, float] = (0.5e-3, 3.0e-3)
    burr_gap_range: tuple[float, float] = (1.0e-3, 5.0e-3)
    oscillation_amplitude_range: tuple[float, float] = (0.0, 0.1e-3)
    oscillation_frequency_range: tuple[float, float] = (1.0, 3.0)
    fixture_offset_range: tuple[float, float] = (-0.1e-3, 0.1e-3)
    fixture_slope_range: tuple[float, float] = (-math.radians(0.2), math.radians(0.2))
    normal_preload: float = 2.0e-3
    """r_n [m]: the robot program's normal command past the finished line (the X_0 of eq. (10)); the
    compliance S_n + H_n then sets the cutting force, about r_n / (S_n + H_n)."""
    program_ramp: float = 0.5e-3
    """[m] of the wheel front's travel on the part over which the program ramps r_n in (:func:`program_scale`):
    0 before the part, so the tool meets the part's end face at the line instead of preloaded 2 mm into it."""
    exit_ramp: float = 0.5e-3
    """[m] before the part's end over which the program ramps r_n out (0: none; no roll-over of the exit corner)."""
    tolerance: float = 0.07e-3
    """Surface tolerance about the commanded line [m] (+-0.1 mm on the chamfer leg)."""
    normal_force_limit: float = 3.0
    """Normal force above which the reward is penalized [N]: the top of the device's cutting range
    (F_t = 1.5 N would let the tool lag 6 mm on S_t, beyond the 0.3 in workspace)."""
    cell: float = 2.0e-5
    """Resolution of the material profile along Xt [m]."""

    # ranges whose bounds must be >= 0 (False) or > 0 (True); the fixture ranges are signed
    _POSITIVE_RANGES: ClassVar[dict[str, bool]] = {
                        "specific_energy_range": True, "force_ratio_range": True, "burr_height_range": False,
                        "burr_length_range": True, "burr_gap_range": False, "oscillation_amplitude_range": False,
                        "oscillation_frequency_range": True}

    def __post_init__(self) -> None:
        for name in ("chamfer", "pass_length", "lead_in", "feed_speed", "wheel_radius", "free_speed",
                     "spindle_stall_torque", "spindle_inertia", "contact_stiffness", "burr_width", "normal_preload",
                     "tolerance", "normal_force_limit", "cell", "program_ramp"):
            _check_positive("DeburrParams", name, getattr(self, name))
        if not (math.isfinite(self.exit_ramp) and self.exit_ramp >= 0.0):
            raise ValueError(f"DeburrParams.exit_ramp must be a finite number >= 0, got {self.exit_ramp!r}")
        for name in (*self._POSITIVE_RANGES, "fixture_offset_range", "fixture_slope_range"):
            r = getattr(self, name)
            try:
                lo, hi = (float(v) for v in r)
            except (TypeError, ValueError):
                raise ValueError(f"DeburrParams.{name} must be a (low, high) pair of numbers, got {r!r}") from None
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise ValueError(f"DeburrParams.{name} must be a finite (low, high) pair with low <= high, got {r!r}")
            strict = self._POSITIVE_RANGES.get(name)
            if strict is not None and (lo <= 0 if strict else lo < 0):
                raise ValueError(f"DeburrParams.{name} must have {'positive' if strict else 'non-negative'} "
                                 f"bounds, got {r!r}")
        lo, hi = self.force_ratio_range
        if not (FORCE_RATIO_LIMITS[0] <= lo and hi <= FORCE_RATIO_LIMITS[1]):
            raise ValueError(f"DeburrParams.force_ratio_range must lie within {FORCE_RATIO_LIMITS} (F_t at most "
                             f"10 F_n), got {self.force_ratio_range!r}")
        if not 1e-6 <= self.chamfer <= self.wheel_radius:
            raise ValueError(f"DeburrParams.chamfer must lie in [1e-6, wheel_radius] m (an edge break the wheel "
                             f"can cut), got {self.chamfer!r}")
        if self.burr_height_range[1] > self.wheel_radius:
            raise ValueError(f"DeburrParams.burr_height_range must stay below wheel_radius, got "
                             f"{self.burr_height_range!r}")
        if self.lead_in < self.wheel_radius:
            raise ValueError(f"DeburrParams.lead_in must be >= wheel_radius ({self.wheel_radius!r}) so the wheel "
                             f"starts clear of the part, got {self.lead_in!r}")
        if not self.cell <= 0.1 * self.wheel_radius:
            raise ValueError(f"DeburrParams.cell must resolve the wheel (<= wheel_radius / 10), got {self.cell!r}")
        if self.pass_length / self.cell > MAX_PROFILE_CELLS:
            raise ValueError(f"DeburrParams.cell gives more than {MAX_PROFILE_CELLS} profile cells over "
                             f"pass_length, got cell={self.cell!r}")
        if self.burr_length_range[0] < self.cell:
            raise ValueError("DeburrParams.burr_length_range must have bounds >= cell (a burr spans a cell), "
                             f"got {self.burr_length_range!r}")
        if self.fixture_slope_range[0] <= -0.1 or self.fixture_slope_range[1] >= 0.1:
            raise ValueError(f"DeburrParams.fixture_slope_range must lie within +-0.1 rad, got "
                             f"{self.fixture_slope_range!r}")

    @property
    def apex_depth(self) -> float:
        """c / sqrt(2) [m]: distance of the raw corner's apex from the commanded line."""
        return self.chamfer / math.sqrt(2)

    @property
    def stock_area(self) -> float:
        """c^2 / 2 [m^2]: cross-section of the edge break (no burr)."""
        return 0.5 * self.chamfer ** 2

    @property
    def free_wheel_speed(self) -> float:
        """v_s = omega_f R [m/s] at free speed."""
        return self.free_speed * self.wheel_radius

    def nominal_normal_force(self, specific_energy: float | None = None, force_ratio: float | None = None) -> float:
        """F_n [N] of cutting the edge break (no burr) at the feed speed and free wheel speed, eq. (3);
        mid-range u and kappa unless given."""
        mid = _mid
        u = mid(self.specific_energy_range) if specific_energy is None else specific_energy
        kappa = mid(self.force_ratio_range) if force_ratio is None else force_ratio
        return grinding_forces(u, self.feed_speed * self.stock_area, self.free_wheel_speed, kappa)[1]


def _finite_tuple(value, n: int, name: str) -> tuple:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {n} finite numbers, got {value!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be {n} finite numbers, got {value!r}")
    return tuple(float(v) for v in arr)


@dataclass
class Part:
    """One workpiece: burrs (start, length, height) [m] and the process constants of this part.
    Validated on construction (ValueError naming the field)."""

    burrs: np.ndarray
    specific_energy: float
    force_ratio: float
    oscillation: tuple[float, float, float]   # amplitude [m], frequency [Hz], phase [rad]
    fixture: tuple[float, float]              # offset [m], slope [rad]

    def __post_init__(self) -> None:
        try:
            b = np.asarray(self.burrs, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"burrs must be rows (start, length, height), got {self.burrs!r}") from None
        if b.size == 0:
            b = np.zeros((0, 3))
        if b.ndim == 1 and b.shape == (3,):
            b = b.reshape(1, 3)
        if b.ndim != 2 or b.shape[1] != 3:
            raise ValueError(f"burrs must have shape (n, 3) (start, length, height), got shape {b.shape}")
        if not np.all(np.isfinite(b)) or np.any(b[:, 1:] < 0):
            raise ValueError("burrs must be finite rows (start, length >= 0, height >= 0)")
        self.burrs = b
        for name in ("specific_energy", "force_ratio"):
            v = getattr(self, name)
            if not (isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite positive number, got {v!r}")
            setattr(self, name, float(v))
        if not FORCE_RATIO_LIMITS[0] <= self.force_ratio <= FORCE_RATIO_LIMITS[1]:
            raise ValueError(f"force_ratio must lie within {FORCE_RATIO_LIMITS}, got {self.force_ratio!r}")
        self.oscillation = _finite_tuple(self.oscillation, 3, "oscillation")
        if self.oscillation[0] < 0 or self.oscillation[1] < 0:
            raise ValueError(f"oscillation amplitude and frequency must be >= 0, got {self.oscillation!r}")
        self.fixture = _finite_tuple(self.fixture, 2, "fixture")
        if abs(self.fixture[1]) >= 0.1:
            raise ValueError(f"fixture slope must lie within +-0.1 rad, got {self.fixture!r}")

    def as_options(self) -> dict:
        """The reset options that reproduce this part exactly."""
        return {"burrs": self.burrs.copy(), "specific_energy": self.specific_energy,
                "force_ratio": self.force_ratio, "oscillation": tuple(self.oscillation),
                "fixture": tuple(self.fixture)}


def random_part(rng: np.random.Generator, dp: DeburrParams) -> Part:
    """A part drawn from the ranges of ``dp``. Burrs advance by at least ``burr_length_range[0]``
    (>= one cell, DeburrParams), so the loop ends."""
    burrs = []
    x = rng.uniform(0.0, dp.burr_gap_range[1])
    while x < dp.pass_length:
        length = rng.uniform(*dp.burr_length_range)
        burrs.append((x, length, rng.uniform(*dp.burr_height_range)))
        x += length + rng.uniform(*dp.burr_gap_range)
    return Part(burrs=np.array(burrs, dtype=float).reshape(-1, 3),
                specific_energy=float(rng.uniform(*dp.specific_energy_range)),
                force_ratio=float(rng.uniform(*dp.force_ratio_range)),
                oscillation=(float(rng.uniform(*dp.oscillation_amplitude_range)),
                             float(rng.uniform(*dp.oscillation_frequency_range)),
                             float(rng.uniform(0, 2 * math.pi))),
                fixture=(float(rng.uniform(*dp.fixture_offset_range)), float(rng.uniform(*dp.fixture_slope_range))))


PART_OPTION_KEYS = ("burrs", "specific_energy", "force_ratio", "oscillation", "fixture")


def part_from_options(options: dict, dp: DeburrParams) -> Part:
    """A part from reset options; missing keys take the middle of their range (no burrs, no robot
    error). Bad values raise ValueError naming ``options[key]``."""
    unknown = set(options) - set(PART_OPTION_KEYS)
    if unknown:
        raise ValueError(f"unknown reset options: {sorted(unknown)}")
    mid = _mid
    values = {"burrs": np.zeros((0, 3)), "specific_energy": mid(dp.specific_energy_range),
              "force_ratio": mid(dp.force_ratio_range), "oscillation": (0.0, 1.0, 0.0), "fixture": (0.0, 0.0)}
    values.update(options)
    return Part(**values)


def initial_surface(x: np.ndarray, part: Part, dp: DeburrParams) -> np.ndarray:
    """s0(x) [m]: the apex y_a minus the burr height h(x) (half-sine bumps), module docstring."""
    return -dp.apex_depth - burr_height(x, part)


def burr_height(x: np.ndarray, part: Part) -> np.ndarray:
    """h(x) [m]: the burrs' protrusion beyond the apex (the highest where burrs overlap)."""
    h = np.zeros_like(x, dtype=float)
    for start, length, height in part.burrs:
        inside = (x >= start) & (x <= start + length)
        if length > 0:
            h[inside] = np.maximum(h[inside], height * np.sin(math.pi * (x[inside] - start) / length))
    return h


# the packed constants (C_*) and state (S_*) of _process_force; DeburrProcess names them
(C_XB0, C_VF, C_E0, C_E1, C_AMP, C_W, C_PHASE, C_R, C_KC, C_CELL, C_WB, C_TS, C_WF, C_J, C_KAPPA, C_U, C_APEX, C_DT,
 C_PASS, C_PROG_RAMP, C_EXIT_RAMP, N_CONST) = range(22)
(S_OMEGA, S_STALLS, S_STALLED, S_FAULTED, S_TOOL_X, S_TOOL_Y, S_BASE_X, S_BASE_Y, S_TOOL_X_MAX, S_REMOVAL, S_FT, S_FN,
 N_STATE) = range(13)


@numba.njit(cache=True)
def _base_position(c, t):  # pragma: no cover
    """Eq. (2) [m]: the robot's base in the part frame at time t [s]."""
    xb = c[C_XB0] + c[C_VF] * t
    return xb, c[C_E0] + c[C_E1] * xb + c[C_AMP] * math.sin(c[C_W] * t + c[C_PHASE])


@numba.njit(cache=True)
def program_scale(c, st):  # pragma: no cover
    """The robot program's scale of the normal command r_n (0..1) at the wheel front's position x along the edge
    (``st[S_TOOL_X]``, the base plus the deflection, at the last physics step): 0 before the part, ramping to 1
    over the first ``program_ramp`` of the edge, to 0 over the last ``exit_ramp``, 0 past the end. The
    simulator applies it to r_n at the start of every 1 ms control period (``rcc.sim._periods_kernel``), as a
    robot controller updates its program at its own rate, not at an agent's."""
    x, L = st[S_TOOL_X], c[C_PASS]
    if x >= L:
        return 0.0
    rho_out = min((L - x) / c[C_EXIT_RAMP], 1.0) if c[C_EXIT_RAMP] > 0 else 1.0
    return min(min(max(x / c[C_PROG_RAMP], 0.0), 1.0), rho_out)


@numba.njit(cache=True)
def _fault(st):  # pragma: no cover
    st[S_FAULTED] = 1.0
    st[S_FT] = st[S_FN] = 0.0
    return 0.0, 0.0


@numba.njit(cache=True)
def _process_force(c, st, s, fin_top, x, y, t):  # pragma: no cover
    """One physics step of the process (the only implementation; :meth:`DeburrProcess.force` and the
    simulator's compiled loop): the tool at endpoint (x, y) [m] at time t [s], eqs. (2)-(5) of the module
    docstring. Updates the state ``st`` and the profile ``s``; returns the force on the tool [N]. A
    non-finite tool position, law or result sets the fault flag and returns no force."""
    xb, yb = _base_position(c, t)
    xt, yt = xb + x, yb + y
    st[S_BASE_X], st[S_BASE_Y], st[S_TOOL_X], st[S_TOOL_Y] = xb, yb, xt, yt
    st[S_REMOVAL] = 0.0
    if not (math.isfinite(xt) and math.isfinite(yt)):
        return _fault(st)
    if xt > st[S_TOOL_X_MAX]:
        st[S_TOOL_X_MAX] = xt
    omega = st[S_OMEGA]
    if omega > 0.0:
        # force per unit removal rate: eq. (3) at Q = 1 m^3/s (the law is linear in Q)
        fn_per_q = grinding_forces(c[C_U], 1.0, omega * c[C_R], c[C_KAPPA])[1]
    else:
        fn_per_q = math.inf
    if not fn_per_q > 0.0:  # NaN (or a non-positive law): never treated as a stalled wheel
        return _fault(st)
    fn, vol = _contact_kernel(s, fin_top, c[C_APEX], c[C_WB], c[C_CELL], xt, yt, c[C_R], c[C_KC], c[C_DT], fn_per_q)
    ft = fn / c[C_KAPPA]
    st[S_REMOVAL] = vol / c[C_DT]
    # eq. (5), semi-implicit in the motor's speed term
    Ts, J, dt = c[C_TS], c[C_J], c[C_DT]
    w_new = (omega + dt / J * (Ts - ft * c[C_R])) / (1.0 + dt * Ts / (J * c[C_WF]))
    if w_new <= 0.0:
        w_new = 0.0
        if st[S_STALLED] == 0.0:
            st[S_STALLS] += 1.0
        st[S_STALLED] = 1.0
    else:
        st[S_STALLED] = 0.0
    st[S_OMEGA] = w_new
    if not (math.isfinite(fn) and math.isfinite(ft) and math.isfinite(w_new)):
        return _fault(st)
    st[S_FT], st[S_FN] = ft, fn
    return -ft, -fn                      # on the tool: against the feed, away from the part


def _state_property(index: int, kind: type, doc: str) -> property:
    return property(lambda self: kind(self._st[index]), doc=doc)


class DeburrProcess(Environment):
    """The part and the spindle as the environment of :class:`~impedance_envs.rcc.sim.RccSim`
    (module docstring). ``dt`` [s] is the physics step at which :meth:`force` is called. The process
    state is one packed array (``_st``, read through the properties below) and the profile ``s``, both
    advanced by :func:`_process_force`."""

    def __init__(self, dp: DeburrParams, part: Part, dt: float = 1.0e-3):
        _check_positive("DeburrProcess", "dt", dt)
        self.dp = dp
        self.part = part
        self.dt = float(dt)
        n = int(round(dp.pass_length / dp.cell)) + 1
        self.x = np.arange(n) * dp.cell
        self.fin_top = initial_surface(self.x, part, dp)
        self.s0 = self.fin_top.copy()
        self._s = self.s0.copy()
        c = np.zeros(N_CONST)
        amp, freq, phase = part.oscillation
        c[[C_XB0, C_VF, C_E0, C_E1, C_AMP, C_W, C_PHASE]] = (-dp.lead_in, dp.feed_speed, *part.fixture, amp,
                                                              2 * math.pi * freq, phase)
        c[[C_R, C_KC, C_CELL, C_WB, C_TS, C_WF, C_J]] = (dp.wheel_radius, dp.contact_stiffness, dp.cell, dp.burr_width,
                                                         dp.spindle_stall_torque, dp.free_speed, dp.spindle_inertia)
        c[[C_KAPPA, C_U, C_APEX, C_DT]] = (part.force_ratio, part.specific_energy, -dp.apex_depth, self.dt)
        c[[C_PASS, C_PROG_RAMP, C_EXIT_RAMP]] = (dp.pass_length, dp.program_ramp, dp.exit_ramp)
        self._c = c
        self._st = np.zeros(N_STATE)
        self.reset()

    @property
    def s(self) -> np.ndarray:
        """The profile: the cut level s(x) [m] at the cells ``x`` (one array for the process's life; the
        simulator's compiled loop writes into it)."""
        return self._s

    def reset(self) -> None:
        dp = self.dp
        self._s[:] = self.s0
        st = self._st
        st[:] = 0.0
        st[S_OMEGA] = dp.free_speed
        st[S_TOOL_X] = st[S_BASE_X] = st[S_TOOL_X_MAX] = -dp.lead_in

    omega = _state_property(S_OMEGA, float, "Spindle speed omega [rad/s].")
    stalls = _state_property(S_STALLS, int, "Number of stalls so far (omega reached 0).")
    stalled = _state_property(S_STALLED, bool, "Whether the spindle is stalled now.")
    faulted = _state_property(S_FAULTED, bool, "A non-finite state reached the process (the env flags divergence).")
    tool_x_max = _state_property(S_TOOL_X_MAX, float, "Furthest position of the tool point along the edge [m].")
    removal_rate = _state_property(S_REMOVAL, float, "Q of the last physics step [m^3/s].")

    @property
    def tool(self) -> tuple[float, float]:
        """The tool point (the wheel's front) in the part frame [m], at the last physics step."""
        return float(self._st[S_TOOL_X]), float(self._st[S_TOOL_Y])

    @property
    def base(self) -> tuple[float, float]:
        """The robot's base in the part frame [m], eq. (2), at the last physics step."""
        return float(self._st[S_BASE_X]), float(self._st[S_BASE_Y])

    @property
    def forces(self) -> tuple[float, float]:
        """(F_t, F_n) [N] the tool exerts on the part at the last physics step (0 on a fault)."""
        return float(self._st[S_FT]), float(self._st[S_FN])

    def base_position(self, t: float) -> tuple[float, float]:
        """Eq. (2) [m]."""
        return _base_position(self._c, t)

    @property
    def spindle_speed_ratio(self) -> float:
        """omega / omega_f."""
        return self.omega / self.dp.free_speed

    def program_scale(self) -> float:
        """The robot program's scale of r_n now (:func:`program_scale`)."""
        return program_scale(self._c, self._st)

    def force(self, x, y, vx, vy, t):
        return _process_force(self._c, self._st, self.s, self.fin_top, x, y, t)

    # -- evaluation ----------------------------------------------------------------------------
    def surface_error(self) -> np.ndarray:
        """Final cut level minus the commanded line along the edge [m] (>0: over-cut, <0: material left)."""
        return self.s.copy()

    def nominal_normal_force(self) -> float:
        """F_n [N] of cutting this part's edge break (no burr) at the feed speed, eq. (3)."""
        return self.dp.nominal_normal_force(self.part.specific_energy, self.part.force_ratio)
