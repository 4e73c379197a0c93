"""The compiled agent step shared by the single and the batched gripper environments.

One agent period of one gripper is :func:`_step_one`: map the action to gains and commands around the analog
baseline's schedule, integrate with :func:`impedance_envs.gripper.dynamics.advance` (the one copy of the
physics), read the sensors with :func:`~impedance_envs.gripper.dynamics.readout`, run the baseline schedule
(:func:`~impedance_envs.gripper.control.close_to_force_step`) for the next period, then write the
observation, the reward terms and one row of the episode history. :func:`step_serial` (single env) and
:func:`step_parallel` (batched, threads over envs) both loop over that one function, so a row of the batch and
a single env with the same seed step bit for bit alike (tested). Each row integrates with its own physics step
and substep count (task entries ``T_H``, ``T_NSUB``, set at reset from the object), so the rows of a batch may
differ.

Layouts are named constants; the task modules (grasp, transport, position) fill the per-env vectors.
"""

from __future__ import annotations

import math

import numba as nb

from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.control import close_to_force_step
from impedance_envs.gripper.params import FULLY_OPEN
from impedance_envs.gripper.quantize import dac_round, mdac_round

TASK_GRASP, TASK_TRANSPORT, TASK_POSITION = 0, 1, 2

# --- action entries: each action dimension drives one slot (0, 1 commands u1, u2; 2..7 gains a..f) ---
SLOT_U1, SLOT_U2, SLOT_A, SLOT_B, SLOT_C, SLOT_D, SLOT_E, SLOT_F = range(8)
#: absolute, log-scaled: v = lo * exp((x + 1)/2 * log(hi/lo)); p0 = lo, p1 = log(hi/lo)
KIND_ABS_LOG = 0
#: absolute, linear: v = p0 + (x + 1)/2 * p1 (p1 = hi - lo)
KIND_ABS_LIN = 1
#: residual, multiplicative: v = baseline * exp(x * p0) (p0 = log of the largest factor)
KIND_RES_LOG = 2
#: residual, additive: v = baseline + x * p0
KIND_RES_ADD = 3

# --- shared configuration vector (one for the whole batch) ---
(K_H, K_NSUB, K_HOLD, K_TASK, K_GAIN_BITS, K_CMD_LSB, K_BMAX, K_CMAX, K_EMAX, K_FMAX, K_AMIN, K_DMAX,
 K_U1LO, K_U1HI, K_U2LO, K_U2HI, K_NOISE_HOLD, K_VSCALE, K_ASCALE, K_FSCALE, K_DURATION, K_PRIV,
 K_W0, K_W1, K_W2, K_W3, K_W4, K_POS_SCALE, K_CENTER_SCALE, K_NOISE, N_K) = range(31)

# --- per-env task vector ---
# T_H, T_NSUB, T_HOLD, T_NOISE_HOLD: this env's physics step [s], substeps per agent period, control-sample
# hold and sensor-noise hold [steps], set at reset (base.physics_step_for: per object). The shared vector's
# K_H and K_NSUB hold the largest step and substep count (information, array sizes); K_HOLD and
# K_NOISE_HOLD are unused (kept so that the layout does not move)
(T_TARGET_FORCE, T_TARGET1, T_TARGET2, T_STEP, T_DONE, T_DIVERGED, T_FI_STATE, T_FI_SIDE, T_FI_TIME,
 T_FI_PEAK, T_H, T_NSUB, T_HOLD, T_NOISE_HOLD, N_T) = range(15)

# --- per-step episode history (row k: after agent step k; row 0: at reset) ---
(H_TIME, H_FL, H_FR, H_XB, H_X1, H_X2, H_SWITCHES, H_PEAK, H_U1, H_U2, N_H) = range(11)

N_REWARD = 5

#: Worst first-impact error |first impact / target - 1|: touched results are clipped to it, and an episode that
#: never touches the object (or diverges) scores it -- so never touching is never better than any touch.
FIRST_IMPACT_ERROR_CAP = 10.0
#: Relative force (and position) errors are clipped to this in the reward and the metrics; diverged = the cap.
FORCE_ERROR_CAP = 2.0
#: |ball position| / centring scale is clipped to this in the reward.
CENTERING_CAP = 5.0
#: Gear chatter metrics [switches/s] are clipped to this (above any baseline's: 120-370 /s); diverged = the cap.
CHATTER_CAP = 1000.0


