"""Physics/task split of the gripper environments (as dm_control's ``Physics`` and ``Task``).

:class:`GripperCore` holds N grippers as arrays (state, bookkeeping, packed parameters, baseline schedule,
task vectors) and advances them one agent period with the compiled :mod:`~impedance_envs.gripper.envs.kernel`
(the physics is :mod:`impedance_envs.gripper.dynamics`, never copied). A :class:`Task` owns the reset
distribution, the baseline configuration, the reward weights and the metrics. :class:`GripperEnv` (one
gripper, N = 1, serial kernel) and :class:`GripperVectorEnv` (N grippers, threaded kernel) are thin adapters
over both, so a batch row and a single env with the same seed produce identical rollouts.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from impedance_envs._validation import StateVersionError, check_action, check_bool, check_number, check_options
from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.dynamics import steps_per_period
from impedance_envs.gripper.control import N_CTF_CONFIG, N_CTF_STATE, PAPER_ACCELERATION_GAIN
from impedance_envs.gripper.layout import (ACT, INFO, KIND, N_OBS_COMMON, N_PRIVILEGED, N_REWARD, SLOT, H, K, R, T,
                                            pack)
from impedance_envs.gripper.params import TRAVEL, Gains, GripperParams
from impedance_envs.registry import composite_score

#: Physics step of the envs: "auto" chooses it per episode from the object (:func:`physics_step_for`); a
#: number [s] fixes it for every episode.
DEFAULT_PHYSICS_STEP = "auto"
#: Bounds of the per-object step [s]. The largest covers the closing and soft objects (the fastest poles left
#: there are the gear-mesh mode, -7.3e3 +- 1.39e4j 1/s, impedance_envs/gripper/linearize.py, and the 100 us
#: RC differentiators, -1e4 1/s); GripperPosition-v0's step commands, which saturate the drivers, need
#: ``POSITION_MAX_PHYSICS_STEP`` (measured, README). Objects stiffer than the rule resolves at the smallest
#: step get it.
MAX_PHYSICS_STEP = 5e-5
POSITION_MAX_PHYSICS_STEP = 1e-5
MIN_PHYSICS_STEP = 5e-6
#: omega_contact * h of the per-object rule (:func:`physics_step_for`).
STEP_SAFETY = 0.1
DEFAULT_PERIOD = 1e-3
#: Hardware differentiator time constant (Sec. IV: 100 us gives ~10 % estimate errors and a virtually identical
#: response); the envs default to it instead of the core's near-ideal 10 us.
ENV_DIFFERENTIATOR_TAU = 1e-4
#: Common-mode acceleration gain range when enabled (the paper found d destabilizing, Sec. II) [A s^2/m].
MAX_CM_ACCELERATION_GAIN = 0.02
#: Scales of the observation (so entries are O(1)).
VELOCITY_SCALE = 0.5  # m/s
ACCELERATION_SCALE = 100.0  # m/s^2
#: Longest episode the envs allocate for [agent periods]: the per-episode history and the sensor-noise sequence
#: are preallocated (about 250 bytes per period and env with noise), so 1e5 periods (100 s at 1 ms) is ~25 MB
#: per env; the tasks' episodes are 0.2-0.5 s.
MAX_EPISODE_PERIODS = 100_000
#: Most physics steps per agent period (the per-period input and recording buffers are preallocated, ~16 MB per
#: env at the limit): 10 ns at the 1 ms default period, or a 2 s period at the 20 us default step.
MAX_SUBSTEPS = 100_000


def contact_frequency(params: GripperParams, stiffness: float, mass: float) -> float:
    """Highest natural frequency [rad/s] of a ball (``stiffness`` per contact [N/m], ``mass`` [kg]) squeezed
    between the fingers: the chain finger - k - ball - k - finger has omega^2 = k (1/M_a + 2/m_ball) in the
    mode where the ball moves against both fingers. M_a = M + m/rg^2 + a_min Km/rg is the finger's apparent
    mass with the strongest acceleration feedback the env allows (Sec. II (17); 3 % of the mass), the
    lightest the finger can look to the object, whatever gains the agent schedules."""
    m_a = params.effective_mass + acceleration_gain_limit(params) * params.force_per_amp
    return math.sqrt(stiffness * (1.0 / m_a + 2.0 / mass))


def physics_step_for(params: GripperParams, ball, period: float, safety: float = STEP_SAFETY,
                     max_step: float = MAX_PHYSICS_STEP, min_step: float = MIN_PHYSICS_STEP) -> float:
    """Physics step [s] of an episode with ``ball`` (a Ball or None): h = min(max_step, safety/omega_contact)
    (:func:`contact_frequency`), rounded down to an integer number of steps per agent ``period`` (and to a
    multiple of the control samples per period when ``params.control_sample_rate`` is set), at least
    ``min_step`` (rounded the same way). The rule and its constants come from the accuracy study at the
    corners of the object distributions, benchmarks/gripper_step_accuracy.py (README)."""
    h = max_step
    if ball is not None:
        h = min(h, safety / contact_frequency(params, ball.stiffness, ball.mass))
    h = max(h, min_step)
    n = max(1, math.ceil(period / h - 1e-9))
    if params.control_sample_rate > 0:
        q = steps_per_period(period, 1.0 / params.control_sample_rate)  # control samples per period
        n = q * math.ceil(n / q)
    return period / n


def check_sample_rate(rate: float, period: float, physics_step) -> None:
    """The zero-order hold of ``GripperParams.control_sample_rate`` needs its sample period to be a whole number
    of physics steps: with a fixed ``physics_step`` that step must divide it; with ``"auto"`` it must divide
    the agent ``period`` (the per-object rule then rounds its step to it, :func:`physics_step_for`). A
    ValueError names the rate and the nearest rate that works."""
    if isinstance(physics_step, str):
        base, fits = period, "divide the agent period"
        try:
            steps_per_period(period, 1.0 / rate)
            return
        except ValueError:
            near = max(1, round(period * rate)) / period
    else:
        base, fits = physics_step, "be an integer multiple of the physics step"
        try:
            steps_per_period(1.0 / rate, physics_step)
            return
        except ValueError:
            near = 1.0 / (physics_step * max(1, round(1.0 / (rate * physics_step))))
    raise ValueError(f"GripperParams.control_sample_rate = {rate!r} Hz: its sample period must {fits} "
                     f"{base!r} s (nearest: {near:.6g} Hz)")


def acceleration_gain_limit(params: GripperParams) -> float:
    """Most negative a allowed: the paper's -0.11 A s^2/m scaled to ``params``' effective mass, i.e. the same
    ~3 % of the mass left (Sec. II (17): mass M + m/rg^2 + a*Km/rg; beyond it the finger mass turns negative)."""
    return PAPER_ACCELERATION_GAIN * params.effective_mass / _paper_effective_mass()


@functools.cache
def _paper_effective_mass() -> float:
    """The paper's M + m/rg^2 [kg] (the default params'), computed once: building GripperParams validates every
    field, which cost every episode reset about 0.6 ms when done here per call."""
    return GripperParams().effective_mass


def check_baseline(params: GripperParams, stiffness: float, acceleration_gain: float,
                   stiffness_name: str = "baseline_stiffness") -> tuple[float, float]:
    """Validated (servo stiffness [N/m], acceleration gain a [A s^2/m]) of a task's analog baseline.

    The stiffness c*Km/rg must lie in [c_max/255, c_max]*Km/rg: the position-gain MDAC's range (Sec. II: 8 bits,
    "0-23,000 N/m in 90.2 N/m steps", c_max = 4177 A/m with the paper's Km/rg), from its smallest nonzero step
    (a servo softer than that holds nothing: the Transport baseline's commands would sit metres away). ``a`` must
    lie in [a_min, 0], the range the action map applies (:func:`acceleration_gain_limit`: below a_min the effective mass
    of (17) falls under 3 % of M + m/rg^2 and turns negative soon after; a > 0 only adds mass, which the paper never
    uses).
    """
    s_max = params.max_position_gain * params.force_per_amp
    stiffness = check_number(stiffness_name, stiffness, low=s_max / 255.0, high=s_max)
    a_min = acceleration_gain_limit(params)
    a = check_number("baseline_acceleration_gain", acceleration_gain, low=a_min, high=0.0)
    return stiffness, a


def check_range(name: str, r, positive: bool = True) -> tuple[float, float]:
    """``r`` as a pair (low, high) of finite floats with low <= high (and low > 0 if ``positive``)."""
    try:
        if isinstance(r, (str, bytes)) or len(r) != 2 or any(isinstance(v, (bool, str, bytes)) for v in r):
            raise TypeError
        lo, hi = float(r[0]), float(r[1])
    except (TypeError, ValueError, IndexError):
        raise ValueError(f"{name} must be a pair of numbers (low, high), got {r!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi) or (positive and lo <= 0):
        raise ValueError(f"{name} must be finite with low <= high{' and low > 0' if positive else ''}, got {r!r}")
    return lo, hi


def _check_action_map(action_mode: str, residual_scale: float, reference_scale: float) -> None:
    if action_mode not in ("residual", "absolute"):
        raise ValueError(f"action_mode must be 'residual' or 'absolute', got {action_mode!r}")
    for name, v in (("residual_scale", residual_scale), ("reference_scale", reference_scale)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
    if residual_scale <= 1:
        raise ValueError(f"residual_scale must be > 1, got {residual_scale!r}")


def check_positive(**values) -> list[float]:
    """Each keyword's value as a float, finite and > 0 (ValueError naming the keyword)."""
    return [check_number(name, v, low=0.0, low_open=True) for name, v in values.items()]


class Task:
    """Reset distribution, baseline schedule, reward and metrics of one environment (subclasses).

    The task's module holds its compiled ``reward`` and ``observe`` helpers, which the compiled step calls
    for rows of its ``task_id``, and publishes ``OBS`` (observation layout) and ``REW`` (reward slots)."""

    task_id: int  # layout.TASK_*: the compiled step's dispatch to the task module's helpers
    default_duration: float
    reward_terms: tuple  # names of the N_REWARD reward slots (None = unused; the last one "diverged")
    default_weights: tuple
    task_obs: tuple  # names of the task entries after the common 18 (the last one "time")
    option_keys: tuple = ()  # the keys reset(options=...) accepts
    #: the reward term paid once, at the end of an episode, that settles the return to minus the env's composite
    #: score (:func:`impedance_envs.registry.composite_score` of the episode's metrics): w * (-composite - the
    #: per-step terms paid), so with weight 1 the return is exactly -composite (+ the divergence penalty) and
    #: the per-step terms only shape it; None: no such term
    terminal_term: str | None = None
    #: the registered id whose composite score the terminal term settles to
    composite_env: str | None = None
    #: scale of the contact forces in the observation (the task's own target force and the privileged forces)
    force_scale: float = 20.0
    #: scales of the position and centring reward terms [m] (``K.POS_SCALE``, ``K.CENTER_SCALE``)
    position_scale: float = 0.01
    centering_scale: float = 0.001
    #: cap of the per-object physics step [s] (:func:`physics_step_for`)
    max_physics_step: float = MAX_PHYSICS_STEP

    def __init__(self, params: GripperParams, period: float, **kwargs):
        self.params = params
        self.period = period
        if kwargs:
            raise ValueError(f"unknown argument {sorted(kwargs)[0]!r}")

    def sample(self, rng: np.random.Generator, options: dict | None) -> dict:
        raise NotImplementedError

    def setup(self, core: GripperCore, i: int, episode: dict) -> None:
        raise NotImplementedError

    def metrics(self, hist: np.ndarray, task: np.ndarray, n: int) -> dict:
        raise NotImplementedError

    def worst_metrics(self, m: dict) -> dict:
        """Values that overwrite the metrics ``m`` of a diverged episode: the worst of every error metric."""
        return {"success": False}


#: Entropy tag of the sensor-noise streams of ``reset(options={"noise_seed": k})`` (so that no noise seed gives
#: the stream of a reset seed: ``seeding.np_random(s)`` seeds from ``s`` alone).
NOISE_STREAM = 0x6E6F697365


def check_noise_seed(value, name: str = "options['noise_seed']") -> int:
    """``value`` as a noise seed (an integer >= 0; bools refused), else ValueError naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} must be an integer >= 0, got {value!r}")
    return int(value)


def noise_rng(noise_seed) -> np.random.Generator:
    """The generator of an episode's sensor noise under ``reset(options={"noise_seed": k})``: the object is
    drawn from the reset seed as without the option, the noise from ``k`` instead (the same object under other
    noise realizations, e.g. for :mod:`eval.oracle`, which must not search on the evaluated episode's noise).
    No effect when the sensor is noiseless."""
    return np.random.default_rng([NOISE_STREAM, check_noise_seed(noise_seed)])


class GripperCore:
    """N grippers and their task state as arrays, stepped by :mod:`~impedance_envs.gripper.envs.kernel`."""

    def __init__(self, task: Task, n: int, *, physics_step: float | str, period: float, duration: float,
                 action_mode: str, control_reference: bool, common_mode_acceleration: bool,
                 residual_scale: float, reference_scale: float, privileged_obs: bool,
                 reward_weights: dict | None, parallel: bool):
        self.task = task
        self.n = n
        self.params = task.params
        self.period = float(period)
        hs, nsubs = self._physics_steps(physics_step, duration)
        _check_action_map(action_mode, residual_scale, reference_scale)
        self.action_mode = action_mode
        self.parallel = parallel
        self.k = self._config(hs[0], common_mode_acceleration, privileged_obs, reward_weights)
        self._action_table(action_mode, control_reference, common_mode_acceleration, residual_scale,
                           reference_scale)
        self._allocate(hs, nsubs, privileged_obs)
        self._bind()

    def _physics_steps(self, physics_step, duration: float) -> tuple[list[float], list[int]]:
        """Validates the timing and sets the episode length; returns every physics step an episode can get
        (one if fixed, else each step the per-object rule can choose) and its substeps per agent period."""
        params, period, task = self.params, self.period, self.task
        check_number("duration", duration, low=0.0, low_open=True)
        if duration < period:
            raise ValueError(f"duration = {duration!r} s is shorter than one agent period (period = {period!r} s)")
        if duration / period > MAX_EPISODE_PERIODS:
            raise ValueError(f"duration = {duration!r} s is {duration / period:.3g} agent periods; at most "
                             f"{MAX_EPISODE_PERIODS} (the episode history is preallocated)")
        if params.control_sample_rate > 0:
            check_sample_rate(params.control_sample_rate, period, physics_step)
        self.auto_step = isinstance(physics_step, str)
        if self.auto_step and physics_step != "auto":
            raise ValueError(f"physics_step must be 'auto' or a number [s], got {physics_step!r}")
        if self.auto_step:
            steps_per_period(period, period)  # validates the period
            # every step the rule can choose: period/n from the largest step's n to the smallest's
            n_lo = steps_per_period(period, physics_step_for(params, None, period, max_step=task.max_physics_step))
            n_hi = steps_per_period(period, physics_step_for(params, None, period, max_step=MIN_PHYSICS_STEP))
            hs = [period / m for m in range(n_lo, n_hi + 1)]
        else:
            hs = [float(physics_step)]
        nsubs = [steps_per_period(period, h) for h in hs]
        #: substeps of the largest per-episode count (array sizes); per row: TASK[:, T.NSUB]
        self.nsub_max = max(nsubs)
        if self.nsub_max > MAX_SUBSTEPS:
            raise ValueError(f"physics_step = {physics_step!r} s gives {self.nsub_max:.3g} steps per period = "
                             f"{period!r} s; at most {MAX_SUBSTEPS}")
        self.n_steps = int(round(duration / period))
        self.duration = self.n_steps * self.period
        task.duration = self.duration  # the worst-case metrics of a diverged episode need it
        self._fixed_step = None if self.auto_step else hs[0]
        return hs, nsubs

    def _reward_weights(self, reward_weights: dict | None) -> list[float]:
        """The weight of each reward slot (the task's defaults updated by ``reward_weights``; 0 for an unused
        slot); sets ``reward_weights`` (term -> weight) and ``term_slots`` (info key, slot)."""
        task = self.task
        # slot by slot: reward_terms and default_weights both have N_REWARD entries (None = unused slot)
        weights = {t: w for t, w in zip(task.reward_terms, task.default_weights, strict=False) if t}
        if reward_weights:
            unknown = set(reward_weights) - set(weights)
            if unknown:
                raise ValueError(f"reward_weights has no term {sorted(unknown)[0]!r}; terms: {sorted(weights)}")
            weights.update(reward_weights)
        self.reward_weights = weights
        by_slot = [0.0] * N_REWARD
        for slot, name in enumerate(task.reward_terms):
            if name:
                w = weights[name]
                if not (isinstance(w, (int, float)) and math.isfinite(w)):
                    raise ValueError(f"reward_weights[{name!r}] must be a finite number, got {w!r}")
                by_slot[slot] = w
        self.term_slots = [(f"reward_{name}", slot) for slot, name in enumerate(task.reward_terms) if name]
        self._terminal_slot = task.reward_terms.index(task.terminal_term) if task.terminal_term else None
        return by_slot

    def _config(self, h0: float, common_mode_acceleration: bool, privileged_obs: bool,
                reward_weights: dict | None) -> np.ndarray:
        """The shared configuration vector (layout ``K``) from the parameters, the task and the options."""
        params, task = self.params, self.task
        (u1lo, u1hi), (u2lo, u2hi) = params.finger_limits
        w = self._reward_weights(reward_weights)
        return pack(K, H=h0, NSUB=self.nsub_max, TASK=task.task_id, GAIN_BITS=params.gain_bits,
                    CMD_LSB=TRAVEL / (2 ** params.command_bits - 1) if params.command_bits else 0.0,
                    BMAX=params.max_velocity_gain, CMAX=params.max_position_gain,
                    EMAX=params.max_cm_velocity_gain, FMAX=params.max_cm_position_gain,
                    AMIN=acceleration_gain_limit(params),
                    DMAX=MAX_CM_ACCELERATION_GAIN if common_mode_acceleration else 0.0,
                    U1LO=u1lo, U1HI=u1hi, U2LO=u2lo, U2HI=u2hi, VSCALE=VELOCITY_SCALE, ASCALE=ACCELERATION_SCALE,
                    FSCALE=task.force_scale, DURATION=self.duration, PRIV=1.0 if privileged_obs else 0.0,
                    W0=w[0], W1=w[1], W2=w[2], W3=w[3], W4=w[4], POS_SCALE=task.position_scale,
                    CENTER_SCALE=task.centering_scale, NOISE=1.0 if params.sensor_noise_rms > 0 else 0.0)

    def _action_table(self, action_mode: str, control_reference: bool, common_mode_acceleration: bool,
                      residual_scale: float, reference_scale: float) -> None:
        """The action map: which slot (layout ``SLOT``) each action dimension drives and how (``KIND``,
        parameters p0, p1), as the rows of ``ACT_CFG`` (layout ``ACT``); sets ``action_names``, ``n_act``."""
        k = self.k
        bmax, cmax = self.params.max_velocity_gain, self.params.max_position_gain
        gain_slots = [SLOT.A, SLOT.B, SLOT.C] + ([SLOT.D] if common_mode_acceleration else []) + [SLOT.E, SLOT.F]
        absolute = {
            SLOT.A: (KIND.ABS_LIN, k[K.AMIN], -k[K.AMIN]),
            SLOT.B: (KIND.ABS_LOG, bmax / 255.0, math.log(255.0)),
            SLOT.C: (KIND.ABS_LOG, cmax / 255.0, math.log(255.0)),
            SLOT.D: (KIND.ABS_LIN, -k[K.DMAX], 2 * k[K.DMAX]),
            SLOT.E: (KIND.ABS_LIN, -k[K.EMAX], 2 * k[K.EMAX]),
            SLOT.F: (KIND.ABS_LIN, -k[K.FMAX], 2 * k[K.FMAX]),
            SLOT.U1: (KIND.ABS_LIN, k[K.U1LO], k[K.U1HI] - k[K.U1LO]),
            SLOT.U2: (KIND.ABS_LIN, k[K.U2LO], k[K.U2HI] - k[K.U2LO]),
        }
        ls = math.log(residual_scale)
        residual = {
            SLOT.A: (KIND.RES_ADD, -k[K.AMIN], 0.0),
            SLOT.B: (KIND.RES_LOG, ls, 0.0),
            SLOT.C: (KIND.RES_LOG, ls, 0.0),
            SLOT.D: (KIND.RES_ADD, k[K.DMAX], 0.0),
            SLOT.E: (KIND.RES_ADD, k[K.EMAX], 0.0),
            SLOT.F: (KIND.RES_ADD, k[K.FMAX], 0.0),
            SLOT.U1: (KIND.RES_ADD, reference_scale, 0.0),
            SLOT.U2: (KIND.RES_ADD, reference_scale, 0.0),
        }
        table = absolute if action_mode == "absolute" else residual
        slots = gain_slots + ([SLOT.U1, SLOT.U2] if control_reference else [])
        self.action_names = tuple(SLOT._fields[s].lower() for s in slots)
        self.n_act = len(slots)
        cfg = np.zeros((len(ACT), self.n_act))
        for j, s in enumerate(slots):
            cfg[ACT.SLOT, j] = s
            cfg[ACT.KIND, j], cfg[ACT.P0, j], cfg[ACT.P1, j] = table[s]
        self.ACT_CFG = cfg
        self.slots = cfg[ACT.SLOT].astype(np.int64)
        self.kinds = cfg[ACT.KIND].astype(np.int64)
        self.p0 = cfg[ACT.P0].copy()
        self.p1 = cfg[ACT.P1].copy()

    def _allocate(self, hs: list[float], nsubs: list[int], privileged_obs: bool) -> None:
        """The per-env arrays: the vectors share one (n, width) array ``ROWS`` (blocks: layout ``R``), the
        per-substep buffers, the noise sequence and the episode history are 3-D."""
        # the compiled step calls the task modules' reward and observation helpers, and the task modules
        # subclass this module's classes: imported here, not at the top, so that the import order is free
        from impedance_envs.gripper.envs import kernel

        n, params = self.n, self.params
        self.n_obs = N_OBS_COMMON + len(self.task.task_obs) + (N_PRIVILEGED if privileged_obs else 0)
        widths = dict(X=dyn.N_STATE, AUX=dyn.N_AUX, P=dyn.N_PARAMS, SS=N_CTF_STATE, SC=N_CTF_CONFIG,
                      BASE=len(SLOT), APPLIED=len(SLOT), ACT=self.n_act, TASK=len(T), OBS=self.n_obs,
                      REW=N_REWARD, INFO=len(INFO), XBAK=dyn.N_STATE, SCRATCH=dyn.N_STATE, OUT=dyn.N_OUT)
        self.OFF = np.concatenate([[0], np.cumsum([widths[b] for b in R._fields])]).astype(np.int64)
        self.ROWS = np.zeros((n, int(self.OFF[-1])))
        self._views()
        self.P[:] = dyn.pack_params(params, None)
        self.U = np.zeros((n, self.nsub_max, 2))
        # noise samples per period
        nh = max(-(-m // dyn.noise_hold_steps(params, h)) for m, h in zip(nsubs, hs, strict=True))
        self.noise_rows = nh * self.n_steps + 1
        self.NOISE_EP = np.zeros((n, self.noise_rows if params.sensor_noise_rms > 0 else 1, 2))
        self.NOISE = np.zeros((n, self.nsub_max, 2))
        self.record_every_substep = False
        self.REC_X = np.zeros((n, self.nsub_max, dyn.N_STATE))
        self.REC_O = np.zeros((n, self.nsub_max, dyn.N_OUT))
        self.HIST = np.zeros((n, self.n_steps + 1, len(H)))
        self.DONE = np.zeros(n, dtype=np.bool_)
        #: the ball's radius, mass, stiffness and damping per row (NaN without a ball): ``P``'s entries, copied
        #: at reset (``P`` changes only there) for :meth:`privileged_batch`
        self.BALL_PARAMS = np.full((n, 4), np.nan)
        self.episodes: list[dict | None] = [None] * n
        #: a TimeLimit shorter than ``duration`` ends the episode there (so that metrics are still reported)
        self.step_cap: int | None = None
        self._step_fn = kernel.step_parallel if self.parallel else kernel.step_serial
        self._observe_reset = kernel.observe_reset

    def set_physics_step(self, i: int, h: float) -> None:
        """Row ``i``'s physics step, substeps per period, control and noise holds (layout T.H ...)."""
        self.TASK[i, T.H] = h
        self.TASK[i, T.NSUB] = steps_per_period(self.period, h)
        self.TASK[i, T.HOLD] = dyn.hold_steps_for(self.params, h)
        self.TASK[i, T.NOISE_HOLD] = dyn.noise_hold_steps(self.params, h)

    @property
    def h(self) -> float:
        """Physics step of row 0 [s] (per row: ``TASK[:, T.H]``)."""
        return float(self.TASK[0, T.H])

    @property
    def nsub(self) -> int:
        """Physics steps per agent period of row 0 (per row: ``TASK[:, T.NSUB]``)."""
        return int(self.TASK[0, T.NSUB])

    # --- reset and step ---
    def reset_row(self, i: int, rng: np.random.Generator, options: dict | None) -> None:
        """Start row ``i``'s next episode from ``rng`` (the object, then the sensor noise), or with ``options``
        (the task's keys, and ``noise_seed``: :func:`noise_rng`)."""
        noise_seed = None
        if options and "noise_seed" in options:
            options = dict(options)
            noise_seed = check_noise_seed(options.pop("noise_seed"))
            options = options or None
        episode = self.task.sample(rng, options)
        self.episodes[i] = episode
        self.AUX[i] = 0.0
        self.TASK[i] = 0.0
        self.TASK[i, T.DONE] = self.n_steps if self.step_cap is None else min(self.n_steps, self.step_cap)
        self.HIST[i] = 0.0
        self.BASE[i] = 0.0
        self.task.setup(self, i, episode)  # sets P, X, SC, SS, TASK targets
        self.BALL_PARAMS[i] = self.P[i, _BALL_PARAMS] if self.P[i, dyn.P_BALL] > 0 else np.nan
        ball = episode.get("ball")
        self.set_physics_step(i, self._fixed_step if self._fixed_step is not None else
                              physics_step_for(self.params, ball, self.period, max_step=self.task.max_physics_step))
        if self.params.sensor_noise_rms > 0:
            sigma = self.params.sensor_noise_rms
            self.NOISE_EP[i] = rng.normal(0.0, sigma, size=(self.noise_rows, 2))  # always drawn: rng's stream
            if noise_seed is not None:  # stays that of the seed, whatever the option
                self.NOISE_EP[i] = noise_rng(noise_seed).normal(0.0, sigma, size=(self.noise_rows, 2))
        self._observe_reset(self.X[i], self.AUX[i], self.P[i], self.SS[i], self.SC[i], self.BASE[i], self.APPLIED[i],
                         self.k, self.TASK[i], self.NOISE_EP[i], self.HIST[i], self.OBS[i], self.INFO[i],
                         self.SCRATCH[i], self.OUT[i])

    def step(self, actions: np.ndarray | None = None) -> None:
        """Advance every row one agent period with ``actions`` (N, n_act) (None: ``ACT`` already filled)."""
        if actions is not None:
            self.ACT[:] = actions
        self._step_fn(*self._args)

    _BLOCKS = R._fields

    def _views(self) -> None:
        """Named (n, width) views of the blocks of ``ROWS`` (``self.X`` etc.); ``RESULT``: the adjacent blocks
        REW and INFO (a step's rewards and infos, see :func:`_privileged`); ``row0``: row 0's ACT, OBS and
        RESULT (the single env's step)."""
        for j, name in enumerate(self._BLOCKS):
            setattr(self, name, self.ROWS[:, self.OFF[j]:self.OFF[j + 1]])
        self.RESULT = self.ROWS[:, self.OFF[R.REW]:self.OFF[R.INFO + 1]]
        self.row0 = (self.ACT[0], self.OBS[0], self.RESULT[0])

    def _bind(self) -> None:
        # one prebuilt argument tuple: the kernel call is the only per-step work besides reading results
        self._args = (self.ROWS, self.OFF, self.ACT_CFG, self.k, self.U, self.NOISE_EP, self.NOISE, self.REC_X,
                      self.REC_O, 1 if self.record_every_substep else 0, self.HIST, self.DONE)

    def __getstate__(self):
        d = dict(self.__dict__)
        for name in ("_args", "RESULT", "row0") + self._BLOCKS:
            d.pop(name, None)  # views would unpickle as copies
        return d

    def __setstate__(self, d):
        n = len(d.get("OFF", ())) - 1
        if n != len(self._BLOCKS):
            raise StateVersionError(
                f"GripperCore state pickled by another version of impedance_envs: its row layout has {n} blocks, "
                f"this version's {len(self._BLOCKS)} ({', '.join(self._BLOCKS)}); unpickle it with the version "
                "that saved it (the git commit in the run's versions.yaml)")
        self.__dict__.update(d)
        self._views()
        self._bind()

    # --- helpers for tasks, baselines and tests ---
    def encode(self, values: np.ndarray) -> np.ndarray:
        """Absolute-mode action reproducing commands and gains ``values`` (N, 8) (u1, u2, a..f): the inverse
        of the action map (up to float32 rounding and clipping)."""
        if self.action_mode != "absolute":
            raise ValueError("encode() is the inverse of the absolute action map; this env has "
                             "action_mode='residual' (there the analog baseline is the zero action)")
        values = np.atleast_2d(values)
        out = np.empty((values.shape[0], self.n_act), dtype=np.float32)
        for j, (s, kind) in enumerate(zip(self.slots, self.kinds, strict=False)):
            v = values[:, s]
            if kind == KIND.ABS_LOG:
                x = 2.0 * np.log(np.maximum(v, self.p0[j]) / self.p0[j]) / self.p1[j] - 1.0
            else:
                x = 2.0 * (v - self.p0[j]) / self.p1[j] - 1.0 if self.p1[j] > 0 else np.zeros_like(v)
            out[:, j] = np.clip(x, -1.0, 1.0)
        return out

    def baseline_action(self) -> np.ndarray:
        """(N, n_act) actions that apply the analog baseline's schedule for the next period."""
        if self.action_mode == "residual":
            return np.zeros((self.n, self.n_act), dtype=np.float32)
        return self.encode(self.BASE)

    def terminal_reward(self, i: int, metrics: dict) -> float:
        """Row ``i``'s terminal term (:attr:`Task.terminal_term`) at the end of its episode with ``metrics``
        (0 without one): ``w * (-composite - the per-step terms paid)``."""
        slot = self._terminal_slot
        if slot is None:
            return 0.0
        w = self.k[K.W0 + slot]
        return float(w * (-composite_score(self.task.composite_env, metrics) - self.TASK[i, T.REW_SUM])) if w else 0.0

    def metrics(self, i: int) -> dict:
        n = int(self.TASK[i, T.STEP])
        m = self.task.metrics(self.HIST[i, : n + 1], self.TASK[i], n)
        m["diverged"] = bool(self.TASK[i, T.DIVERGED] > 0)
        if m["diverged"]:  # diverging never scores better than any finished episode
            m.update(self.task.worst_metrics(m))
            m["success"] = False
        return m

    def privileged_batch(self) -> dict:
        """:meth:`privileged` for all rows as arrays (ball parameters NaN where there is no ball)."""
        params = self.BALL_PARAMS.copy()
        info = self.INFO
        return {"contact_force": info[:, INFO.FL:INFO.FR + 1].copy(),
                "finger_position": info[:, INFO.X1:INFO.X2 + 1].copy(),
                "ball_position": info[:, INFO.XB].copy(), "ball_velocity": info[:, INFO.VB].copy(),
                "ball": dict(zip(("radius", "mass", "stiffness", "damping"), params.T, strict=False))}

    def privileged(self, i: int) -> dict:
        """True quantities the hardware does not sense (for asymmetric critics and analysis)."""
        return _privileged(self.RESULT[i].tolist(), self.episodes[i].get("ball_dict"))


#: Columns of ``P`` with the ball's radius, mass, stiffness and damping (consecutive).
_BALL_PARAMS = slice(dyn.P_R, dyn.P_P3 + 1)
assert [dyn.P_R, dyn.P_M3, dyn.P_K3, dyn.P_P3] == list(range(dyn.P_R, dyn.P_P3 + 1))
_NO_ROWS = np.zeros(0, dtype=np.intp)
# entries of a ``RESULT`` row (REW then INFO) as a list
_FL, _FR, _X1, _X2, _XB, _VB, _DIVERGED = (N_REWARD + j for j in INFO)


def _privileged(r: list, ball: dict | None) -> dict:
    """``info["privileged"]`` from a ``RESULT`` row as a list ``r`` and the episode's ball (a dict or None,
    copied: the caller may change the info)."""
    return {"contact_force": (r[_FL], r[_FR]), "finger_position": (r[_X1], r[_X2]), "ball_position": r[_XB],
            "ball_velocity": r[_VB], "ball": dict(ball) if ball else None}


_COMMON_KW = dict(physics_step=DEFAULT_PHYSICS_STEP, period=DEFAULT_PERIOD, action_mode="residual",
                  control_reference=False, common_mode_acceleration=False, residual_scale=8.0,
                  reference_scale=5e-3, privileged_obs=False, reward_weights=None)


def _make_params(params: GripperParams | None, hardware: bool, default: GripperParams) -> GripperParams:
    hardware = check_bool("hardware", hardware)
    if params is not None and not isinstance(params, GripperParams):
        raise ValueError(f"params must be a GripperParams, got {type(params).__name__}")
    if params is not None and hardware:
        raise ValueError("pass either params or hardware=True (GripperParams.hardware()), not both")
    if params is not None:
        return params
    if hardware:
        return GripperParams.hardware()
    return default


class _Common:
    """Construction shared by the single and the batched env."""

    task_class: type = Task
    default_params = GripperParams(differentiator_tau=ENV_DIFFERENTIATOR_TAU)

    def _build(self, n: int, parallel: bool, kwargs: dict):
        common = {key: kwargs.pop(key, default) for key, default in _COMMON_KW.items()}
        for key in ("control_reference", "common_mode_acceleration", "privileged_obs"):
            check_bool(key, common[key])
        if common["reward_weights"] is not None and not isinstance(common["reward_weights"], dict):
            raise ValueError(f"reward_weights must be a dict of term -> weight, got {common['reward_weights']!r}")
        params = _make_params(kwargs.pop("params", None), kwargs.pop("hardware", False), self.default_params)
        duration = kwargs.pop("duration", self.task_class.default_duration)
        self.render_mode = kwargs.pop("render_mode", None)
        if self.render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {self.render_mode!r}")
        self._record = check_bool("record", kwargs.pop("record", False))
        if not isinstance(common["physics_step"], str):
            steps_per_period(common["period"], common["physics_step"])
        task = self.task_class(params, common["period"], **kwargs)
        core = GripperCore(task, n, duration=duration, parallel=parallel, **common)
        core.record_every_substep = self._record
        core._bind()
        obs_space = spaces.Box(-np.inf, np.inf, shape=(core.n_obs,), dtype=np.float32)
        act_space = spaces.Box(-1.0, 1.0, shape=(core.n_act,), dtype=np.float32)
        return core, obs_space, act_space


class GripperEnv(_Common, gym.Env):
    """One gripper (see the task subclasses for the documentation)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, **kwargs):
        self.core, self.observation_space, self.action_space = self._build(1, False, kwargs)
        self._act_shape = self.action_space.shape
        self._names = self.core.term_slots
        self._terminal_name = f"reward_{self.core.task.terminal_term}"
        self._renderer = None
        self._trace: list | None = None

    @property
    def params(self) -> GripperParams:
        return self.core.params

    @property
    def reset_option_keys(self) -> tuple:
        """The keys ``reset(options=...)`` accepts (see the task's docstring)."""
        return self.core.task.option_keys + ("noise_seed",)

    @property
    def sensor_noise(self) -> bool:
        """Whether episodes carry sensor noise, drawn apart from the object under ``options["noise_seed"]``
        (:func:`noise_rng`; tools that must not see an episode's own noise, such as :mod:`eval.oracle`, ask)."""
        return self.core.params.sensor_noise_rms > 0

    @property
    def episode(self) -> dict | None:
        return self.core.episodes[0]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if self.spec is not None and self.spec.max_episode_steps:
            self.core.step_cap = int(self.spec.max_episode_steps)
        self.core.reset_row(0, self.np_random, check_options(options) or None)
        if self._record:
            self._trace = []
        return self.core.OBS[0].astype(np.float32), {"privileged": self.core.privileged(0)}

    def step(self, action):
        # lean on purpose (it is most of the env's Python time): row 0's views are bound once (core.row0), the
        # rewards and the privileged quantities come with one tolist() of the RESULT row
        core = self.core
        act, obs, result = core.row0
        act[...] = check_action(action, self._act_shape, labels=core.action_names)
        core._step_fn(*core._args)
        if self._trace is not None:
            n = core.nsub
            self._trace.append((core.REC_X[0, :n].copy(), core.REC_O[0, :n].copy(), core.U[0, 0].copy(),
                                core.APPLIED[0].copy()))
        r = result.tolist()
        terminated = r[_DIVERGED] > 0.0
        info = {name: r[slot] for name, slot in self._names}  # (cheaper than dict(zip(...)))
        info["privileged"] = _privileged(r, core.episodes[0].get("ball_dict"))
        truncated = False
        reward = sum(r[:N_REWARD])
        if core.DONE[0]:
            info["metrics"] = core.metrics(0)
            truncated = not terminated
            if core._terminal_slot is not None:  # the task's terminal term (Task.terminal_term)
                extra = core.terminal_reward(0, info["metrics"])
                info[self._terminal_name] += extra
                reward += extra
        # a fresh float32 array: an observation returned earlier is never changed by a later step
        return obs.astype(np.float32), reward, terminated, truncated, info

    def baseline_action(self) -> np.ndarray:
        """The action that applies the analog baseline for the next period (zeros in residual mode)."""
        return self.core.baseline_action()[0]

    def encode_action(self, command=(0.0, 0.0), gains: Gains = Gains()) -> np.ndarray:
        """Absolute-mode action that applies ``command`` (u1, u2) [m] and ``gains``."""
        return self.core.encode(np.r_[command, gains.to_array()][None])[0]

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from impedance_envs.gripper.envs.render import render_frame
        if self._renderer is None:
            from impedance_envs.gripper.envs.render import GripperRenderer
            self._renderer = GripperRenderer()
        return render_frame(self._renderer, self.core, 0)

    def plot_episode(self, path=None):
        """Paper-style figure (Brown 1985 Figs. 4-10 layout) of the episode recorded with ``record=True``."""
        from impedance_envs.gripper.envs.render import plot_episode
        if self._trace is None:
            raise ValueError("plot_episode needs the env built with record=True (recording is off by default "
                             "to keep step() lean)")
        return plot_episode(self, self._trace, path)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        d = dict(self.__dict__)
        d["_renderer"] = None
        return d


class GripperVectorEnv(_Common, VectorEnv):
    """N grippers stepped in one compiled call (threads over envs); same kernel as :class:`GripperEnv`.

    ``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` builds it. Env ``i``
    reset with ``seed=s`` equals the single env reset with ``seed=s + i``. Autoreset follows
    ``autoreset_mode`` (default NEXT_STEP, gymnasium's default; SAME_STEP returns the reset observation and puts
    the final one in ``info["final_obs"]`` and the metrics and the finished episode's privileged state in
    ``info["final_info"]``, as the SB3 adapter uses). ``info["privileged"]`` is always of the returned
    observations (a reset row's: its new episode's). ``info["metrics"]`` (dict of arrays, NaN where
    ``info["_metrics"]`` is False) at every episode end.

    Action validation: ``step`` raises ValueError, naming the env row and the index within it
    (``actions[3, 1] (env 3, index 1, 'b')``), for actions that are not a real numeric array of exactly
    ``(num_envs, n)`` or that hold a NaN or infinite element; finite values outside [-1, 1] are clipped. The
    same check as the single env (:func:`impedance_envs._validation.check_action`).
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 **kwargs):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        cap = kwargs.pop("max_episode_steps", None)
        if check_bool("record", kwargs.get("record", False)):
            raise ValueError("record=True (per-physics-step recording for plot_episode) is for the single env")
        mode = AutoresetMode(autoreset_mode)
        if mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode DISABLED is not supported; use NEXT_STEP or SAME_STEP")
        self.num_envs = int(num_envs)
        self.core, self.single_observation_space, self.single_action_space = self._build(self.num_envs, True,
                                                                                        kwargs)
        self.metadata = dict(self.metadata, autoreset_mode=mode)
        self.core.step_cap = None if cap is None else int(cap)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self._rngs = [np.random.default_rng() for _ in range(self.num_envs)]
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        self._any_needs_reset = False  # _needs_reset.any(), kept beside it (a numpy call less per step)
        self._names = self.core.term_slots
        self._terminal_name = f"reward_{self.core.task.terminal_term}"

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, (int, np.integer)) else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed list must have {self.num_envs} entries, got {len(seeds)}")
            # gymnasium.Env.reset seeds np_random with seeding.np_random(seed); match it exactly
            self._rngs = [gym.utils.seeding.np_random(s)[0] if s is not None else np.random.default_rng()
                          for s in seeds]
        options = check_options(options)
        mask = options.pop("reset_mask", None)
        opts = options
        rows = range(self.num_envs) if mask is None else np.flatnonzero(mask)
        per_row = None  # noise_seed: one for every reset row, or a sequence of num_envs (row i takes entry i)
        if isinstance(opts.get("noise_seed"), (list, tuple, np.ndarray)):
            per_row = list(opts.pop("noise_seed"))
            if len(per_row) != self.num_envs:
                raise ValueError(f"options['noise_seed'] as a sequence must have {self.num_envs} entries (one per "
                                 f"env), got {len(per_row)}")
        for i in rows:
            row_opts = opts if per_row is None else {**opts, "noise_seed": per_row[i]}
            self.core.reset_row(i, self._rngs[i], row_opts or None)
            self._needs_reset[i] = False
        self._any_needs_reset = bool(self._needs_reset.any())
        return self.core.OBS.astype(np.float32), {"privileged": self.core.privileged_batch()}

    def step(self, actions):
        core = self.core
        pending = np.flatnonzero(self._needs_reset) if self._any_needs_reset else _NO_ROWS
        core.step(check_action(actions, (self.num_envs, core.n_act), name="actions", labels=core.action_names))
        rewards = core.REW.sum(axis=1)
        done = core.DONE.copy()
        terminated = core.TASK[:, T.DIVERGED] > 0
        truncated = done & ~terminated
        terms = core.REW.T.copy()  # one copy; its rows are the terms' arrays
        info: dict[str, Any] = {name: terms[slot] for name, slot in self._names}
        finished = np.flatnonzero(done)
        mode = self.metadata["autoreset_mode"]
        if mode == AutoresetMode.NEXT_STEP and pending.size:
            # the rows finished last step: this step's transition is the reset (gymnasium NEXT_STEP semantics)
            for i in pending:
                core.reset_row(i, self._rngs[i], None)
            rewards[pending] = 0.0
            terminated[pending] = False
            truncated[pending] = False
            for name, _ in self._names:
                info[name][pending] = 0.0
            finished = np.setdiff1d(finished, pending)
        # after the NEXT_STEP resets: a reset row's privileged state is its new episode's, as its observation
        info["privileged"] = core.privileged_batch()
        if self._any_needs_reset:
            self._needs_reset[:] = False
            self._any_needs_reset = False
        if finished.size:
            metrics = {i: core.metrics(i) for i in finished}
            if core._terminal_slot is not None:  # the task's terminal term (Task.terminal_term)
                for i in finished:
                    extra = core.terminal_reward(i, metrics[i])
                    rewards[i] += extra
                    info[self._terminal_name][i] += extra
            keys = list(next(iter(metrics.values())).keys())
            info["metrics"] = {key: np.array([metrics[i][key] if i in metrics else np.nan
                                              for i in range(self.num_envs)], dtype=float) for key in keys}
            info["_metrics"] = np.isin(np.arange(self.num_envs), finished)
        obs = core.OBS.astype(np.float32)
        if finished.size and mode == AutoresetMode.SAME_STEP:
            final_obs = np.full(self.num_envs, None, dtype=object)  # filled one by one: never a 2-D object array
            for i in finished:
                final_obs[i] = obs[i].copy()
            info["final_obs"] = final_obs
            info["_final_obs"] = np.isin(np.arange(self.num_envs), finished)
            info["final_info"] = {"metrics": info["metrics"], "_metrics": info["_metrics"],
                                  "privileged": info["privileged"]}
            info["_final_info"] = info["_final_obs"]
            for i in finished:
                core.reset_row(i, self._rngs[i], None)
            obs = core.OBS.astype(np.float32)
            info["privileged"] = core.privileged_batch()  # of the returned observations (the new episodes)
        elif finished.size:
            self._needs_reset[finished] = True
            self._any_needs_reset = True
        return obs, rewards, terminated, truncated, info

    def baseline_action(self) -> np.ndarray:
        """(N, n_act) actions that apply the analog baseline for the next period (zeros in residual mode)."""
        return self.core.baseline_action()

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from impedance_envs.gripper.envs.render import GripperRenderer, render_frame
        if getattr(self, "_renderer", None) is None:
            self._renderer = GripperRenderer()
        return tuple(render_frame(self._renderer, self.core, i) for i in range(self.num_envs))
