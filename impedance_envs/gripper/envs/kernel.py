"""The compiled agent step shared by the single and the batched gripper environments.

One agent period of one gripper is :func:`_step_one`: map the action to gains and commands around the analog
baseline's schedule, integrate with :func:`impedance_envs.gripper.dynamics.advance` (the one copy of the
physics), read the sensors with :func:`~impedance_envs.gripper.dynamics.readout`, run the baseline schedule
(:func:`~impedance_envs.gripper.control.close_to_force_step`) for the next period, then write the
observation, the reward terms, the ``INFO`` block (the privileged quantities of the info dict) and one row of
the episode history. :func:`step_serial` (single env) and :func:`step_parallel` (batched, threads over envs)
both loop over that one function, so a row of the batch and a single env with the same seed step bit for bit
alike (tested). Each row integrates with its own physics step and substep count (task entries ``T.H``,
``T.NSUB``, set at reset from the object), so the rows of a batch may differ.

The task's own observation entries and reward terms are its module's compiled helpers (``grasp.observe``,
``grasp.reward``, ...), called here by the task id of the configuration vector. The packed vectors' layouts
are :mod:`impedance_envs.gripper.layout`.
"""

from __future__ import annotations

import math

import numba as nb

from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.control import close_to_force_step
from impedance_envs.gripper.envs import grasp, position, transport
from impedance_envs.gripper.layout import (ACT, INFO, KIND, N_REWARD, OC, PRIV, REW_DIVERGED, SLOT, TASK_GRASP,
                                           TASK_TRANSPORT, H, K, R, S, T)
from impedance_envs.gripper.params import FULLY_OPEN
from impedance_envs.gripper.quantize import dac_round, mdac_round


@nb.njit(cache=True, inline="always")
def _clip(v, lo, hi):
    if v < lo:
        return lo
    if v > hi:
        return hi
    return v


@nb.njit(cache=True, error_model="numpy")
def apply_action(act, slots, kinds, p0, p1, base, k, out):
    """Commands and gains (u1, u2, a, b, c, d, e, f) for one period: the baseline ``base`` with each action
    dimension applied to its slot, then clipped to the hardware ranges and rounded to the DAC/MDAC grids."""
    for j in range(len(SLOT)):
        out[j] = base[j]
    for j in range(act.shape[0]):
        x = act[j]
        if not (x == x):
            x = 0.0
        x = _clip(x, -1.0, 1.0)
        s = int(slots[j])
        kind = int(kinds[j])
        if kind == KIND.ABS_LOG:
            out[s] = p0[j] * math.exp(0.5 * (x + 1.0) * p1[j])
        elif kind == KIND.ABS_LIN:
            out[s] = p0[j] + 0.5 * (x + 1.0) * p1[j]
        elif kind == KIND.RES_LOG:
            out[s] = base[s] * math.exp(x * p0[j])
        else:
            out[s] = base[s] + x * p0[j]
    # hardware ranges (Sec. II); f >= -c/2 keeps the common-mode stiffness c + 2f >= 0 (eqs. (14)-(15)),
    # e >= -b/2 the common-mode damping b + 2e >= 0
    out[SLOT.U1] = _clip(out[SLOT.U1], k[K.U1LO], k[K.U1HI])
    out[SLOT.U2] = _clip(out[SLOT.U2], k[K.U2LO], k[K.U2HI])
    out[SLOT.A] = _clip(out[SLOT.A], k[K.AMIN], 0.0)
    out[SLOT.B] = _clip(out[SLOT.B], 0.0, k[K.BMAX])
    out[SLOT.C] = _clip(out[SLOT.C], 0.0, k[K.CMAX])
    out[SLOT.D] = _clip(out[SLOT.D], -k[K.DMAX], k[K.DMAX])
    out[SLOT.E] = _clip(out[SLOT.E], -0.5 * out[SLOT.B], k[K.EMAX])
    out[SLOT.F] = _clip(out[SLOT.F], -0.5 * out[SLOT.C], k[K.FMAX])
    bits = k[K.GAIN_BITS]
    if bits > 0:
        levels = 2.0 ** bits - 1.0
        out[SLOT.B] = mdac_round(out[SLOT.B], k[K.BMAX], levels, False)
        out[SLOT.C] = mdac_round(out[SLOT.C], k[K.CMAX], levels, False)
        out[SLOT.E] = mdac_round(out[SLOT.E], k[K.EMAX], levels, True)
        out[SLOT.F] = mdac_round(out[SLOT.F], k[K.FMAX], levels, True)
    lsb = k[K.CMD_LSB]
    if lsb > 0.0:
        out[SLOT.U1] = dac_round(out[SLOT.U1], lsb)
        out[SLOT.U2] = dac_round(out[SLOT.U2], lsb)