@nb.njit(cache=True)
def first_impact_error(peak, target):
    """min(|peak / target - 1|, FIRST_IMPACT_ERROR_CAP): how far the first impact is from the target force."""
    e = abs(peak / target - 1.0)
    return e if e < FIRST_IMPACT_ERROR_CAP else FIRST_IMPACT_ERROR_CAP

N_OBS_COMMON = 18
N_PRIVILEGED = 8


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
    for j in range(8):
        out[j] = base[j]
    for j in range(act.shape[0]):
        x = act[j]
        if not (x == x):
            x = 0.0
        x = _clip(x, -1.0, 1.0)
        s = int(slots[j])
        kind = int(kinds[j])
        if kind == KIND_ABS_LOG:
            out[s] = p0[j] * math.exp(0.5 * (x + 1.0) * p1[j])
        elif kind == KIND_ABS_LIN:
            out[s] = p0[j] + 0.5 * (x + 1.0) * p1[j]
        elif kind == KIND_RES_LOG:
            out[s] = base[s] * math.exp(x * p0[j])
        else:
            out[s] = base[s] + x * p0[j]
    # hardware ranges (Sec. II); f >= -c/2 keeps the common-mode stiffness c + 2f >= 0 (eqs. (14)-(15)),
    # e >= -b/2 the common-mode damping b + 2e >= 0
    out[SLOT_U1] = _clip(out[SLOT_U1], k[K_U1LO], k[K_U1HI])
    out[SLOT_U2] = _clip(out[SLOT_U2], k[K_U2LO], k[K_U2HI])
    out[SLOT_A] = _clip(out[SLOT_A], k[K_AMIN], 0.0)
    out[SLOT_B] = _clip(out[SLOT_B], 0.0, k[K_BMAX])
    out[SLOT_C] = _clip(out[SLOT_C], 0.0, k[K_CMAX])
    out[SLOT_D] = _clip(out[SLOT_D], -k[K_DMAX], k[K_DMAX])
    out[SLOT_E] = _clip(out[SLOT_E], -0.5 * out[SLOT_B], k[K_EMAX])
    out[SLOT_F] = _clip(out[SLOT_F], -0.5 * out[SLOT_C], k[K_FMAX])
    bits = k[K_GAIN_BITS]
    if bits > 0:
        levels = 2.0 ** bits - 1.0
        out[SLOT_B] = mdac_round(out[SLOT_B], k[K_BMAX], levels, False)
        out[SLOT_C] = mdac_round(out[SLOT_C], k[K_CMAX], levels, False)
        out[SLOT_E] = mdac_round(out[SLOT_E], k[K_EMAX], levels, True)
        out[SLOT_F] = mdac_round(out[SLOT_F], k[K_FMAX], levels, True)
    lsb = k[K_CMD_LSB]
    if lsb > 0.0:
        out[SLOT_U1] = dac_round(out[SLOT_U1], lsb)
        out[SLOT_U2] = dac_round(out[SLOT_U2], lsb)


@nb.njit(cache=True, error_model="numpy")
def _observe(x, o, applied, t, n1, n2, k, task, p, obs):
    """Observation vector (see the env docstrings for the table): what the hardware senses, scaled to O(1)."""
    ifo = 1.0 / FULLY_OPEN
    obs[0] = (x[0] + n1) * ifo
    obs[1] = (x[4] + n2) * ifo
    obs[2] = o[dyn.O_VEST1] / k[K_VSCALE]
    obs[3] = o[dyn.O_VEST2] / k[K_VSCALE]
    obs[4] = o[dyn.O_AEST1] / k[K_ASCALE]
    obs[5] = o[dyn.O_AEST2] / k[K_ASCALE]
    obs[6] = o[dyn.O_IA1] / p[dyn.P_IMAX]
    obs[7] = o[dyn.O_IA2] / p[dyn.P_IMAX]
    obs[8] = o[dyn.O_V1] / p[dyn.P_VMAX]
    obs[9] = o[dyn.O_V2] / p[dyn.P_VMAX]
    obs[10] = applied[SLOT_U1] * ifo
    obs[11] = applied[SLOT_U2] * ifo
    obs[12] = applied[SLOT_A] / -k[K_AMIN]
    obs[13] = applied[SLOT_B] / k[K_BMAX]
    obs[14] = applied[SLOT_C] / k[K_CMAX]
    obs[15] = applied[SLOT_D] / k[K_DMAX] if k[K_DMAX] > 0.0 else 0.0
    obs[16] = applied[SLOT_E] / k[K_EMAX]
    obs[17] = applied[SLOT_F] / k[K_FMAX]
    j = N_OBS_COMMON
    if k[K_TASK] == TASK_POSITION:
        obs[j] = task[T_TARGET1] * ifo
        obs[j + 1] = task[T_TARGET2] * ifo
        j += 2
    else:
        obs[j] = task[T_TARGET_FORCE] / k[K_FSCALE]
        j += 1
    obs[j] = t / k[K_DURATION]
    j += 1
    if k[K_PRIV] > 0.0:
        obs[j] = o[dyn.O_FL] / k[K_FSCALE]
        obs[j + 1] = o[dyn.O_FR] / k[K_FSCALE]
        obs[j + 2] = x[8] * ifo
        obs[j + 3] = x[9] / k[K_VSCALE]
        if p[dyn.P_BALL] > 0.0:
            obs[j + 4] = p[dyn.P_R] / 0.025
            obs[j + 5] = p[dyn.P_M3]
            obs[j + 6] = (math.log10(p[dyn.P_K3]) - 4.0) / 2.0
            obs[j + 7] = math.log10(max(p[dyn.P_P3], 1e-3)) / 2.0
        else:
            for i in range(4):
                obs[j + 4 + i] = 0.0


