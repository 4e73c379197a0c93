"""The packed vectors of the gripper's compiled code, each declared once: names -> indices.

A layout is a namedtuple whose fields are the entry names and whose values are their indices, so
``x[S.XB]`` reads the ball position and ``len(S)`` is the vector's length. numba freezes a module-level
tuple into a compile-time constant, so ``x[S.XB]`` compiles to the same machine code as ``x[8]``.
:func:`pack` fills a vector by name and refuses a missing or unknown entry, so a new entry cannot be left
unset. The physics' own vectors (packed parameters ``P_*``, readout ``O_*``, integrator bookkeeping ``A_*``)
are declared in :mod:`impedance_envs.gripper.dynamics`, beside the equations that read them.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np


def layout(name: str, fields: str):
    """A layout: the namedtuple ``name`` of the space-separated ``fields``, each holding its own index."""
    names = tuple(fields.split())
    return namedtuple(name, names)(*range(len(names)))


def pack(lay, **values) -> np.ndarray:
    """The float64 vector of layout ``lay`` with every entry given by name."""
    missing = [f for f in lay._fields if f not in values]
    unknown = sorted(set(values) - set(lay._fields))
    if missing or unknown:
        raise ValueError(f"{type(lay).__name__}: missing {missing}, unknown {unknown}")
    out = np.empty(len(lay))
    for name, i in zip(lay._fields, lay, strict=True):
        out[i] = values[name]
    return out


#: State vector of App. B (20): fingers, motors, ball, the six RC differentiator networks, the two driver poles
#: (current commands) and the two slew deficits (see :mod:`~impedance_envs.gripper.dynamics`).
S = layout("State", "X1 V1 TH1 W1 X2 V2 TH2 W2 XB VB RC_V1 RC_A1 RC_V2 RC_A2 RC_VC RC_AC CMD1 CMD2 SLEW1 SLEW2")

#: Close-to-force schedule (:mod:`~impedance_envs.gripper.control`): its configuration (grip force, Km/rg,
#: position gain, gains a, b (full and holding), e, f, closing time constant, high-velocity time, moving and
#: contact speeds, contact error, filter weight, force step per period, targets, force phase on) and its state
#: (closing start, start time, last move, contact flags, command width and centre, filtered velocities and
#: currents).
CF = layout("CloseToForceConfig", "GRIP KF C A B_FULL B_HOLD E F TAU HIGH MOVING_SPEED CONTACT_SPEED "
            "CONTACT_ERROR FILTER_W FORCE_STEP TARGET1 TARGET2 FORCE_PHASE")
CS = layout("CloseToForceState", "START1 START2 T0 LAST_MOVE IN1 IN2 HAS_WIDTH WIDTH CENTER VEL1 VEL2 CUR1 CUR2")

#: Task ids, the compiled step's dispatch to the task modules' reward and observation helpers.
TASK_GRASP, TASK_TRANSPORT, TASK_POSITION = range(3)

#: Commands and gains of one agent period (the ``BASE`` and ``APPLIED`` blocks): each action dimension drives
#: one slot.
SLOT = layout("Slot", "U1 U2 A B C D E F")

#: How an action dimension maps onto its slot.
#: ABS_LOG: v = lo * exp((x + 1)/2 * log(hi/lo)), p0 = lo, p1 = log(hi/lo);
#: ABS_LIN: v = p0 + (x + 1)/2 * p1 (p1 = hi - lo);
#: RES_LOG: v = baseline * exp(x * p0) (p0 = log of the largest factor); RES_ADD: v = baseline + x * p0.
KIND = layout("Kind", "ABS_LOG ABS_LIN RES_LOG RES_ADD")

#: Rows of the action table ``ACT_CFG`` (one column per action dimension).
ACT = layout("ActionTable", "SLOT KIND P0 P1")

#: Shared configuration vector (one for the whole batch). H, NSUB: the largest physics step [s] and substep
#: count (information, array sizes; per row: T.H, T.NSUB); TASK: task id; GAIN_BITS, CMD_LSB: MDAC bits and
#: DAC step [m] (0 = off); BMAX .. DMAX: gain ranges; U1LO .. U2HI: finger travel; VSCALE, ASCALE, FSCALE:
#: observation scales; DURATION: episode [s]; PRIV: privileged observations on; W0 .. W4: reward weights by
#: slot; POS_SCALE, CENTER_SCALE: scales of the position and centring reward terms [m]; NOISE: sensor noise on.
K = layout("Config", "H NSUB TASK GAIN_BITS CMD_LSB BMAX CMAX EMAX FMAX AMIN DMAX U1LO U1HI U2LO U2HI "
           "VSCALE ASCALE FSCALE DURATION PRIV W0 W1 W2 W3 W4 POS_SCALE CENTER_SCALE NOISE")

#: Per-env task vector: targets, step count and end, diverged flag, the first impact (state, side, time, peak;
#: copied from the integrator's ``dynamics.A_FI_*``), this env's physics step [s], substeps per agent
#: period, control-sample hold and sensor-noise hold [steps] (set at reset, per object), and the episode's sum
#: of the task's per-step reward terms so far (what a task's terminal term settles, ``Task.terminal_term``).
T = layout("Task", "TARGET_FORCE TARGET1 TARGET2 STEP DONE DIVERGED FI_STATE FI_SIDE FI_TIME FI_PEAK "
           "H NSUB HOLD NOISE_HOLD REW_SUM")

#: Per-step episode history (row k: after agent step k; row 0: at reset).
H = layout("History", "TIME FL FR XB X1 X2 SWITCHES PEAK U1 U2")

#: Blocks of a row of ``ROWS`` (per-env vectors side by side; the env core's attributes of the same names).
#: REW and INFO are adjacent, so that the single env reads a step's results with one ``tolist()``.
R = layout("Row", "X AUX P SS SC BASE APPLIED ACT TASK OBS REW INFO XBAK SCRATCH OUT")

#: The ``INFO`` block, written by the compiled step and reset for ``info["privileged"]`` and the termination:
#: true contact forces, finger positions, ball position and velocity (copies of ``OUT`` and ``X`` entries),
#: and ``T.DIVERGED``.
INFO = layout("Info", "FL FR X1 X2 XB VB DIVERGED")

#: Reward slots: each task names its terms (``Task.reward_terms``), the last slot is the divergence penalty.
N_REWARD = 5
REW_DIVERGED = N_REWARD - 1

#: Observation entries every task starts with: measured positions, velocity and acceleration estimates,
#: armature currents, driver voltages, the commands and gains applied in the last period.
OC = layout("CommonObservation", "POS1 POS2 VEST1 VEST2 AEST1 AEST2 IA1 IA2 V1 V2 U1 U2 A B C D E F")
N_OBS_COMMON = len(OC)
#: Privileged entries (``privileged_obs=True``), after the time: true contact forces, ball position and
#: velocity, ball radius, mass, log stiffness and log damping (0 without a ball); PRIV holds their offsets.
PRIV = layout("Privileged", "FL FR XB VB RADIUS MASS LOG_K LOG_P")
N_PRIVILEGED = len(PRIV)


def observation_layout(*task_entries: str):
    """A task's observation: the common entries, the task's own, the time, then the privileged ones."""
    return layout("Observation", " ".join(OC._fields + task_entries + ("TIME",)
                                          + tuple(f"PRIV_{f}" for f in PRIV._fields)))


def reward_slots(terms: tuple):
    """Named slots of a task's reward terms (``None`` marks an unused slot), e.g. ``REW.FORCE`` = 0."""
    if len(terms) != N_REWARD or terms[REW_DIVERGED] != "diverged":
        raise ValueError(f"reward terms {terms!r}: {N_REWARD} slots, the last one 'diverged'")
    used = [(t.upper(), i) for i, t in enumerate(terms) if t]
    return namedtuple("Reward", [n for n, _ in used])(*[i for _, i in used])
