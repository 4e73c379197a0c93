"""GripperPosition-v0: move the fingers to commanded positions fast, then hold still without gear chatter."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from impedance_envs._validation import check_number, check_options
from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.control import CloseToForce, close_to_force_reset
from impedance_envs.gripper.envs.base import (ENV_DIFFERENTIATOR_TAU, POSITION_MAX_PHYSICS_STEP, GripperEnv,
                                              GripperVectorEnv, Task, check_positive, check_range)
from impedance_envs.gripper.envs.terms import CHATTER_CAP, FORCE_ERROR_CAP, chatter_term
from impedance_envs.gripper.layout import CF, TASK_POSITION, H, K, S, T, observation_layout, reward_slots
from impedance_envs.gripper.metrics import settle_time
from impedance_envs.gripper.params import FULLY_OPEN, TRAVEL, GripperParams

REWARD_TERMS = ("position", "chatter", "composite", None, "diverged")
#: Reward slots of GripperPosition-v0 (``REW.POSITION``, ``REW.CHATTER``, ``REW.COMPOSITE`` (paid in Python at the
#: episode's end: ``Task.terminal_term``), ``REW.DIVERGED``).
REW = reward_slots(REWARD_TERMS)
#: Observation of GripperPosition-v0: the common entries, the two target positions, the time, the privileged.
OBS = observation_layout("TARGET1", "TARGET2")


@nb.njit(cache=True, inline="always", error_model="numpy")
def observe(task, k, obs):
    """The task entries of the observation (target positions over the open position); returns the index of
    the time entry that follows."""
    ifo = 1.0 / FULLY_OPEN
    obs[OBS.TARGET1] = task[T.TARGET1] * ifo
    obs[OBS.TARGET2] = task[T.TARGET2] * ifo
    return OBS.TIME


@nb.njit(cache=True, inline="always", error_model="numpy")
def reward(x, task, k, fl, fr, peak, switches, fi_before, done, diverged, inv_n, rew):
    """GripperPosition-v0's reward terms of one step (the env docstring's Rewards) into their slots of
    ``rew``."""
    err = (abs(x[S.X1] - task[T.TARGET1]) + abs(x[S.X2] - task[T.TARGET2])) / k[K.POS_SCALE]
    rew[REW.POSITION] = -k[K.W0 + REW.POSITION] * min(err, FORCE_ERROR_CAP) * inv_n
    rew[REW.CHATTER] = chatter_term(k[K.W0 + REW.CHATTER], switches)


#: Position gain of the baseline [A/m]: "high position gain" of Sec. V (about 11,000 N/m), critically damped
#: by (29) with b = 30 A s/m, which under sensor noise makes the gears chatter unless lowered after 50 ms.
BASELINE_POSITION_GAIN = 2000.0


class PositionTask(Task):
    task_id = TASK_POSITION
    default_duration = 0.2
    reward_terms = REWARD_TERMS
    default_weights = (1.0, 0.01, 1.0, 0.0, 100.0)
    terminal_term = "composite"
    composite_env = "impedance_envs/GripperPosition-v0"
    task_obs = ("target_left", "target_right", "time")
    option_keys = ("start", "target")  # reset(options=...) keys
    #: the observation layout and the reward slots (this module's)
    OBS = OBS
    REW = REW
    max_physics_step = POSITION_MAX_PHYSICS_STEP

    def __init__(self, params: GripperParams, period: float, baseline_position_gain: float = BASELINE_POSITION_GAIN,
                 start_range=(-FULLY_OPEN, -0.005), target_range=(-FULLY_OPEN, -0.002),
                 settle_tolerance: float = 1e-4, success_settle_time: float = 0.15, success_chatter: float = 20.0,
                 **unknown):
        if unknown:
            raise ValueError(f"unknown argument {sorted(unknown)[0]!r}")
        self.start_range = check_range("start_range", start_range, positive=False)
        self.target_range = check_range("target_range", target_range, positive=False)
        for name, r in (("start_range", self.start_range), ("target_range", self.target_range)):
            if r[0] < -FULLY_OPEN or r[1] > 0:
                raise ValueError(f"{name} (left finger; the right one mirrors it) must lie in [-{FULLY_OPEN}, 0], "
                                 f"got {r!r}")
        check_number("baseline_position_gain", baseline_position_gain, low=params.max_position_gain / 255.0,
                     high=params.max_position_gain)  # the position-gain MDAC's range (Sec. II, 8 bits)
        self.baseline = dict(stiffness=baseline_position_gain * params.force_per_amp, acceleration_gain=0.0,
                             params=params, period=period)
        self.closer = CloseToForce(**self.baseline)  # validates; an episode's config sets its targets
        self.settle_tolerance, self.success_settle_time = check_positive(
            settle_tolerance=settle_tolerance, success_settle_time=success_settle_time)
        self.success_chatter = check_number("success_chatter", success_chatter, low=0.0)
        super().__init__(params, period)

    def sample(self, rng, options):
        options = check_options(options)
        unknown = set(options) - {"start", "target"}
        if unknown:
            raise ValueError(f"unknown reset option {sorted(unknown)[0]!r}; known: 'start', 'target'")
        start = (float(rng.uniform(*self.start_range)), -float(rng.uniform(*self.start_range)))
        target = (float(rng.uniform(*self.target_range)), -float(rng.uniform(*self.target_range)))
        for name in ("start", "target"):
            if name in options:
                pair = options[name]
                if isinstance(pair, (str, bytes)) or not hasattr(pair, "__len__") or len(pair) != 2:
                    raise ValueError(f"options[{name!r}] must be a pair (left, right) [m], got {pair!r}")
                left, right = (check_number(f"options[{name!r}][{j}]", v) for j, v in enumerate(pair))
                (l0, l1), (r0, r1) = self.params.finger_limits
                if not (l0 <= left <= l1 and r0 <= right <= r1 and left < right):
                    raise ValueError(f"options[{name!r}] = {options[name]!r} is outside the finger travel")
                if name == "start":
                    start = (left, right)
                else:
                    target = (left, right)
        return {"start": start, "target": target, "ball_dict": None}

    def setup(self, core, i, episode):
        (left, r), (t1, t2) = episode["start"], episode["target"]
        core.P[i] = dyn.pack_params(self.params, None)
        core.X[i] = dyn.initial_state(self.params, None, left, r)
        # "move finger" (Sec. V): a step of the commands, critical damping, high velocity gain for 50 ms only
        cfg = self.closer.config(force_phase=False, close_target=(t1, t2))
        cfg[CF.TAU] = 0.0  # a step input, not the closing exponential
        core.SC[i] = cfg
        close_to_force_reset(core.SS[i], cfg, 0.0, left, r)
        core.TASK[i, T.TARGET1] = t1
        core.TASK[i, T.TARGET2] = t2

    def metrics(self, hist, task, n):
        time = hist[1:, H.TIME]
        target = np.array([task[T.TARGET1], task[T.TARGET2]])
        x = hist[1:, [H.X1, H.X2]]
        err = np.abs(x - target).max(axis=1)
        st = settle_time(time, err, 0.0, self.settle_tolerance) if n else math.inf
        move = np.abs(hist[0, [H.X1, H.X2]] - target)
        # past the target in the direction of the move
        direction = np.sign(target - hist[0, [H.X1, H.X2]])
        over = np.maximum(0.0, ((x - target) * direction).max(axis=0)) if n else np.zeros(2)
        tail = slice(max(0, n - max(1, n // 5)), n)
        dt = float(hist[1, H.TIME] - hist[0, H.TIME]) if n else 1.0
        holding = time >= st if math.isfinite(st) else np.zeros(n, dtype=bool)
        if not holding.any():
            holding = np.zeros(n, dtype=bool)
            holding[tail] = True
        chatter = min(float(hist[1:, H.SWITCHES][holding].sum() / (holding.sum() * dt)), CHATTER_CAP) \
            if n else 0.0
        return {
            "target_left": float(target[0]), "target_right": float(target[1]),
            "settle_time": float(st),
            "overshoot": float(np.max(over / np.maximum(move, 1e-9))) if n else 0.0,
            "final_position_error": float(np.mean(np.abs(x[tail] - target))) if n else 0.0,
            "chatter": chatter,
            "success": bool(st <= self.success_settle_time and chatter <= self.success_chatter),
        }

    def worst_metrics(self, m: dict) -> dict:
        """A diverged episode scores the worst value of every error metric (and no success)."""
        return {"settle_time": math.inf, "final_position_error": TRAVEL, "overshoot": FORCE_ERROR_CAP,
                "chatter": CHATTER_CAP, "success": False}


class GripperPositionEnv(GripperEnv):
    """Move both fingers to commanded positions as fast as critical damping allows, then hold them still
    without gear chatter, with the position sensor's noise on (Brown 1985 Sec. V).

    ## Description
    No object. Each finger starts at rest somewhere in its half of the travel and is commanded to a new
    position. High position gain gives a fast move, but its critical velocity gain (29) amplifies the sensor
    noise through the velocity differentiator and the gears chatter in their backlash while the finger is
    still (Sec. V). The paper's remedy, "move finger", keeps the high velocity gain for only 50 ms after the
    move starts; that is the baseline (:class:`impedance_envs.baselines.AnalogBaseline`: step command,
    c = 2000 A/m, b by (29), no acceleration feedback, b lowered to 1/4 after 50 ms without motion).

    ## Action Space
    As :class:`~impedance_envs.gripper.envs.grasp.GripperGraspEnv` (residual or absolute gains; with
    ``control_reference=True`` the commands u1, u2 too).

    ## Action validation
    ``step`` raises ValueError, naming the action and the offending index, for an action that is not a real
    numeric array of exactly ``action_space.shape`` (no broadcast scalar, no extra axis, no complex, bool or
    object entries) or that holds a NaN or infinite element: Gymnasium's passive checker only warns, and an
    agent emitting NaN is a bug the user must see. Finite values outside [-1, 1] are clipped to the box.
    (:func:`impedance_envs._validation.check_action`, shared by every env of the package.)

    ## Observation Space
    ``Box(-inf, inf, (21,), float32)`` (29 with ``privileged_obs``): indices 0-17 as GripperGrasp-v0 (measured
    positions with noise, velocity and acceleration estimates, currents, voltages, commands, gains), 18 and 19
    the target positions (/0.03175 m), 20 time / duration; privileged entries as there (ball entries 0).

    ## Rewards
    n is the number of steps of the episode (200): ``position`` = -w*min((|x1 - target1| + |x2 - target2|)/1 cm,
    2)/n (w 1); ``chatter`` = -w*gear-face switches in the step (w 0.01); ``composite`` = w*(-composite - the
    position and chatter terms the episode paid), once, on its last step (w 1); ``diverged`` = -w once if the
    simulation diverges (w 100; that period is discarded as in GripperGrasp-v0). They sum to the reward. With
    the default weights the return is exactly minus the episode's composite score (the registry's, below, as
    eval.compare reports it; minus 100 more if it diverged): the per-step terms only shape it, and the return
    orders policies as the composite does. (Without the composite term, the earlier reward, the position term's
    1 cm scale and chatter's 0.01 per switch made the return rank the oracle below the tuned constant on held-out
    targets although its composite is well below tuned's: 0.93 against 1.50 on four of them.)
    ``reward_weights={"composite": 0}`` gives the per-step terms alone.

    ## Metrics
    ``target_left``, ``target_right`` [m]; ``settle_time`` first time after which both fingers stay within
    ``settle_tolerance`` (0.1 mm) of their targets [s] (inf if never); ``overshoot`` largest travel past the
    target over the move distance [-]; ``final_position_error`` mean |x - target| over the last 20 % [m];
    ``chatter`` gear-face switches per second while holding (after the settle time; the last 20 % if never
    settled; clipped to 1000 /s) [1/s]; ``diverged``; ``success`` = settled within ``success_settle_time``
    (0.15 s) and chatter <= ``success_chatter`` (20 /s). Calibration: with 0.1 s a per-object oracle
    (``eval.oracle``) succeeded on 17 of 20 training targets, the long moves needing longer at a chatter-free
    gain; with 0.15 s, searched on 16 other noise realizations of each target (the oracle knows the targets,
    not the noise), its constant schedules succeed on 20 of 20 training and 14 of 20 held-out targets, its
    two-phase ones on 20 of 20 and 18 of 20 (``eval/reports/GripperPosition-v0``: 95 % of the 40 targets
    two-phase), the tuned constant action on 88 % of 24 training targets and the analog baseline on none (its
    high-gain hold chatters at ~130 /s). Success thresholds a chatter count that depends on the noise realization:
    the same gains on the same targets can pass with one and fail with another. Searched on 4 realizations the
    oracle chose gains nearer the bound: the schedules that failed 3 of the 20 training targets' own episodes (17
    of 20 constant and two-phase) had passed 3-4 of those 4 (11-16 of 16, those 4 among them). Of the held-out
    failures on 16, four (constant) are targets on which the search found no constant gains that pass most
    realizations (search composites 0.97-1.89), two (constant and two-phase) pass most and fail their own
    episode's count (20.8 and 28.8 /s).
    A diverged episode never settles (settle_time inf) and scores final_position_error 3.8 cm (the travel),
    overshoot 2 and chatter 1000 /s, no success.

    ## Starting State
    Left finger at rest at U(``start_range`` = (-3.175, -0.5) cm), right mirrored independently; targets
    U(``target_range`` = (-3.175, -0.2) cm) likewise. ``reset(options={"start": (l, r), "target": (l, r)})``.
    The sensor noise is drawn from the reset seed after the targets; ``reset(seed=s, options={"noise_seed": k})``
    keeps seed s's start and targets and draws the noise from k instead (an integer >= 0; the vector env takes
    one per row as a sequence): the same episode under another noise realization (``eval.oracle`` searches on
    such replicas, never on the evaluated episode's own noise).

    ## Episode End
    Truncation after ``duration`` (0.2 s, 200 steps); termination if the simulation diverges.

    ## Arguments
    As GripperGrasp-v0 except the object ranges and the default physics step, 10 us (no object; the step
    commands saturate the drivers: measured against LSODA, full-travel moves at the largest gains are 34 um off
    at 10 us and 60-300 um at 20 us, README); ``params`` defaults to ``GripperParams(differentiator_tau=1e-4,
    sensor_snr_db=90)`` (Sec. V's sensor after the fix); ``baseline_position_gain`` (2000 A/m; within
    [c_max/255, c_max] = [16.4, 4177] A/m, the 8-bit MDAC's range), ``start_range``, ``target_range``,
    ``settle_tolerance`` and ``success_settle_time`` (> 0), ``success_chatter`` (>= 0). Flags (``hardware``,
    ``record``, ...) must be bools.

    ## Version History
    v0: initial version.
    """

    task_class = PositionTask
    default_params = GripperParams(differentiator_tau=ENV_DIFFERENTIATOR_TAU, sensor_snr_db=90.0)


class GripperPositionVectorEnv(GripperVectorEnv):
    """Batched :class:`GripperPositionEnv`; see its docstring."""

    task_class = PositionTask
    default_params = GripperPositionEnv.default_params
