"""GripperGrasp-v0: close on an unknown object with a first impact near the target force, then hold it."""

from __future__ import annotations

import math

import numpy as np

import numba as nb

from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.control import PAPER_POSITION_GAIN, CloseToForce, close_to_force_reset
from impedance_envs.gripper.envs.base import (GripperEnv, GripperVectorEnv, Task, acceleration_gain_limit,
                                              check_baseline, check_positive)
from impedance_envs.gripper.envs.objects import OBS, ObjectDistribution, observe_target_force
from impedance_envs.gripper.envs.terms import (CHATTER_CAP, FORCE_ERROR_CAP, centering_term, chatter_term,
                                               grip_force_term, holding_chatter)
from impedance_envs.gripper.layout import TASK_GRASP, H, K, S, T, reward_slots
from impedance_envs.gripper.metrics import settle_time
from impedance_envs.gripper.params import FULLY_OPEN, GripperParams

#: Worst first-impact error |first impact / target - 1|: touched results are clipped to it, and an episode that
#: never touches the object (or diverges) scores it -- so never touching is never better than any touch.
FIRST_IMPACT_ERROR_CAP = 10.0

REWARD_TERMS = ("force", "impact", "centering", "chatter", "diverged")
#: Reward slots of GripperGrasp-v0 (``REW.FORCE`` ...).
REW = reward_slots(REWARD_TERMS)
#: The task entry of the observation, the target force, is the object tasks' (``OBS.TARGET_FORCE``).
observe = observe_target_force


@nb.njit(cache=True)
def first_impact_error(peak, target):
    """min(|peak / target - 1|, FIRST_IMPACT_ERROR_CAP): how far the first impact is from the target force."""
    e = abs(peak / target - 1.0)
    return e if e < FIRST_IMPACT_ERROR_CAP else FIRST_IMPACT_ERROR_CAP


@nb.njit(cache=True, inline="always", error_model="numpy")
def reward(x, task, k, fl, fr, peak, switches, fi_before, done, diverged, inv_n, rew):
    """GripperGrasp-v0's reward terms of one step (the env docstring's Rewards) into their slots of ``rew``."""
    ft = task[T.TARGET_FORCE]
    rew[REW.FORCE] = grip_force_term(k[K.W0 + REW.FORCE], fl, fr, ft, inv_n)
    # the first impact, scored once: when it ends (the finger separates), else at the episode end (peak so far);
    # never touched by the end scores the cap (the worst first-impact error)
    if not diverged:
        state = task[T.FI_STATE]
        if (fi_before < 2.0 and state == 2.0) or (done and state == 1.0):
            rew[REW.IMPACT] = -k[K.W0 + REW.IMPACT] * first_impact_error(task[T.FI_PEAK], ft)
        elif done and state == 0.0:
            rew[REW.IMPACT] = -k[K.W0 + REW.IMPACT] * FIRST_IMPACT_ERROR_CAP
    rew[REW.CENTERING] = centering_term(k[K.W0 + REW.CENTERING], x[S.XB], k[K.CENTER_SCALE], inv_n)
    rew[REW.CHATTER] = chatter_term(k[K.W0 + REW.CHATTER], switches)


