"""The compiled agent step of the RCC envs (the one implementation of their per-step equations).

One agent step of ``RccContact-v0`` or ``RccDeburr-v0`` is: map the action to the compensator H and its corner
(:func:`_act`, the maps of :mod:`~impedance_envs.rcc.envs.base`), run ``frame_skip`` control periods
(:func:`impedance_envs.rcc.sim._periods_kernel`), then the env's bookkeeping, reward terms and observation
(:func:`contact_finish`, :func:`deburr_finish`). :func:`contact_step` and :func:`deburr_step` do all three in one
call (the single env on the compiled loop); the Python simulator loop (``RccSim(compiled=False)``) and the
batched env call the pieces around their own periods, so every path runs the same arithmetic.

Each env keeps its numbers in one float64 vector ``e`` (offsets ``E_*`` shared, ``C_*`` RccContact, ``D_*``
RccDeburr): constants set at construction or reset, and the episode's state. The simulator's numbers are read
through its address row (``ptr``, :attr:`impedance_envs.rcc.sim.RccSim.address_row`). The per-step history the
end-of-episode metrics need (RccContact's normal forces, RccDeburr's normal forces) goes into a float64 buffer
``hist`` that the env grows in Python (at most one entry per step).

The batched envs (:mod:`~impedance_envs.rcc.envs.vector`) run whole steps of many envs in one call,
:func:`contact_step_batch` and :func:`deburr_step_batch`: per env the single env's step function above, threads
over the envs, each env's vectors found through a row of addresses (``B_*``) as the simulator's are.
"""

from __future__ import annotations

import math

import numba

from impedance_envs.rcc import deburr as rcc_deburr
from impedance_envs.rcc.sim import (
    A_F,
    A_N_PROF,
    A_NQ,
    A_NV,
    A_PROF_S,
    A_QPOS,
    A_QVEL,
    A_XPOS_E,
    A_ENV_S,
    A_N_ENV_S,
    N_F,
    O_PP,
    O_PR,
    O_SS,
    O_ST,
    P_NX,
    P_NY,
    S_DIVERGED,
    S_FY,
    S_TIME,
    _f64_ptr,
    _periods_kernel,
)

# shared: constants (action maps, the frame) and the applied schedule
(E_HMAX_N, E_HMAX_T, E_LOG_LO, E_LOG_HI, E_TWO_PI, E_TEN, E_PERIOD, E_FRAME_SKIP, E_N_STEPS, E_H_N_MAX, E_H_T_MAX,
 E_STEP, E_H_N, E_H_T, E_CORNER, E_A2, E_A_CORNER, N_COMMON) = range(18)
# RccContact: ramp, target force, contact tracking and the length of the force history
(C_SPEED, C_CMD_MAX, C_F, C_F_PREV, C_CONTACT, C_SEPARATIONS, C_N_HIST, N_CONTACT) = range(N_COMMON, N_COMMON + 8)
# RccDeburr: the program's preload (its scale is the process's, rcc.deburr.program_scale), observation scales,
# profile bookkeeping and the length of the force history
(D_DEPTH, D_INV_F_NOM, D_PASS, D_LEAD_IN, D_CELL, D_RADIUS, D_FINAL_MARGIN, D_INV_TOL,
 D_N_X, D_F_LIM, D_MAX_STEPS, D_FREE_SPEED, D_FINAL, D_STALLS_SEEN, D_W_MIN, D_N_HIST,
 N_DEBURR) = range(N_COMMON, N_COMMON + 17)

OBS_BOUND = 10.0

# the batched step's row of one env's step arrays: the env vector ``e``, the force history ``hist`` (address and
# length) and RccDeburr's scratch (address and length)
B_E, B_HIST, B_N_HIST, B_SCRATCH, B_N_SCRATCH, N_B = range(6)
#: the types of the values :func:`contact_finish` returns (a batched step's output row: these, then the step count)
CONTACT_FINISH_TYPES = (float, bool, bool, float, float, float, float, float, float, int)
#: the types of the values :func:`deburr_finish` returns (a batched step's output row: these, then the step count)
DEBURR_FINISH_TYPES = (float, bool, bool, bool, bool, float, float, float, float, float, float, int)