@nb.njit(cache=True, error_model="numpy")
def _observe(x, o, applied, t, n1, n2, k, task, p, obs):
    """Observation vector (see the env docstrings for the table): what the hardware senses, scaled to O(1)."""
    ifo = 1.0 / FULLY_OPEN
    obs[OC.POS1] = (x[S.X1] + n1) * ifo
    obs[OC.POS2] = (x[S.X2] + n2) * ifo
    obs[OC.VEST1] = o[dyn.O_VEST1] / k[K.VSCALE]
    obs[OC.VEST2] = o[dyn.O_VEST2] / k[K.VSCALE]
    obs[OC.AEST1] = o[dyn.O_AEST1] / k[K.ASCALE]
    obs[OC.AEST2] = o[dyn.O_AEST2] / k[K.ASCALE]
    obs[OC.IA1] = o[dyn.O_IA1] / p[dyn.P_IMAX]
    obs[OC.IA2] = o[dyn.O_IA2] / p[dyn.P_IMAX]
    obs[OC.V1] = o[dyn.O_V1] / p[dyn.P_VMAX]
    obs[OC.V2] = o[dyn.O_V2] / p[dyn.P_VMAX]
    obs[OC.U1] = applied[SLOT.U1] * ifo
    obs[OC.U2] = applied[SLOT.U2] * ifo
    obs[OC.A] = applied[SLOT.A] / -k[K.AMIN]
    obs[OC.B] = applied[SLOT.B] / k[K.BMAX]
    obs[OC.C] = applied[SLOT.C] / k[K.CMAX]
    obs[OC.D] = applied[SLOT.D] / k[K.DMAX] if k[K.DMAX] > 0.0 else 0.0
    obs[OC.E] = applied[SLOT.E] / k[K.EMAX]
    obs[OC.F] = applied[SLOT.F] / k[K.FMAX]
    # the task's own entries (its module's helper), then the time and the privileged entries
    tid = k[K.TASK]
    if tid == TASK_GRASP:
        j = grasp.observe(task, k, obs)
    elif tid == TASK_TRANSPORT:
        j = transport.observe(task, k, obs)
    else:
        j = position.observe(task, k, obs)
    obs[j] = t / k[K.DURATION]
    j += 1
    if k[K.PRIV] > 0.0:
        obs[j + PRIV.FL] = o[dyn.O_FL] / k[K.FSCALE]
        obs[j + PRIV.FR] = o[dyn.O_FR] / k[K.FSCALE]
        obs[j + PRIV.XB] = x[S.XB] * ifo
        obs[j + PRIV.VB] = x[S.VB] / k[K.VSCALE]
        if p[dyn.P_BALL] > 0.0:
            obs[j + PRIV.RADIUS] = p[dyn.P_R] / 0.025
            obs[j + PRIV.MASS] = p[dyn.P_M3]
            obs[j + PRIV.LOG_K] = (math.log10(p[dyn.P_K3]) - 4.0) / 2.0
            obs[j + PRIV.LOG_P] = math.log10(max(p[dyn.P_P3], 1e-3)) / 2.0
        else:
            for i in range(PRIV.RADIUS, len(PRIV)):
                obs[j + i] = 0.0


@nb.njit(cache=True, inline="always")
def _write_info(x, out, task, info):
    """The ``INFO`` block (layout ``INFO``): the true quantities of ``info["privileged"]`` and the divergence flag."""
    info[INFO.FL] = out[dyn.O_FL]
    info[INFO.FR] = out[dyn.O_FR]
    info[INFO.X1] = x[S.X1]
    info[INFO.X2] = x[S.X2]
    info[INFO.XB] = x[S.XB]
    info[INFO.VB] = x[S.VB]
    info[INFO.DIVERGED] = task[T.DIVERGED]