class GraspTask(Task):
    task_id = TASK_GRASP
    default_duration = 0.5
    reward_terms = REWARD_TERMS
    default_weights = (1.0, 1.0, 1.0, 0.002, 100.0)
    task_obs = ("target_force", "time")
    option_keys = ("ball", "target_force")  # reset(options=...) keys
    centering_scale = 0.01
    #: the observation layout and the reward slots (this module's)
    OBS = OBS
    REW = REW

    def __init__(self, params: GripperParams, period: float, baseline_stiffness: float | None = None,
                 baseline_acceleration_gain: float | None = None,
                 success_impact_ratio: float = 1.5, success_centering: float = 2e-3,
                 success_force_tolerance: float = 0.1, success_settle_fraction: float = 0.9, **ranges):
        self.objects = ObjectDistribution(max_force=params.current_limit * params.force_per_amp, **ranges)
        self.force_scale = self.objects.ranges["target_force_range"][1]
        stiffness = PAPER_POSITION_GAIN * params.force_per_amp if baseline_stiffness is None else baseline_stiffness
        a = acceleration_gain_limit(params) if baseline_acceleration_gain is None else baseline_acceleration_gain
        stiffness, a = check_baseline(params, stiffness, a)
        self.baseline = dict(stiffness=stiffness, acceleration_gain=a, params=params,
                             period=period)
        self.closer = CloseToForce(**self.baseline)  # validates; an episode's config sets its target force
        (self.success_impact_ratio, self.success_centering, self.success_force_tolerance,
         self.success_settle_fraction) = check_positive(
            success_impact_ratio=success_impact_ratio, success_centering=success_centering,
            success_force_tolerance=success_force_tolerance, success_settle_fraction=success_settle_fraction)
        if self.success_settle_fraction > 1.0:
            raise ValueError(f"success_settle_fraction must be in (0, 1], got {success_settle_fraction!r}")
        super().__init__(params, period)

    def sample(self, rng, options):
        ball, target = self.objects.sample(rng, options)
        return {"ball": ball, "ball_dict": ball.to_dict(), "target_force": target}

    def setup(self, core, i, episode):
        ball = episode["ball"]
        core.P[i] = dyn.pack_params(self.params, ball)
        core.X[i] = dyn.initial_state(self.params, ball)
        core.SC[i] = self.closer.config(grip_force=episode["target_force"])
        close_to_force_reset(core.SS[i], core.SC[i], 0.0, core.X[i, S.X1], core.X[i, S.X2])
        core.TASK[i, T.TARGET_FORCE] = episode["target_force"]

    def metrics(self, hist, task, n):
        return grasp_metrics(hist, task, n, self.success_impact_ratio, self.success_centering,
                             self.success_force_tolerance, self.success_settle_fraction)

    def worst_metrics(self, m: dict) -> dict:
        """A diverged episode scores the worst value of every error metric (and no success)."""
        target = m["target_force"]
        return {"first_impact_error": FIRST_IMPACT_ERROR_CAP, "settle_time": math.inf,
                "grip_force_error": FORCE_ERROR_CAP * target, "grip_force_error_relative": FORCE_ERROR_CAP,
                "centering_error": FULLY_OPEN, "chatter": CHATTER_CAP, "success": False}