@nb.njit(cache=True, error_model="numpy")
def _step_one(x, aux, p, ss, sc, base, applied, act, slots, kinds, p0, p1, k, task, u, noise_ep, noise,
              rec_x, rec_o, rec_mode, hist, obs, rew, xbak, scratch, out):
    """One agent period of one gripper (see the module docstring). Returns True when the episode ended."""
    if task[T_DIVERGED] > 0.0 or task[T_STEP] >= task[T_DONE]:
        return True  # finished rows wait for their reset untouched
    h = task[T_H]
    nsub = int(task[T_NSUB])
    hold_steps = int(task[T_HOLD])
    # 1. action -> commands and gains for this period
    apply_action(act, slots, kinds, p0, p1, base, k, applied)
    for i in range(nsub):
        u[i, 0] = applied[SLOT_U1]
        u[i, 1] = applied[SLOT_U2]
    g = applied[2:8]
    # 2. sensor noise of this period (held samples drawn at reset, one block per step)
    step = int(task[T_STEP])
    has_noise = k[K_NOISE] > 0.0
    if has_noise:
        hold = int(task[T_NOISE_HOLD])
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
        task[T_DIVERGED] = 1.0
    # 4. first impact (Sec. IV): first contact of either finger, peak until that finger separates; tracked at
    # every physics step by the core's bookkeeping (dynamics.A_FI_*), same definition as metrics.first_impact
    fi_before = task[T_FI_STATE]
    if not diverged:
        task[T_FI_STATE] = aux[dyn.A_FI_STATE]
        task[T_FI_SIDE] = aux[dyn.A_FI_SIDE]
        task[T_FI_TIME] = aux[dyn.A_FI_TIME]
        task[T_FI_PEAK] = aux[dyn.A_FI_PEAK]
    # 5. sensors at the end of the period, then the baseline schedule for the next one
    t = aux[dyn.A_TIME]
    n1 = noise[nsub - 1, 0] if has_noise else 0.0
    n2 = noise[nsub - 1, 1] if has_noise else 0.0
    dyn.readout(t, x, applied[SLOT_U1], applied[SLOT_U2], n1, n2, aux[dyn.A_HOLD1], aux[dyn.A_HOLD2],
                1 if hold_steps > 0 else 0, g, p, scratch, out)
    close_to_force_step(ss, sc, t, x[0] + n1, x[4] + n2, out[dyn.O_VEST1], out[dyn.O_VEST2], out[dyn.O_IA1],
                        out[dyn.O_IA2], base)
    # 6. observation, history, reward
    _observe(x, out, applied, t, n1, n2, k, task, p, obs)
    step += 1
    task[T_STEP] = step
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
    hr[H_TIME] = t
    hr[H_FL] = fl
    hr[H_FR] = fr
    hr[H_XB] = x[8]
    hr[H_X1] = x[0]
    hr[H_X2] = x[4]
    hr[H_SWITCHES] = switches
    hr[H_PEAK] = peak
    hr[H_U1] = applied[SLOT_U1]
    hr[H_U2] = applied[SLOT_U2]
    for i in range(N_REWARD):
        rew[i] = 0.0
    # per-step terms carry 1/n (n = steps of the episode), so that their episode sums are episode means
    inv_n = 1.0 / task[T_DONE]
    done = diverged or step >= int(task[T_DONE])
    if k[K_TASK] == TASK_POSITION:
        err = (abs(x[0] - task[T_TARGET1]) + abs(x[4] - task[T_TARGET2])) / k[K_POS_SCALE]
        rew[0] = -k[K_W0] * min(err, FORCE_ERROR_CAP) * inv_n
        rew[1] = -k[K_W1] * switches
    else:
        ft = task[T_TARGET_FORCE]
        rew[0] = -k[K_W0] * min(abs(0.5 * (fl + fr) - ft) / ft, FORCE_ERROR_CAP) * inv_n
        if k[K_TASK] == TASK_GRASP:
            # the first impact, scored once: when it ends (the finger separates), else at the episode end
            # (peak so far); never touched by the end scores the cap (the worst first-impact error)
            if not diverged:
                state = task[T_FI_STATE]
                if (fi_before < 2.0 and state == 2.0) or (done and state == 1.0):
                    rew[1] = -k[K_W1] * first_impact_error(task[T_FI_PEAK], ft)
                elif done and state == 0.0:
                    rew[1] = -k[K_W1] * FIRST_IMPACT_ERROR_CAP
        else:
            over = peak - ft if peak > ft else 0.0
            rew[1] = -k[K_W1] * min(over / ft, FORCE_ERROR_CAP) * inv_n
        rew[2] = -k[K_W2] * min(abs(x[8]) / k[K_CENTER_SCALE], CENTERING_CAP) * inv_n
        rew[3] = -k[K_W3] * switches
    if diverged:
        rew[N_REWARD - 1] = -k[K_W4]
    return done