@nb.njit(cache=True, error_model="numpy")
def _step_one(x, aux, p, ss, sc, base, applied, act, slots, kinds, p0, p1, k, task, u, noise_ep, noise,
              rec_x, rec_o, rec_mode, hist, obs, rew, info, xbak, scratch, out):
    """One agent period of one gripper (see the module docstring). Returns True when the episode ended."""
    if task[T.DIVERGED] > 0.0 or task[T.STEP] >= task[T.DONE]:
        return True  # finished rows wait for their reset untouched
    h = task[T.H]
    nsub = int(task[T.NSUB])
    hold_steps = int(task[T.HOLD])
    # 1. action -> commands and gains for this period
    apply_action(act, slots, kinds, p0, p1, base, k, applied)
    for i in range(nsub):
        u[i, 0] = applied[SLOT.U1]
        u[i, 1] = applied[SLOT.U2]
    g = applied[SLOT.A:SLOT.F + 1]  # gains a..f
    # 2. sensor noise of this period (held samples drawn at reset, one block per step)
    step = int(task[T.STEP])
    has_noise = k[K.NOISE] > 0.0
    if has_noise:
        hold = int(task[T.NOISE_HOLD])
        nh = (nsub + hold - 1) // hold
        for i in range(nsub):
            r = step * nh + i // hold
            noise[i, 0] = noise_ep[r, 0]
            noise[i, 1] = noise_ep[r, 1]
    # 3. integrate (records every substep only when asked: record_every_substep)
    sw0 = aux[dyn.A_SW1] + aux[dyn.A_SW2]
    aux[dyn.A_PK1] = 0.0
    aux[dyn.A_PK2] = 0.0
    for i in range(dyn.N_STATE):
        xbak[i] = x[i]
    t0 = aux[dyn.A_TIME]
    rec_every = 1 if rec_mode == 1 else 0
    nz = noise if has_noise else noise[:0]
    taken = dyn.advance(x, h, nsub, u, nz, g, p, hold_steps, aux, rec_every, rec_x, rec_o, 0)
    diverged = taken < nsub or aux[dyn.A_DIV] > 0.0
    if diverged:
        # never hand back a NaN state: the observation is the last finite one, the episode terminates
        for i in range(dyn.N_STATE):
            x[i] = xbak[i]
        aux[dyn.A_TIME] = t0 + nsub * h
        task[T.DIVERGED] = 1.0
    # 4. first impact (Sec. IV): first contact of either finger, peak until that finger separates; tracked at
    # every physics step by the core's bookkeeping (dynamics.A_FI_*), same definition as metrics.first_impact
    fi_before = task[T.FI_STATE]
    if not diverged:
        task[T.FI_STATE] = aux[dyn.A_FI_STATE]
        task[T.FI_SIDE] = aux[dyn.A_FI_SIDE]
        task[T.FI_TIME] = aux[dyn.A_FI_TIME]
        task[T.FI_PEAK] = aux[dyn.A_FI_PEAK]
    # 5. sensors at the end of the period, then the baseline schedule for the next one
    t = aux[dyn.A_TIME]
    n1 = noise[nsub - 1, 0] if has_noise else 0.0
    n2 = noise[nsub - 1, 1] if has_noise else 0.0
    dyn.readout(t, x, applied[SLOT.U1], applied[SLOT.U2], n1, n2, aux[dyn.A_HOLD1], aux[dyn.A_HOLD2],
                1 if hold_steps > 0 else 0, g, p, scratch, out)
    close_to_force_step(ss, sc, t, x[S.X1] + n1, x[S.X2] + n2, out[dyn.O_VEST1], out[dyn.O_VEST2], out[dyn.O_IA1],
                        out[dyn.O_IA2], base)
    # 6. observation, history, reward
    _observe(x, out, applied, t, n1, n2, k, task, p, obs)
    step += 1
    task[T.STEP] = step
    fl = out[dyn.O_FL]
    fr = out[dyn.O_FR]
    switches = aux[dyn.A_SW1] + aux[dyn.A_SW2] - sw0
    peak = max(aux[dyn.A_PK1], aux[dyn.A_PK2])
    if diverged:
        # the period is discarded (the state is the last finite one): its peak and switches, counted on the
        # non-physical substeps before the blow-up was flagged, are replaced by those of that state
        switches = 0.0
        peak = max(fl, fr)
    hr = hist[step]
    hr[H.TIME] = t
    hr[H.FL] = fl
    hr[H.FR] = fr
    hr[H.XB] = x[S.XB]
    hr[H.X1] = x[S.X1]
    hr[H.X2] = x[S.X2]
    hr[H.SWITCHES] = switches
    hr[H.PEAK] = peak
    hr[H.U1] = applied[SLOT.U1]
    hr[H.U2] = applied[SLOT.U2]
    for i in range(N_REWARD):
        rew[i] = 0.0
    # per-step terms carry 1/n (n = steps of the episode), so that their episode sums are episode means
    inv_n = 1.0 / task[T.DONE]
    done = diverged or step >= int(task[T.DONE])
    # the task's reward terms (its module's helper)
    tid = k[K.TASK]
    if tid == TASK_GRASP:
        grasp.reward(x, task, k, fl, fr, peak, switches, fi_before, done, diverged, inv_n, rew)
    elif tid == TASK_TRANSPORT:
        transport.reward(x, task, k, fl, fr, peak, switches, fi_before, done, diverged, inv_n, rew)
    else:
        position.reward(x, task, k, fl, fr, peak, switches, fi_before, done, diverged, inv_n, rew)
    for i in range(REW_DIVERGED):
        task[T.REW_SUM] += rew[i]
    if diverged:
        rew[REW_DIVERGED] = -k[K.W0 + REW_DIVERGED]
    _write_info(x, out, task, info)
    return done