def grasp_metrics(hist, task, n, impact_ratio=1.5, centering=2e-3, force_tolerance=0.1,
                  settle_fraction=0.9) -> dict:
    """Episode metrics of GripperGrasp-v0 (the env docstring's table). Conventions that keep the task from being
    gamed: an episode that never touches the object scores ``first_impact_error`` = the cap
    (:data:`FIRST_IMPACT_ERROR_CAP`, 10; touched results are clipped to it);
    ``settle_time`` is inf when the force never settles; ``grip_force_error`` clips each sample's error to
    ``FORCE_ERROR_CAP`` (2) x target. (A diverged episode is overwritten by :meth:`GraspTask.worst_metrics`.)"""
    target = float(task[T.TARGET_FORCE])
    time = hist[:, H.TIME]
    force = 0.5 * (hist[:, H.FL] + hist[:, H.FR])
    tail = slice(max(1, n - max(1, n // 5) + 1), n + 1)  # last 20 % of the steps
    touched = task[T.FI_STATE] >= 1.0
    st = settle_time(time[1:], force[1:], target, 0.05 * target) if n > 0 else math.inf
    # success: within force_tolerance of the target from settle_fraction of the episode on (and touched, ...)
    st_success = settle_time(time[1:], force[1:], target, force_tolerance * target) if n > 0 else math.inf
    deadline = time[0] + settle_fraction * (time[n] - time[0]) if n > 0 else 0.0
    err = float(np.mean(np.minimum(np.abs(force[tail] - target), FORCE_ERROR_CAP * target)))
    cerr = float(np.mean(np.abs(hist[tail, H.XB])))
    first = float(task[T.FI_PEAK]) if touched else 0.0
    fie = float(first_impact_error(first, target)) if touched else FIRST_IMPACT_ERROR_CAP
    return {
        "first_impact_force": first,
        "first_impact_time": float(task[T.FI_TIME]) if touched else math.inf,
        "first_impact_error": fie,
        "touched": bool(touched),
        "peak_force": float(hist[1:, H.PEAK].max()) if n > 0 else 0.0,
        "target_force": target,
        "settle_time": float(st),
        "grip_force_error": err,
        "grip_force_error_relative": err / target,
        "centering_error": cerr,
        "chatter": holding_chatter(hist),
        "success": bool(touched and st_success <= deadline + 1e-12 and first <= impact_ratio * target
                        and cerr <= centering),
    }


class GripperGraspEnv(GripperEnv):
    """Close Brown's gripper on an unknown object and hold it at a target grip force (Brown 1985).

    ## Description
    The two-fingered controlled-impedance gripper of M. K. Brown (AT&T Tech. J. 1985) starts fully open
    (fingers at -+3.175 cm). Between the fingers lies a ball of unknown radius, mass, contact stiffness and
    damping, off centre. The agent schedules the analog feedback gains of Fig. 2 (a acceleration, b velocity,
    c position, e/f common-mode velocity/position; d only if asked) every agent period, by default as
    residuals around the paper's best analog configuration (:class:`impedance_envs.baselines.AnalogBaseline`:
    critical damping by (29), a = -0.11, 50 ms exponential closing, high velocity gain for the first 50 ms,
    then close-to-force). Goal: close fast with a first impact close to the target force, reach and hold the
    target force, keep the object centred, no gear chatter -- the adaptive control named in Sec. VI.
    Physics: the 20-state App. B model (:mod:`impedance_envs.gripper.dynamics`), RK4 at ``physics_step``; by
    default chosen per episode from the object, h = min(50 us, 0.1/omega_contact) with an integer number of steps
    per period (``base.physics_step_for``: 50 us for ~70 % of the objects, 10 us for the stiffest light ball;
    measured against LSODA at the corners of the distribution within 0.5 % on the peak contact forces and
    50 um on the positions, except on the most damped soft balls, whose contact force jumps at touch-down:
    10-18 % on the peak at every step tried, README).

    ## Action Space
    ``Box(-1, 1, (n,), float32)``; the order is ``env.unwrapped.core.action_names``:
    ``(a, b, c, e, f)``; with ``common_mode_acceleration=True`` d is inserted after c; with
    ``control_reference=True`` the commands (u1, u2) are appended.

    | mode | a [A s^2/m] | b [A s/m], c [A/m] | e, f | d | u1, u2 [m] |
    |---|---|---|---|---|---|
    | ``"residual"`` (default) | a_base + x*0.11 | base * 8**x (``residual_scale``) | base + x*e_max, base + x*f_max | base + x*0.02 | base + x*5 mm (``reference_scale``) |
    | ``"absolute"`` | linear in [-0.11, 0] | log over [max/255, max] (b_max 50, c_max 4177) | linear +-e_max (30), +-f_max (2000) | linear +-0.02 | linear over each finger's 3.8 cm travel |

    After the map: a in [a_min, 0] with a_min = -0.11 scaled to the effective mass (3 % of it left),
    e >= -b/2 and f >= -c/2 (common-mode damping and stiffness b + 2e, c + 2f stay >= 0, Sec. II (14)-(15)),
    commands within the travel; with ``params.gain_bits`` (the hardware preset: 8) b, c, e, f are rounded to the
    MDAC grid and with ``params.command_bits`` (10) the commands to the DAC grid, as on the hardware.
    The zero action in residual mode is exactly the analog baseline.

    ## Action validation
    ``step`` raises ValueError, naming the action and the offending index, for an action that is not a real
    numeric array of exactly ``action_space.shape`` (no broadcast scalar, no extra axis, no complex, bool or
    object entries) or that holds a NaN or infinite element: Gymnasium's passive checker only warns, and an
    agent emitting NaN is a bug the user must see. Finite values outside [-1, 1] are clipped to the box.
    (:func:`impedance_envs._validation.check_action`, shared by every env of the package.)

    ## Observation Space
    ``Box(-inf, inf, (20,), float32)`` (28 with ``privileged_obs=True``):

    | index | observation | scale (obs = value / scale) | unit |
    |---|---|---|---|
    | 0, 1 | measured finger positions (left, right), with sensor noise when on | 0.03175 | m |
    | 2, 3 | velocity estimates (RC differentiator outputs, App. B dy[10], dy[12]) | 0.5 | m/s |
    | 4, 5 | acceleration estimates (dy[11], dy[13]) | 100 | m/s^2 |
    | 6, 7 | armature currents | 8 (I_max) | A |
    | 8, 9 | driver voltages | 50 (V_max) | V |
    | 10, 11 | position commands applied in the last period | 0.03175 | m |
    | 12-17 | gains a, b, c, d, e, f applied in the last period | 0.11, 50, 4177, 0.02 (0 if off), 30, 2000 | SI |
    | 18 | target grip force | upper end of ``target_force_range`` (20) | N |
    | 19 | time / episode duration | - | - |
    | 20-27 | privileged (``privileged_obs=True``): contact forces L, R (/20 N), ball position (/0.03175 m), ball velocity (/0.5 m/s), radius (/0.025 m), mass (kg), (log10 k - 4)/2, log10(p)/2 | | |

    ``info["privileged"]`` always holds the true contact forces [N], finger positions [m], ball position [m]
    and velocity [m/s] and the ball parameters (the batched env: the same as arrays over envs).

    ## Rewards
    Terms in ``info["reward_*"]`` summing to the reward (weights: ``reward_weights`` dict); n is the number of
    steps of the episode (500), so the per-step terms sum to episode means:
    ``force`` = -w*min(|F - F_target|/F_target, 2)/n with F the mean of the two contact forces at the end of the
    step (w 1); ``impact`` = -w*min(|F_1/F_target - 1|, 10), paid once: on the step in which the first impact
    ends (the first-touching finger separates), else on the episode's last step with F_1 its peak so far, and
    -w*10 on the last step if nothing was touched (F_1 the first-impact peak of the metrics; w 1);
    ``centering`` = -w*min(|ball position|/1 cm, 5)/n (w 1); ``chatter`` = -w*gear-face switches in the step
    (w 0.002: the analog baseline's ~300 switches/s cost ~0.3 per episode, the size of the other terms);
    ``diverged`` = -w once if the simulation diverges (w 100, more than any finished episode loses). The period
    that diverges is discarded (state and observation are the last finite ones): its terms are evaluated at
    that state, with its contact force as the peak and no switches, it pays no impact term, and the episode
    terminates.

    ## Metrics (``info["metrics"]`` at the end of every episode)
    ``first_impact_force`` peak of the first contact of either finger until it separates (Sec. IV's measure,
    resolved at every physics step; 0 if untouched) [N]; ``first_impact_time`` [s] (inf if untouched);
    ``first_impact_error`` min(|first_impact_force/target_force - 1|, 10): an episode that never touches the
    object scores the cap 10, worse than or equal to any touch; ``touched``; ``peak_force`` max contact
    force [N]; ``target_force`` [N]; ``settle_time`` first time after which the mean contact force stays within
    +-5 % of the target (inf if never) [s]; ``grip_force_error`` mean of min(|F - F_target|, 2 F_target) over
    the last 20 % of the steps [N] (and ``grip_force_error_relative``); ``centering_error`` mean |ball position|
    over the last 20 % [m]; ``chatter`` gear-face switches per second over the steps in which both fingers
    touch the object [1/s] (clipped to 1000 /s); ``diverged``; ``success`` = touched, the mean contact force
    within +-``success_force_tolerance`` (10 %) of the target from ``success_settle_fraction`` (90 %) of the
    episode (0.45 s) to its end, first impact <= ``success_impact_ratio`` (1.5) x target, centering error <=
    ``success_centering`` (2 mm) and not diverged. Calibration: the 5 % / 80 % criterion the settle time
    reports was out of reach on stiff balls even for a per-object oracle (67.5 %); with 10 % / 90 % the
    privileged two-phase oracle of ``eval.oracle`` (gain schedules searched on each object itself) succeeds on
    27 of 30 training objects (90 %; constant gains 80 %) and 17 of 20 held-out ones (85 %); the analog
    baseline on 8 % and the tuned constant action on 54 % of 24 training objects (measured with the App. B
    current device). A diverged episode scores the worst value of every error metric: first_impact_error 10,
    settle_time inf, grip_force_error 2 F_target (relative 2), centering_error 3.175 cm, chatter 1000 /s,
    no success.

    ## Starting State
    Fingers fully open at rest, motors centred in the backlash, filters at steady state (App. B initial
    state). Ball at rest, sampled: radius U(0.5, 2.5) cm, mass U(0.05, 1) kg, stiffness log-U(1e2, 1e6) N/m,
    damping log-U(0.01, 100) N s/m, position U(-1, 1) cm; target force U(2, 20) N capped at
    0.5*k*radius (feasible squeeze). ``reset(options={"ball": {...Ball fields...}, "target_force": N})``
    fixes any of them (given fields are taken as they are).

    ## Episode End
    Truncation after ``duration`` (0.5 s = 500 steps at the 1 ms default period; registered
    ``max_episode_steps`` 500; pass both if you change the period). Termination only if the simulation
    diverges (state flagged by the kernel; the last finite observation is returned).

    ## Arguments
    ``params`` (GripperParams; default ``GripperParams(differentiator_tau=1e-4)``, the hardware's 100 us
    differentiators), ``hardware`` (True: ``GripperParams.hardware()``: Sec. V masses, 90 dB sensor noise,
    friction, detent, 8-bit gains, 10-bit commands, end stops), ``physics_step`` ("auto", the per-object
    rule above; or a fixed step [s]), ``period`` (1e-3 s; with a fixed step an integer multiple of it, else
    ValueError), ``duration`` (0.5 s; at most 1e5 periods, the history is preallocated),
    ``action_mode`` ("residual" | "absolute"), ``control_reference`` (False), ``common_mode_acceleration``
    (False), ``residual_scale`` (8), ``reference_scale`` (5e-3 m), ``privileged_obs`` (False),
    ``reward_weights`` (dict), ``baseline_stiffness`` (servo stiffness of the baseline, default 500 A/m *
    Km/rg = 2753 N/m; within [90.2, 23,000] N/m, the 8-bit position MDAC's range of Sec. II),
    ``baseline_acceleration_gain`` (within [a_min, 0], the action map's range; default -0.11 A s^2/m = a_min,
    scaled to the effective mass; note: a = -0.11 leaves 3 % of the finger mass; linearised at the static grip
    with the env's 100 us differentiators (eval/reproduce_brown1985.py, stability_map.png) it is unstable on
    objects stiffer than about 5e3 N/m (critical a -0.107 at 1e4 N/m, -0.064 at 1e5, -0.009 at 1e6; independent
    of the grip force), where the baseline limit-cycles with the drivers at their limits (chatter, grip error
    beyond 5 % on the Fig. 5 ball at 10 N), and rings down (time constant ~0.16-0.18 s) on softer ones;
    a = -0.105 holds the Fig. 5 ball steadily -- room for an agent to improve), the object ranges
    ``radius_range``, ``mass_range``, ``stiffness_range``, ``damping_range``, ``position_range``,
    ``target_force_range`` (``radius_range`` below 3.075 cm: the ball fits between the open fingers),
    ``success_impact_ratio``, ``success_centering``, ``success_force_tolerance`` (all > 0),
    ``success_settle_fraction`` (in (0, 1]), ``render_mode`` ("rgb_array"), ``record`` (True: keep every
    physics step for ``plot_episode``; off by default to keep ``step`` lean). Flags (``hardware``, ``record``,
    ``privileged_obs``, ``control_reference``, ``common_mode_acceleration``) must be bools: ``hardware="no"`` is
    a ValueError, not True.

    ## Version History
    v0: initial version.
    """

    task_class = GraspTask


class GripperGraspVectorEnv(GripperVectorEnv):
    """Batched :class:`GripperGraspEnv` (same kernel, one compiled call per step); see its docstring."""

    task_class = GraspTask