#: Per-env vectors live side by side in one (N, width) array ``ROWS`` (fewer kernel arguments: numba unboxes
#: each argument on every call, ~0.1 us apiece); block j of a row is ``row[off[j]:off[j + 1]]``.
(R_X, R_AUX, R_P, R_SS, R_SC, R_BASE, R_APPLIED, R_ACT, R_TASK, R_OBS, R_REW, R_XBAK, R_SCRATCH, R_OUT,
 N_ROW_BLOCKS) = range(15)


@nb.njit(cache=True, inline="always")
def _block(row, off, j):
    return row[off[j]:off[j + 1]]


@nb.njit(cache=True, error_model="numpy")
def _step_row(row, off, act_cfg, k, u, noise_ep, noise, rec_x, rec_o, rec_mode, hist):
    return _step_one(_block(row, off, R_X), _block(row, off, R_AUX), _block(row, off, R_P), _block(row, off, R_SS),
                     _block(row, off, R_SC), _block(row, off, R_BASE), _block(row, off, R_APPLIED),
                     _block(row, off, R_ACT), act_cfg[0], act_cfg[1], act_cfg[2], act_cfg[3], k,
                     _block(row, off, R_TASK), u, noise_ep, noise, rec_x, rec_o, rec_mode, hist,
                     _block(row, off, R_OBS), _block(row, off, R_REW), _block(row, off, R_XBAK),
                     _block(row, off, R_SCRATCH), _block(row, off, R_OUT))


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
def observe_reset(x, aux, p, ss, sc, base, applied, k, task, noise_ep, hist, obs, scratch, out):
    """After a reset: sensors at t = 0, the baseline's first period, the first observation and history row."""
    t = aux[dyn.A_TIME]
    n1 = noise_ep[0, 0] if k[K_NOISE] > 0.0 else 0.0
    n2 = noise_ep[0, 1] if k[K_NOISE] > 0.0 else 0.0
    for i in range(8):
        applied[i] = base[i]
    g = applied[2:8]
    dyn.readout(t, x, base[0], base[1], n1, n2, 0.0, 0.0, 0, g, p, scratch, out)
    close_to_force_step(ss, sc, t, x[0] + n1, x[4] + n2, out[dyn.O_VEST1], out[dyn.O_VEST2], out[dyn.O_IA1],
                        out[dyn.O_IA2], base)
    for i in range(8):
        applied[i] = base[i]
    _observe(x, out, applied, t, n1, n2, k, task, p, obs)
    hr = hist[0]
    hr[H_TIME] = t
    hr[H_FL] = out[dyn.O_FL]
    hr[H_FR] = out[dyn.O_FR]
    hr[H_XB] = x[8]
    hr[H_X1] = x[0]
    hr[H_X2] = x[4]
    hr[H_SWITCHES] = 0.0
    hr[H_PEAK] = max(out[dyn.O_FL], out[dyn.O_FR])
    hr[H_U1] = base[0]
    hr[H_U2] = base[1]