# Per-env vectors live side by side in one (N, width) array ``ROWS`` (fewer kernel arguments: numba unboxes
# each argument on every call, ~0.1 us apiece); block j (layout R) of a row is ``row[off[j]:off[j + 1]]``.


@nb.njit(cache=True, inline="always")
def _block(row, off, j):
    return row[off[j]:off[j + 1]]


@nb.njit(cache=True, error_model="numpy")
def _step_row(row, off, act_cfg, k, u, noise_ep, noise, rec_x, rec_o, rec_mode, hist):
    return _step_one(_block(row, off, R.X), _block(row, off, R.AUX), _block(row, off, R.P), _block(row, off, R.SS),
                     _block(row, off, R.SC), _block(row, off, R.BASE), _block(row, off, R.APPLIED),
                     _block(row, off, R.ACT), act_cfg[ACT.SLOT], act_cfg[ACT.KIND], act_cfg[ACT.P0],
                     act_cfg[ACT.P1], k,
                     _block(row, off, R.TASK), u, noise_ep, noise, rec_x, rec_o, rec_mode, hist,
                     _block(row, off, R.OBS), _block(row, off, R.REW), _block(row, off, R.INFO),
                     _block(row, off, R.XBAK),
                     _block(row, off, R.SCRATCH), _block(row, off, R.OUT))


@nb.njit(cache=True, error_model="numpy")
def step_serial(ROWS, off, act_cfg, k, U, NOISE_EP, NOISE, REC_X, REC_O, rec_mode, HIST, DONE):
    """One agent period of every row, in order (the single env: N = 1)."""
    for i in range(ROWS.shape[0]):
        DONE[i] = _step_row(ROWS[i], off, act_cfg, k, U[i], NOISE_EP[i], NOISE[i], REC_X[i], REC_O[i], rec_mode,
                            HIST[i])


@nb.njit(cache=True, parallel=True, error_model="numpy")
def step_parallel(ROWS, off, act_cfg, k, U, NOISE_EP, NOISE, REC_X, REC_O, rec_mode, HIST, DONE):
    """:func:`step_serial` with the rows spread over numba's threads (the batched env)."""
    for i in nb.prange(ROWS.shape[0]):
        DONE[i] = _step_row(ROWS[i], off, act_cfg, k, U[i], NOISE_EP[i], NOISE[i], REC_X[i], REC_O[i], rec_mode,
                            HIST[i])


@nb.njit(cache=True, error_model="numpy")
def observe_reset(x, aux, p, ss, sc, base, applied, k, task, noise_ep, hist, obs, info, scratch, out):
    """After a reset: sensors at t = 0, the baseline's first period, the first observation and history row."""
    t = aux[dyn.A_TIME]
    n1 = noise_ep[0, 0] if k[K.NOISE] > 0.0 else 0.0
    n2 = noise_ep[0, 1] if k[K.NOISE] > 0.0 else 0.0
    for i in range(len(SLOT)):
        applied[i] = base[i]
    g = applied[SLOT.A:SLOT.F + 1]  # gains a..f
    dyn.readout(t, x, base[SLOT.U1], base[SLOT.U2], n1, n2, 0.0, 0.0, 0, g, p, scratch, out)
    close_to_force_step(ss, sc, t, x[S.X1] + n1, x[S.X2] + n2, out[dyn.O_VEST1], out[dyn.O_VEST2], out[dyn.O_IA1],
                        out[dyn.O_IA2], base)
    for i in range(len(SLOT)):
        applied[i] = base[i]
    _observe(x, out, applied, t, n1, n2, k, task, p, obs)
    hr = hist[0]
    hr[H.TIME] = t
    hr[H.FL] = out[dyn.O_FL]
    hr[H.FR] = out[dyn.O_FR]
    hr[H.XB] = x[S.XB]
    hr[H.X1] = x[S.X1]
    hr[H.X2] = x[S.X2]
    hr[H.SWITCHES] = 0.0
    hr[H.PEAK] = max(out[dyn.O_FL], out[dyn.O_FR])
    hr[H.U1] = base[SLOT.U1]
    hr[H.U2] = base[SLOT.U2]
    _write_info(x, out, task, info)