@numba.njit(cache=True, inline="always")
def _clip_obs(v):  # pragma: no cover
    """An observation entry clipped to [-10, 10]; a non-finite entry (never expected) -> 0."""
    if v > -OBS_BOUND:
        return v if v < OBS_BOUND else OBS_BOUND
    return -OBS_BOUND if v == v else 0.0


@numba.njit(cache=True, inline="always")
def _min(a, b):  # pragma: no cover
    """Python's ``min(a, b)`` (the first unless the second is smaller)."""
    return b if b < a else a


@numba.njit(cache=True, inline="always")
def _max(a, b):  # pragma: no cover
    """Python's ``max(a, b)`` (the first unless the second is larger)."""
    return b if b > a else a


@numba.njit(cache=True)
def pairwise_sum(a, i0, n):  # pragma: no cover
    """Sum of ``a[i0:i0 + n]`` in numpy's summation order (``np.sum`` of a contiguous float64 array: pairwise,
    blocks of 128 with 8 accumulators), so a reduction moved into compiled code keeps its bits."""
    if n < 8:
        res = 0.0
        for i in range(i0, i0 + n):
            res += a[i]
        return res
    if n <= 128:
        r0, r1, r2, r3 = a[i0], a[i0 + 1], a[i0 + 2], a[i0 + 3]
        r4, r5, r6, r7 = a[i0 + 4], a[i0 + 5], a[i0 + 6], a[i0 + 7]
        i = i0 + 8
        end8 = i0 + n - n % 8
        while i < end8:
            r0 += a[i]
            r1 += a[i + 1]
            r2 += a[i + 2]
            r3 += a[i + 3]
            r4 += a[i + 4]
            r5 += a[i + 5]
            r6 += a[i + 6]
            r7 += a[i + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < i0 + n:
            res += a[i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return pairwise_sum(a, i0, n2) + pairwise_sum(a, i0 + n2, n - n2)


@numba.njit(cache=True)
def _act(e, a0, a1, a2):  # pragma: no cover
    """Apply an action already clipped to [-1, 1] (the maps of :mod:`~impedance_envs.rcc.envs.base`):
    H_n, H_t [m/N], the normal corner [rad/s] and its per-period low-pass coefficient."""
    lo, hi = e[E_LOG_LO], e[E_LOG_HI]
    h_n = e[E_HMAX_N] * 0.5 * (a0 + 1.0)
    h_t = e[E_HMAX_T] * 0.5 * (a1 + 1.0)
    corner = e[E_TWO_PI] * e[E_TEN] ** (lo + 0.5 * (a2 + 1.0) * (hi - lo))
    e[E_H_N], e[E_H_T], e[E_CORNER], e[E_A2] = h_n, h_t, corner, a2
    e[E_A_CORNER] = 1.0 - math.exp(-corner * e[E_PERIOD])


@numba.njit(cache=True)
def _sim_arrays(ptr):  # pragma: no cover
    """The simulator's packed vector split as RccSim keeps it: controller constants and state, physics
    constants, simulator state (layouts in :mod:`impedance_envs.rcc.sim`), and qpos, qvel, the endpoint."""
    f = numba.carray(_f64_ptr(ptr[A_F]), N_F)
    return (f[O_PR:O_ST], f[O_ST:O_PP], f[O_PP:O_SS], f[O_SS:N_F], numba.carray(_f64_ptr(ptr[A_QPOS]), ptr[A_NQ]),
            numba.carray(_f64_ptr(ptr[A_QVEL]), ptr[A_NV]), numba.carray(_f64_ptr(ptr[A_XPOS_E]), 3))


# -- RccContact ---------------------------------------------------------------------------------------------

@numba.njit(cache=True)
def contact_act(e, a0, a1, a2):  # pragma: no cover
    """The action, then the :meth:`RccSim.command` row of the step: ``frame_skip`` periods on the approach ramp."""
    _act(e, a0, a1, a2)
    return (int(e[E_FRAME_SKIP]), 0.0, 0.0, e[C_SPEED], e[C_CMD_MAX], e[E_H_T], e[E_H_N], e[E_A_CORNER])


@numba.njit(cache=True)
def contact_observe(ptr, e, obs):  # pragma: no cover
    """The observation of RccContact (class docstring of ``RccContactEnv``) into ``obs`` (float32)."""
    pr, st, pp, ss, qpos, qvel, xpos_e = _sim_arrays(ptr)
    xt, xn = xpos_e[0] - pp[P_NX], xpos_e[1] - pp[P_NY]
    vn = qvel[2] * pr[4]  # the tachometer: J22 dq4
    ft, fn = st[0], st[1]
    F = e[C_F]
    r_n = _min(e[C_SPEED] * ss[S_TIME], e[C_CMD_MAX])  # ramp_command at the simulator's time
    v = (xn / 1e-3, vn / 0.05, fn / 2.0, F / 2.0, (fn - F) / F, r_n / e[C_CMD_MAX], e[E_H_N] / e[E_H_N_MAX],
         e[E_H_T] / e[E_H_T_MAX], e[E_A2], e[E_STEP] / e[E_N_STEPS], xt / 1e-3, ft / 2.0)
    for i in range(12):
        obs[i] = _clip_obs(v[i])


@numba.njit(cache=True)
def contact_finish(ptr, e, hist, obs):  # pragma: no cover
    """The rest of an RccContact step once its periods ran: the step count, the contact state (contact read from
    the wall's force law; a separation is a loss of contact after the force first exceeded F*/2), the force
    history, the reward terms but the success term, and the observation (zeros on divergence). Returns
    (Fn, diverged, truncated, reward_force, reward_chatter, reward_separation, reward_diverged, H_n, H_t,
    length of the force history)."""
    pr, st, pp, ss, qpos, qvel, xpos_e = _sim_arrays(ptr)
    e[E_STEP] += 1.0
    fn = st[1]
    diverged = ss[S_DIVERGED] != 0.0 or not math.isfinite(fn)
    F, N = e[C_F], e[E_N_STEPS]
    separated = False
    if not diverged:
        f_wall = -ss[S_FY]
        if fn > 0.5 * F and f_wall > 0.0:
            e[C_CONTACT] = 1.0
        elif e[C_CONTACT] != 0.0 and f_wall <= 0.0:
            e[C_SEPARATIONS] += 1.0
            e[C_CONTACT] = 0.0
            separated = True
        n = int(e[C_N_HIST])
        hist[n] = fn
        e[C_N_HIST] = n + 1
    truncated = (not diverged) and e[E_STEP] >= N
    if diverged:
        r_force = r_chat = 0.0
        r_div = -10.0
    else:
        r_force = -_min(abs(fn - F) / F, 2.0) / N
        r_chat = -0.5 * _min(abs(fn - e[C_F_PREV]) / F, 2.0) / N
        r_div = 0.0
        e[C_F_PREV] = fn
    if diverged:
        obs[:] = 0.0
    else:
        contact_observe(ptr, e, obs)
    return (fn, diverged, truncated, r_force, r_chat, -0.2 if separated else 0.0, r_div, e[E_H_N], e[E_H_T],
            int(e[C_N_HIST]))


@numba.njit(cache=True)
def contact_step(ptr, e, hist, a0, a1, a2, obs):  # pragma: no cover
    """One RccContact step on the compiled loop: :func:`contact_act`, the periods, :func:`contact_finish`."""
    n, r_t, r_n, rate, r_max, h_t, h_n, a_c = contact_act(e, a0, a1, a2)
    _periods_kernel(ptr, n, r_t, r_n, rate, r_max, h_t, h_n, a_c)
    return contact_finish(ptr, e, hist, obs)


# -- RccDeburr ----------------------------------------------------------------------------------------------

@numba.njit(cache=True)
def deburr_act(ptr, e, a0, a1, a2):  # pragma: no cover
    """The action, then the :meth:`RccSim.command` row of the step: ``frame_skip`` periods at the robot
    program's normal preload, which the simulator scales in every period by the program at the wheel front's
    position (:func:`impedance_envs.rcc.deburr.program_scale`)."""
    _act(e, a0, a1, a2)
    return (int(e[E_FRAME_SKIP]), 0.0, e[D_DEPTH], 0.0, math.inf, e[E_H_T], e[E_H_N], e[E_A_CORNER])


@numba.njit(cache=True)
def deburr_observe(ptr, e, obs):  # pragma: no cover
    """The observation of RccDeburr (class docstring of ``RccDeburrEnv``) into ``obs`` (float32)."""
    pr, st, pp, ss, qpos, qvel, xpos_e = _sim_arrays(ptr)
    env_s = numba.carray(_f64_ptr(ptr[A_ENV_S]), ptr[A_N_ENV_S])
    xt, xn = xpos_e[0] - pp[P_NX], xpos_e[1] - pp[P_NY]
    vt, vn = qvel[0] * pr[3], qvel[2] * pr[4]  # the tachometers: J11 dq1, J22 dq4
    ft, fn = st[0], st[1]
    progress = (env_s[rcc_deburr.S_BASE_X] + e[D_LEAD_IN]) / (e[D_PASS] + 2 * e[D_LEAD_IN])
    f = e[D_INV_F_NOM]
    v = (xt / 1e-3, xn / 1e-3, vt / 0.02, vn / 0.02, 2.0 * ft * f, fn * f, progress,
         env_s[rcc_deburr.S_OMEGA] / e[D_FREE_SPEED], e[E_H_N] / e[E_H_N_MAX], e[E_H_T] / e[E_H_T_MAX], e[E_A2],
         st[2] * f)
    for i in range(12):
        obs[i] = _clip_obs(v[i])


@numba.njit(cache=True)
def _surface_sum(s, i0, i1, inv_tol, buf):  # pragma: no cover
    """``np.sum(np.minimum(np.abs(s[i0:i1]) * inv_tol, 5.0))`` in numpy's order (``buf``: scratch)."""
    for i in range(i0, i1):
        v = abs(s[i]) * inv_tol
        buf[i] = 5.0 if v > 5.0 else v  # np.minimum: NaN stays NaN
    return 0.0 + pairwise_sum(buf, i0, i1 - i0)


@numba.njit(cache=True)
def deburr_finish(ptr, e, hist, scratch, obs):  # pragma: no cover
    """The rest of an RccDeburr step once its periods ran (``RccDeburrEnv`` docstring, ## Rewards and ## Episode
    End): divergence (any non-finite number the step reads, or a fault of the process), completion, the profile
    cells now final (behind the wheel's rear edge at its furthest; all once the pass is complete) and the new
    stalls into the reward terms, the force history and the slowest spindle, the observation (zeros on
    divergence). Returns (reward, diverged, completed, truncated, stalled, reward_surface, reward_stall,
    reward_force, reward_diverged, H_n, H_t, length of the force history)."""
    pr, st, pp, ss, qpos, qvel, xpos_e = _sim_arrays(ptr)
    env_s = numba.carray(_f64_ptr(ptr[A_ENV_S]), ptr[A_N_ENV_S])
    s = numba.carray(_f64_ptr(ptr[A_PROF_S]), ptr[A_N_PROF])
    e[E_STEP] += 1.0
    ft, fn = st[0], st[1]
    finite = (env_s[rcc_deburr.S_FAULTED] == 0.0 and math.isfinite(ft) and math.isfinite(fn)
              and math.isfinite(st[2]) and math.isfinite(env_s[rcc_deburr.S_OMEGA]))
    for i in range(qpos.shape[0]):
        finite = finite and math.isfinite(qpos[i])
    for i in range(qvel.shape[0]):
        finite = finite and math.isfinite(qvel[i])
    diverged = ss[S_DIVERGED] != 0.0 or not finite
    x_max = env_s[rcc_deburr.S_TOOL_X_MAX]
    completed = (not diverged) and x_max >= e[D_PASS] + e[D_LEAD_IN]
    n_x = int(e[D_N_X])
    new_final = int(math.floor((x_max - e[D_RADIUS] - e[D_FINAL_MARGIN]) / e[D_CELL])) + 1
    new_final = min(max(new_final, 0), n_x)
    final = int(e[D_FINAL])
    surf = 0.0
    if new_final > final and not diverged:
        surf = -_surface_sum(s, final, new_final, e[D_INV_TOL], scratch) / n_x
        final = new_final
    if completed and final < n_x:  # the wheel has left the part: every remaining cell is final
        surf -= _surface_sum(s, final, n_x, e[D_INV_TOL], scratch) / n_x
        final = n_x
    e[D_FINAL] = final
    stalls = env_s[rcc_deburr.S_STALLS]
    r_stall = -1.0 * (stalls - e[D_STALLS_SEEN])
    e[D_STALLS_SEEN] = stalls
    lim = e[D_F_LIM]
    if diverged:
        r_force, r_div = 0.0, -10.0
    else:
        r_force = -_min(_max(fn - lim, 0.0) / lim, 5.0) / e[E_N_STEPS] if fn > lim else 0.0
        r_div = 0.0
        n = int(e[D_N_HIST])
        hist[n] = fn
        e[D_N_HIST] = n + 1
        e[D_W_MIN] = _min(e[D_W_MIN], env_s[rcc_deburr.S_OMEGA] / e[D_FREE_SPEED])
    truncated = not (diverged or completed) and e[E_STEP] >= e[D_MAX_STEPS]
    if diverged:
        obs[:] = 0.0
    else:
        deburr_observe(ptr, e, obs)
    return (surf + r_stall + r_force + r_div, diverged, completed, truncated, env_s[rcc_deburr.S_STALLED] != 0.0,
            surf, r_stall, r_force, r_div, e[E_H_N], e[E_H_T], int(e[D_N_HIST]))


@numba.njit(cache=True)
def deburr_step(ptr, e, hist, scratch, a0, a1, a2, obs):  # pragma: no cover
    """One RccDeburr step on the compiled loop: :func:`deburr_act`, the periods, :func:`deburr_finish`."""
    n, r_t, r_n, rate, r_max, h_t, h_n, a_c = deburr_act(ptr, e, a0, a1, a2)
    _periods_kernel(ptr, n, r_t, r_n, rate, r_max, h_t, h_n, a_c)
    return deburr_finish(ptr, e, hist, scratch, obs)


# -- batched steps ------------------------------------------------------------------------------------------

@numba.njit(cache=True, parallel=True)
def contact_step_batch(ptrs, bufs, rows, actions, obs, out):  # pragma: no cover
    """:func:`contact_step` for the envs ``rows`` (threads over them): env ``i`` with simulator address row
    ``ptrs[i]``, step arrays at ``bufs[i]`` (B_*), action ``actions[i]`` (float64, already checked), observation
    into ``obs[i]`` and the returned values (CONTACT_FINISH_TYPES), then the step count, into ``out[i]``."""
    for j in numba.prange(rows.shape[0]):
        i = rows[j]
        b = bufs[i]
        e = numba.carray(_f64_ptr(b[B_E]), N_CONTACT)
        hist = numba.carray(_f64_ptr(b[B_HIST]), b[B_N_HIST])
        r = contact_step(ptrs[i], e, hist, actions[i, 0], actions[i, 1], actions[i, 2], obs[i])
        o = out[i]
        o[0], o[1], o[2], o[3], o[4], o[5], o[6], o[7], o[8], o[9] = r
        o[10] = e[E_STEP]


@numba.njit(cache=True, parallel=True)
def deburr_step_batch(ptrs, bufs, rows, actions, obs, out):  # pragma: no cover
    """:func:`deburr_step` for the envs ``rows``, as :func:`contact_step_batch` (DEBURR_FINISH_TYPES)."""
    for j in numba.prange(rows.shape[0]):
        i = rows[j]
        b = bufs[i]
        e = numba.carray(_f64_ptr(b[B_E]), N_DEBURR)
        hist = numba.carray(_f64_ptr(b[B_HIST]), b[B_N_HIST])
        scratch = numba.carray(_f64_ptr(b[B_SCRATCH]), b[B_N_SCRATCH])
        r = deburr_step(ptrs[i], e, hist, scratch, actions[i, 0], actions[i, 1], actions[i, 2], obs[i])
        o = out[i]
        o[0], o[1], o[2], o[3], o[4], o[5], o[6], o[7], o[8], o[9], o[10], o[11] = r
        o[12] = e[E_STEP]
