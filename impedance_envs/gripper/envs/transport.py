"""GripperTransport-v0: hold an object while the arm shakes the gripper (Brown 1985 Sec. IV, Fig. 9)."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from impedance_envs._validation import check_number, check_options
from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.control import PAPER_POSITION_GAIN, CloseToForce, close_to_force_hold
from impedance_envs.gripper.envs.base import (GripperEnv, GripperVectorEnv, Task, acceleration_gain_limit,
                                              check_baseline, check_positive, check_range)
from impedance_envs.gripper.envs.objects import OBS, ObjectDistribution, observe_target_force
from impedance_envs.gripper.envs.terms import (CHATTER_CAP, FORCE_ERROR_CAP, centering_term, chatter_term,
                                               grip_force_term, holding_chatter)
from impedance_envs.gripper.layout import CF, TASK_TRANSPORT, H, K, S, T, reward_slots
from impedance_envs.gripper.params import FULLY_OPEN, Ball, Gains, GripperParams, critical_velocity_gain

REWARD_TERMS = ("force", "overshoot", "centering", "chatter", "diverged")
#: Reward slots of GripperTransport-v0 (``REW.FORCE`` ...).
REW = reward_slots(REWARD_TERMS)
#: The task entry of the observation, the target force, is the object tasks' (``OBS.TARGET_FORCE``).
observe = observe_target_force


@nb.njit(cache=True, inline="always", error_model="numpy")
def reward(x, task, k, fl, fr, peak, switches, fi_before, done, diverged, inv_n, rew):
    """GripperTransport-v0's reward terms of one step (the env docstring's Rewards) into their slots of
    ``rew``."""
    ft = task[T.TARGET_FORCE]
    rew[REW.FORCE] = grip_force_term(k[K.W0 + REW.FORCE], fl, fr, ft, inv_n)
    over = peak - ft if peak > ft else 0.0
    rew[REW.OVERSHOOT] = -k[K.W0 + REW.OVERSHOOT] * min(over / ft, FORCE_ERROR_CAP) * inv_n
    rew[REW.CENTERING] = centering_term(k[K.W0 + REW.CENTERING], x[S.XB], k[K.CENTER_SCALE], inv_n)
    rew[REW.CHATTER] = chatter_term(k[K.W0 + REW.CHATTER], switches)


def held_state(params: GripperParams, ball: Ball, force: float, c: float) -> tuple[np.ndarray, tuple]:
    """Static equilibrium of App. B with ``ball`` squeezed by ``force`` [N] under position gain ``c``:
    returns (state, commands). Each finger presses the ball by force/k3; its gear is loaded past the
    backlash by force/kg (the face that pushes inward); armature current and driver pole at force/(Km/rg);
    commands off the fingers by force/(c*Km/rg) (symmetric, so f cancels: App. B dy[16]); filters at rest."""
    kf = params.force_per_amp
    rg, Hb, kg = params.pinion_radius, params.backlash, params.gear_stiffness
    d = force / ball.stiffness
    x1 = ball.position - ball.radius + d
    x2 = ball.position + ball.radius - d
    x = dyn.initial_state(params, ball, x1, x2)
    x[S.TH1] = (x1 + Hb + force / kg) / rg
    x[S.TH2] = (x2 - Hb - force / kg) / rg
    i = force / kf
    x[S.CMD1], x[S.CMD2] = i, -i  # the armature currents track them: slew deficits 0
    delta = force / (c * kf)
    return x, (x1 + delta, x2 - delta)


class TransportTask(Task):
    task_id = TASK_TRANSPORT
    default_duration = 0.5
    reward_terms = REWARD_TERMS
    default_weights = (1.0, 1.0, 0.1, 0.002, 100.0)
    task_obs = ("target_force", "time")
    option_keys = ("ball", "target_force", "acceleration", "frequency")  # reset(options=...) keys
    #: the observation layout and the reward slots (this module's)
    OBS = OBS
    REW = REW

    def __init__(self, params: GripperParams, period: float, baseline_stiffness: float | None = None,
                 baseline_acceleration_gain: float | None = None,
                 acceleration_range=(0.0, 20.0), frequency_range=(1.0, 20.0), success_centering: float = 5e-3,
                 success_force_error: float = 0.1, **ranges):
        ranges.setdefault("position_range", (0.0, 0.0))
        self.objects = ObjectDistribution(max_force=params.current_limit * params.force_per_amp, **ranges)
        self.force_scale = self.objects.ranges["target_force_range"][1]
        self.acceleration_range = check_range("acceleration_range", acceleration_range, positive=False)
        self.frequency_range = check_range("frequency_range", frequency_range)
        if self.acceleration_range[0] < 0:
            raise ValueError(f"acceleration_range must be >= 0, got {acceleration_range!r}")
        if baseline_stiffness is not None or baseline_acceleration_gain is not None:
            check_baseline(params, PAPER_POSITION_GAIN * params.force_per_amp if baseline_stiffness is None
                           else baseline_stiffness,
                           acceleration_gain_limit(params) if baseline_acceleration_gain is None
                           else baseline_acceleration_gain)
        c = (PAPER_POSITION_GAIN if baseline_stiffness is None else baseline_stiffness / params.force_per_amp)
        # Fig. 9: common-mode stiffness and damping added to the grip; here f = c (common-mode stiffness
        # c + 2f = 3c) and e for critical damping of the common mode, b + 2e = k1*sqrt(c + 2f) - k2 (29)
        f = c
        e = 0.5 * (critical_velocity_gain(c + 2 * f, params) - critical_velocity_gain(c, params))
        e = min(e, params.max_cm_velocity_gain)
        f = min(f, params.max_cm_position_gain)
        a = acceleration_gain_limit(params) if baseline_acceleration_gain is None else baseline_acceleration_gain
        self.baseline = dict(stiffness=c * params.force_per_amp, acceleration_gain=a,
                             cm_velocity_gain=e, cm_position_gain=f, params=params, period=period)
        self.closer = CloseToForce(**self.baseline)  # validates; an episode's config sets its target force
        self.success_centering, self.success_force_error = check_positive(
            success_centering=success_centering, success_force_error=success_force_error)
        super().__init__(params, period)

    def sample(self, rng, options):
        options = check_options(options)
        acc = options.pop("acceleration", None)
        freq = options.pop("frequency", None)
        ball, target = self.objects.sample(rng, options, centered=False)
        a_s = float(rng.uniform(*self.acceleration_range))
        f_s = float(rng.uniform(*self.frequency_range))
        acc = a_s if acc is None else check_number("options['acceleration']", acc, low=0.0)
        freq = f_s if freq is None else check_number("options['frequency']", freq, low=0.0, low_open=True)
        if not (math.isfinite(acc) and acc >= 0):
            raise ValueError(f"options['acceleration'] must be finite and >= 0, got {acc!r}")
        if not (math.isfinite(freq) and freq > 0):
            raise ValueError(f"options['frequency'] must be finite and > 0, got {freq!r}")
        return {"ball": ball, "ball_dict": ball.to_dict(), "target_force": target, "acceleration": acc,
                "frequency": freq}

    def setup(self, core, i, episode):
        ball, force = episode["ball"], episode["target_force"]
        params = self.params
        cfg = self.closer.config(grip_force=force)
        c = Gains(c=cfg[CF.C]).quantized(params).c
        x, (u1, u2) = held_state(params, ball, force, c)
        u1, u2 = (float(v) for v in params.quantize_command(np.array([u1, u2])))
        p = dyn.pack_params(params, ball)
        # arm acceleration alpha*sin(2 pi f t) of the gripper body: the kernel's arm input, a pseudo-force
        # -m*alpha on the fingers and the held ball (GripperParams.arm_acceleration / arm_frequency)
        p[dyn.P_ARM_A] = episode["acceleration"]
        p[dyn.P_ARM_W] = 2.0 * math.pi * episode["frequency"]
        core.P[i] = p
        core.X[i] = x
        core.SC[i] = cfg
        close_to_force_hold(core.SS[i], cfg, 0.0, u1, u2, *dyn.armature_currents(x, params.current_limit))
        core.TASK[i, T.TARGET_FORCE] = force

    def metrics(self, hist, task, n):
        target = float(task[T.TARGET_FORCE])
        rows = slice(1, n + 1)
        force = 0.5 * (hist[rows, H.FL] + hist[rows, H.FR])
        xb = hist[rows, H.XB]
        lost = (hist[rows, H.FL] <= 0) | (hist[rows, H.FR] <= 0)
        err = float(np.mean(np.minimum(np.abs(force - target), FORCE_ERROR_CAP * target))) if n else 0.0
        cerr = float(np.sqrt(np.mean(xb ** 2))) if n else 0.0
        dropped = bool(lost.any())
        return {
            "target_force": target,
            "grip_force_error": err,
            "grip_force_error_relative": err / target,
            "grip_force_std": float(force.std()) if n else 0.0,
            "grip_force_std_relative": float(force.std()) / target if n else 0.0,
            "min_grip_force": float(np.minimum(hist[rows, H.FL], hist[rows, H.FR]).min()) if n else 0.0,
            "peak_force": float(hist[rows, H.PEAK].max()) if n else 0.0,
            "centering_error": cerr,
            "max_centering_error": float(np.abs(xb).max()) if n else 0.0,
            "contact_lost_time": float(lost.sum() * (hist[1, H.TIME] - hist[0, H.TIME])) if n else 0.0,
            "chatter": holding_chatter(hist[: n + 1]),
            "success": bool(not dropped and cerr <= self.success_centering
                            and err / target <= self.success_force_error),
        }

    def worst_metrics(self, m: dict) -> dict:
        """A diverged episode scores the worst value of every error metric (and no success)."""
        target = m["target_force"]
        return {"grip_force_error": FORCE_ERROR_CAP * target, "grip_force_error_relative": FORCE_ERROR_CAP,
                "grip_force_std": FORCE_ERROR_CAP * target, "grip_force_std_relative": FORCE_ERROR_CAP,
                "min_grip_force": 0.0, "centering_error": FULLY_OPEN,
                "max_centering_error": FULLY_OPEN, "contact_lost_time": self.duration, "chatter": CHATTER_CAP,
                "success": False}


class GripperTransportEnv(GripperEnv):
    """Hold an object steady and centred while the robot arm shakes the gripper (Brown 1985 Secs. II, IV).

    ## Description
    The ball is already grasped at the target force (static equilibrium of App. B, :func:`held_state`), the
    gripper centred on it. The arm's motion accelerates the gripper sideways, alpha*sin(2*pi*f*t), with random
    amplitude and frequency: "the fingers of the gripper will swing from side to side under the acceleration
    influence of the arm motion" (Sec. IV). The remedy of Sec. II is soft differential and stiff common-mode
    compliance (gains e, f); the agent schedules a, b, c, e, f to keep the object centred and the grip force
    steady. Model of the disturbance: in the gripper's coordinates the body acceleration is a pseudo-force
    -m*alpha*sin(...) on each finger slide and on the held ball (the kernel's arm input,
    ``GripperParams.arm_acceleration`` / ``arm_frequency``); the armatures only rotate and feel none.

    ## Action Space
    As :class:`~impedance_envs.gripper.envs.grasp.GripperGraspEnv` (residual around the baseline below or
    absolute; optional d and commands).

    ## Action validation
    ``step`` raises ValueError, naming the action and the offending index, for an action that is not a real
    numeric array of exactly ``action_space.shape`` (no broadcast scalar, no extra axis, no complex, bool or
    object entries) or that holds a NaN or infinite element: Gymnasium's passive checker only warns, and an
    agent emitting NaN is a bug the user must see. Finite values outside [-1, 1] are clipped to the box.
    (:func:`impedance_envs._validation.check_action`, shared by every env of the package.)

    ## Observation Space
    As GripperGrasp-v0 (20 entries; 28 with ``privileged_obs``): index 18 is the target force, 19 the time.

    ## Rewards
    n is the number of steps of the episode (500): ``force`` = -w*min(|F - F_target|/F_target, 2)/n (w 1);
    ``overshoot`` = -w*min(max(0, peak force in the step - F_target)/F_target, 2)/n (w 1); ``centering`` =
    -w*min(|ball position|/1 mm, 5)/n (w 0.1); ``chatter`` = -w*gear-face switches in the step (w 0.002);
    ``diverged`` = -w once if the simulation diverges (w 100; that period is discarded as in GripperGrasp-v0).
    They sum to the reward.

    ## Metrics
    ``target_force``; ``grip_force_error`` mean of min(|F - F_target|, 2 F_target) over the episode [N] (and
    ``_relative``); ``grip_force_std`` [N] (and ``_relative``, over F_target); ``min_grip_force`` smaller
    finger force, minimum over the steps [N]; ``peak_force`` [N]; ``centering_error`` RMS ball position [m];
    ``max_centering_error`` [m]; ``contact_lost_time`` time with either finger off the object [s]; ``chatter``
    gear-face switches per second while both fingers touch [1/s] (clipped to 1000 /s); ``diverged``;
    ``success`` = never lost contact, centering error <= ``success_centering`` (5 mm), relative grip error <=
    ``success_force_error`` (0.1). Calibration: 1 mm RMS is out of reach under the largest arm accelerations
    (20 m/s^2 swings the held object by millimetres even with the stiffest common-mode feedback): a per-object
    oracle met it on 12 of 20 training objects. With 5 mm the privileged two-phase oracle of ``eval.oracle``
    succeeds on 16 of 20 training and 16 of 20 held-out objects (80 %, short of the 90 % aimed at; constant
    gains on 15 of 20 each), the analog baseline on 29 % and the tuned constant action on 71 % of 24 training objects.
    The rest are heavy (0.7-1 kg), soft objects whose inertial load m*alpha is 1-5 times the grip force: held
    by stiff fingers they lose contact, held by compliant ones they ride the arm's swing by centimetres -- a
    trade-off no gain schedule removes, left in the task as its hard cases. A diverged episode scores the worst
    value of every error metric (grip errors and std 2 F_target, centering 3.175 cm, contact lost the whole
    duration, min grip force 0, chatter 1000 /s, no success).

    ## Baseline
    :class:`impedance_envs.baselines.AnalogBaseline`: the close-to-force loop of GripperGrasp-v0 in its holding
    phase (c = 500 A/m, a = -0.11, b by (29) lowered to 1/4 once still) plus Fig. 9's common-mode feedback:
    f = c (common-mode stiffness 3c) and e for critical common-mode damping by (29).

    ## Starting State
    Ball sampled as in GripperGrasp-v0 but centred (``position_range`` (0, 0)); target force as there;
    acceleration amplitude U(``acceleration_range`` = (0, 20)) m/s^2, frequency U(``frequency_range`` = (1, 20))
    Hz. ``reset(options={"ball": {...}, "target_force": N, "acceleration": m/s^2, "frequency": Hz})``.

    ## Episode End
    Truncation after ``duration`` (0.5 s, 500 steps); termination if the simulation diverges.

    ## Arguments
    As GripperGrasp-v0, plus ``acceleration_range``, ``frequency_range``, ``success_centering``,
    ``success_force_error``.

    ## Version History
    v0: initial version.
    """

    task_class = TransportTask


class GripperTransportVectorEnv(GripperVectorEnv):
    """Batched :class:`GripperTransportEnv`; see its docstring."""

    task_class = TransportTask
