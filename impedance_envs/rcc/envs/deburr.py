"""``RccDeburr-v0``: one deburring pass along an edge (Kazerooni 1988, Section III, Figs. 5-6), the process
of :mod:`impedance_envs.rcc.deburr`. The shared action, its H maps and the stability projection:
:mod:`~impedance_envs.rcc.envs.base`."""

from __future__ import annotations

import math
import numbers

import numpy as np
from gymnasium import spaces

from impedance_envs._validation import check_options
from impedance_envs.rcc import control as C
from impedance_envs.rcc.deburr import DeburrParams, DeburrProcess, part_from_options, random_part
from impedance_envs.rcc.envs import kernel as K
from impedance_envs.rcc.envs.base import (
    OBS_DTYPE,
    PROJECTION_MARGIN,
    _action_floats,
    _add_box,
    _RccEnv,
)
from impedance_envs.rcc.model import TOOL_RADIUS
from impedance_envs.rcc.params import RccParams
from impedance_envs.rcc.sim import ENV_PYTHON, RccSim


class RccDeburrEnv(_RccEnv):
    """## Description
    One deburring pass along an edge (Kazerooni 1988, Section III, Figs. 5-6). The robot carries the
    active RCC along a 16 mm edge of a mild-steel part at 10 mm/s with low-frequency oscillation and a
    fixturing error; the air pencil grinder (6 mm mounted point, 60,000 rpm, 100 W) must remove the
    burrs and break the edge to a 0.25 mm x 45 deg chamfer, ending within 0.07 mm of the commanded line.
    The process (:mod:`impedance_envs.rcc.deburr`): handbook specific grinding energy u in
    [20, 40] J/mm^3 (unknown per part), F_t = u Q / v_s and F_n = kappa F_t, a wheel-part contact of
    stiffness 1e5 N/m so that plunging costs force, and the spindle speed as a state on the air motor's
    torque-speed line (it stalls only if the load torque exceeds the stall torque, F_t > 21 N, which
    the device cannot press). The plain edge of a mid-range part takes F_n = 1.0 N at 10 mm/s.

    The robot program presses the tool a fixed ``normal_preload`` r_n = 2 mm past the line (ramped in
    over the first 0.5 mm of the edge and out over the last 0.5 mm, from the wheel front's position in
    every 1 ms control period, whatever the agent's period: :func:`impedance_envs.rcc.deburr.program_scale`),
    so the compensator sets the cutting force, F_n ~ r_n / (S_n + H_n) (eq. (10): the cut is far
    stiffer than the device). The agent schedules H: the normal compliance (force level and thus depth
    for the part's unknown hardness; compliant at the robot oscillation frequencies, stiff at the burr
    frequencies through the low-pass corner) and the tangential compliance (slow down on large burrs).
    With the paper's fixed H, F_n = 0.90 N. ``python -m eval.deburr_h_search`` compares constant H
    values (README).

    ## Action Space
    ``Box(-1, 1, (3,), float32)``: H_n, H_t and the corner of the normal H low-pass (module docstring).

    ## Action validation
    ``step`` raises ValueError, naming the action and the offending index, for an action that is not a real
    numeric array of exactly ``action_space.shape`` (no broadcast scalar, no extra axis, no complex, bool or
    object entries) or that holds a NaN or infinite element: Gymnasium's passive checker only warns, and an
    agent emitting NaN is a bug the user must see. Finite values outside [-1, 1] are clipped to the box.
    (:func:`impedance_envs._validation.check_action`, shared by every env of the package.)

    ## Observation Space
    ``Box(-10, 10, (12,), float32)``:

    | idx | observation                                  | min | max | unit (scale)   |
    |-----|----------------------------------------------|-----|-----|----------------|
    | 0   | endpoint deflection Xt                       | -10 | 10  | mm             |
    | 1   | endpoint deflection Xn                       | -10 | 10  | mm             |
    | 2   | endpoint velocity dXt/dt                     | -10 | 10  | 0.02 m/s       |
    | 3   | endpoint velocity dXn/dt                     | -10 | 10  | 0.02 m/s       |
    | 4   | measured tangential force Ft                 | -10 | 10  | F_nom / 2      |
    | 5   | measured normal force Fn                     | -10 | 10  | F_nom          |
    | 6   | progress of the base along the pass          | 0   | 1.5 | 1              |
    | 7   | spindle speed / free speed                   | 0   | 1   | 1              |
    | 8   | applied H_n / H_N_MAX                        | 0   | 1   | 1              |
    | 9   | applied H_t / H_T_MAX                        | 0   | 1   | 1              |
    | 10  | previous action a2 (corner)                  | -1  | 1   | 1              |
    | 11  | low-passed normal force on the H path        | -10 | 10  | F_nom          |

    F_nom = 1.0 N (``env.nominal_force``): the normal force of the plain edge break of a mid-range
    part at the feed speed, from the process's grinding law.

    ## Rewards
    ``reward = reward_surface + reward_stall + reward_force + reward_diverged`` (each in ``info``):
    ``reward_surface = -sum(min(|s| / tol, 5)) / n_cells`` over the profile cells the wheel has left
    behind in this step (the episode sum is minus the mean normalized surface error);
    ``reward_stall = -1`` per spindle stall; ``reward_force = -min(max(Fn - F_lim, 0) / F_lim, 5) / N``
    (F_lim = 3 N); ``reward_diverged = -10`` once if the simulation diverges.

    ## Starting State
    Linkage at the nominal pose at rest, the wheel's front 3 mm (one wheel radius) before the part,
    spindle at free speed. Per episode a random part: burrs (fins 0.1 mm wide, 0-0.25 mm high,
    0.5-3 mm long, gaps 1-5 mm), specific energy, force ratio, robot oscillation (0-0.1 mm at 1-3 Hz),
    fixturing offset (+-0.1 mm) and slope (+-0.2 deg).

    ## Episode End
    Terminated when the pass is complete (the wheel's front has passed the part's end by 3 mm, so it
    has left the part) or the simulation diverges (``info["diverged"] = True``, finite observation:
    any non-finite value in the linkage, the force reading or the process counts). Truncated by the
    time limit (1.5x the base's pass duration, 3.3 s). ``info["metrics"]`` at the end:
    surface_error_max [mm], surface_error_rms [mm], within_tolerance (fraction of the edge with
    |s| <= tol), success (see below), stalls, peak_normal_force [N] and rms_normal_force [N] (of the
    normal force reading over every 1 ms control period, so that they do not depend on ``frame_skip``),
    min_spindle_speed (fraction of free speed), time [s], completed, diverged,
    oscillation_transmission (amplitude of the surface error at the robot oscillation over its
    amplitude A_r, floored at 0.02 mm: 1 = copied, 0 = compensated), closure_violation [m] (the 5-bar's
    ``connect`` equality residual at the end).

    ``success``: the pass completed without divergence or stall and at least 95 % of the edge lies
    within the tolerance (|s| <= 0.07 mm; ``SUCCESS_FRACTION``). Measured (``eval.deburr_h_search``,
    96 held-out parts, seeds 2000-2095): the paper's fixed H 84 %, the best constant H of a grid on 32
    training parts (H_n = 8.65e-4 m/N, H_t = 0) 89 %; the failures are the hardest parts (cut short)
    and, for the best H, the softest (over-cut).

    ## Arguments
    ``render_mode``, ``frame_skip`` (2), ``stability`` ("project" | "report"), ``params``,
    ``deburr_params`` (:class:`DeburrParams`), ``width``, ``height``. ``reset(options=...)`` fixes the
    part: ``part_seed`` (a non-negative int) or the explicit keys of :meth:`Part.as_options` (``burrs``
    as rows (start, length, height) [m], ``specific_energy`` [J/m^3], ``force_ratio``, ``oscillation``
    (amplitude [m], frequency [Hz], phase), ``fixture`` (offset [m], slope [rad])); bad values raise
    ValueError naming the key.

    ## Version History
    * v0: initial version, then revised in place: handbook grinding energies on a light edge break
      instead of scaled energies on a 1 mm chamfer, wheel envelope and contact stiffness, spindle
      state, fixed program preload, reachable success (same spaces; observations 4, 5, 7, 11 changed
      meaning or scale). Agents trained on the earlier process need retraining. Later, in place: the
      program's scale of r_n updated every control period instead of once per agent step (at frame_skip 10
      the ramp-in had been a staircase of 0.3 mm steps, 2-3 N force spikes); peak_normal_force and
      rms_normal_force over every control period instead of the steps' ends.
    """

    SUCCESS_FRACTION = 0.95
    FINAL_MARGIN = 0.1e-3  # [m] cells this far behind the wheel's rear edge are final

    def __init__(self, render_mode=None, frame_skip: int = 2, stability: str = "project",
                 params: RccParams | None = None, deburr_params: DeburrParams | None = None,
                 width: int = 480, height: int = 360):
        super().__init__(render_mode, frame_skip, stability, params, width, height)
        if deburr_params is not None and not isinstance(deburr_params, DeburrParams):
            raise ValueError(f"deburr_params must be a DeburrParams, got {type(deburr_params).__name__}")
        self.dp = deburr_params if deburr_params is not None else DeburrParams()
        self.pass_time = (self.dp.pass_length + 2 * self.dp.lead_in) / self.dp.feed_speed
        self.n_steps = int(math.ceil(self.pass_time / self.dt))
        self.max_steps = int(math.ceil(1.5 * self.n_steps))
        self.observation_space = spaces.Box(-10.0, 10.0, shape=(12,), dtype=np.float32)
        self._bound = (PROJECTION_MARGIN * C.bound_sampled(self.gains, 1, self.dp.contact_stiffness),
                       PROJECTION_MARGIN * C.bound_sampled(self.gains, 0, 1.0e3))
        if not self._bound[0] > 0.0:
            raise ValueError("deburr_params.contact_stiffness is too stiff for the sampled loop even at H = 0 "
                             f"(got {self.dp.contact_stiffness!r} N/m; the default 1e5 N/m allows H_n up to "
                             "2.5e-3 m/N)")
        self.nominal_force = self.dp.nominal_normal_force()  # F_nom [N]: the plain edge, mid-range u and kappa
        self.process = DeburrProcess(self.dp, random_part(np.random.default_rng(0), self.dp),
                                     dt=self.params.physics_timestep)
        self.sim = RccSim(self.params, self.process)
        # the compiled step's numbers (kernel.D_*), the episode's normal forces (at most one per step) and scratch
        # for the surface sums
        dp, e = self.dp, self._new_vector(K.N_DEBURR, self.n_steps)
        e[[K.D_DEPTH, K.D_INV_F_NOM, K.D_PASS, K.D_LEAD_IN, K.D_CELL, K.D_RADIUS,
           K.D_FINAL_MARGIN, K.D_INV_TOL, K.D_N_X, K.D_F_LIM, K.D_MAX_STEPS, K.D_FREE_SPEED]] = (
            dp.normal_preload, 1.0 / self.nominal_force, dp.pass_length, dp.lead_in, dp.cell, dp.wheel_radius,
            self.FINAL_MARGIN, 1.0 / dp.tolerance, len(self.process.x), dp.normal_force_limit, self.max_steps,
            dp.free_speed)
        self._e = e
        self._hist = np.zeros(self.max_steps + 1)
        self._scratch = np.zeros(len(self.process.x))
        self._take_episode_bound()

    @property
    def _forces(self) -> np.ndarray:
        """The normal force [N] at the end of every step of the episode so far (not after divergence)."""
        return self._hist[:int(self._e[K.D_N_HIST])]

    _w_min = property(lambda self: float(self._e[K.D_W_MIN]), doc="The slowest spindle so far (of the free speed).")

    command_depth = property(lambda self: float(self._e[K.D_DEPTH]),
                             lambda self, v: self._e.__setitem__(K.D_DEPTH, v),
                             doc="r_n [m] of the robot program at full scale (``deburr_params.normal_preload``).")

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = check_options(options)
        if "part_seed" in options:
            seed_p = options.pop("part_seed")
            if options:
                raise ValueError(f"part_seed excludes other options, got {sorted(options)}")
            if not (isinstance(seed_p, numbers.Integral) and not isinstance(seed_p, bool) and seed_p >= 0):
                raise ValueError(f"options['part_seed'] must be a non-negative int, got {seed_p!r}")
            part = random_part(np.random.default_rng(int(seed_p)), self.dp)
        elif options:
            part = part_from_options(options, self.dp)
        else:
            part = random_part(self.np_random, self.dp)
        self.process = DeburrProcess(self.dp, part, dt=self.params.physics_timestep)
        self.sim.environment = self.process
        self.sim.reset()
        self._reset_schedule()
        self._e[[K.D_FINAL, K.D_STALLS_SEEN, K.D_N_HIST, K.D_W_MIN]] = (0, 0, 0, 1.0)
        obs = np.empty(12, OBS_DTYPE)
        K.deburr_observe(self.sim.address_row, self._e, obs)
        return obs, {"diverged": False}

    def step(self, action):
        a0, a1, a2 = _action_floats(action)
        obs = np.empty(12, OBS_DTYPE)
        sim = self.sim
        if sim.compiled and sim._env_kind != ENV_PYTHON:  # one compiled call: action, periods, the rest
            out = K.deburr_step(sim._ptr, self._e, self._hist, self._scratch, a0, a1, a2, obs)
        else:
            sim.run_command(*self._act(a0, a1, a2))
            out = K.deburr_finish(sim._ptr, self._e, self._hist, self._scratch, obs)
        return self._outputs(out, obs)

    def _act(self, a0: float, a1: float, a2: float) -> tuple:
        """Apply a checked action (clipped to [-1, 1]; the maps of the base module's docstring); returns the
        :meth:`RccSim.command` row of the step: ``frame_skip`` control periods at the robot program's normal
        preload (Section III; the run stops on divergence or a fault of the process)."""
        return K.deburr_act(self.sim._ptr, self._e, a0, a1, a2)

    def _finish_step(self):
        """The rest of :meth:`step` once the periods ran: (obs, reward, terminated, truncated, info)."""
        obs = np.empty(12, OBS_DTYPE)
        return self._outputs(K.deburr_finish(self.sim._ptr, self._e, self._hist, self._scratch, obs), obs)

    def _outputs(self, out: tuple, obs: np.ndarray):
        """(obs, reward, terminated, truncated, info) of a step from what :func:`.kernel.deburr_finish` returned:
        the reward and its terms (class docstring, ## Rewards), having consumed what the step finished (the
        profile cells now behind the wheel's rear edge at its furthest, all remaining cells once the pass is
        complete, and the new stalls), and the observation.

        The info is one dict literal (the hot path of every step): the ``FINISH_INFO`` entries in its order, then
        ``stability_bound``, ``stability_violation`` and, at the end, ``metrics``."""
        reward, diverged, completed, truncated, stalled, surf, r_stall, r_force, r_div, h_n, h_t, n = out
        if n >= len(self._hist):
            self._hist = self._grown(self._hist, n)
        bn, bt = self._step_bound
        terminated = diverged or completed
        info = {"reward_surface": surf, "reward_stall": r_stall, "reward_force": r_force, "reward_diverged": r_div,
                "diverged": diverged, "stalled": stalled, "h_n": h_n, "h_t": h_t, "stability_bound": self._bound,
                "stability_violation": h_n > bn or h_t > bt}  # _violation with the episode's bound
        if terminated or truncated:
            info["metrics"] = self._metrics(completed, diverged)
        return obs, reward, terminated, truncated, info

    #: the entries of a step's info that :func:`.kernel.deburr_finish` returns, by their place in what it returns
    #: (the batched env reads them from its output rows); the others: ``stability_bound``,
    #: ``stability_violation`` and, at the end, ``metrics``
    FINISH_INFO = {"reward_surface": 5, "reward_stall": 6, "reward_force": 7, "reward_diverged": 8, "diverged": 1,
                   "stalled": 4, "h_n": 9, "h_t": 10}

    def _actual_stiffness(self) -> tuple[float, float]:
        return (1.0e3, self.dp.contact_stiffness)  # a soft contact along Xt, the stalled wheel on the part along Xn

    OSCILLATION_FLOOR = 0.02e-3  # [m] A_r below this is normalized by it (small A_r: noise dominates)

    def _oscillation_transmission(self) -> float:
        """|surface error at the robot oscillation| / max(A_r, 0.02 mm) over the edge (0 without
        oscillation): how much of the robot's oscillation the cut copies (Section III: compensated
        when small)."""
        pr = self.process
        amp, freq, phase = pr.part.oscillation
        if amp <= 0.0 or len(pr.x) < 4:
            return 0.0
        x, e = pr.x, pr.s
        t = (x + self.dp.lead_in) / self.dp.feed_speed  # when the base passed x
        ph = 2 * np.pi * freq * t + phase
        A = np.column_stack([np.sin(ph), np.cos(ph), np.ones_like(ph)])
        coef, *_ = np.linalg.lstsq(A, e, rcond=None)
        return float(np.hypot(coef[0], coef[1]) / max(amp, self.OSCILLATION_FLOOR))

    def _metrics(self, completed: bool, diverged: bool) -> dict:
        pr, tol = self.process, self.dp.tolerance
        err = np.abs(pr.surface_error())
        if not np.all(np.isfinite(err)):
            err = np.abs(pr.s0)  # a non-finite profile (never expected) reports the raw stock
        fn_peak, fn_rms, _ = self.sim.normal_reading_stats  # every 1 ms period, whatever the frame_skip
        within = float(np.mean(err <= tol))
        e_max = float(err.max())
        e_rms = e_max * float(np.sqrt(np.mean((err / e_max) ** 2))) if e_max > 0 else 0.0  # no overflow
        return {"surface_error_max": e_max * 1e3, "surface_error_rms": e_rms * 1e3,
                "within_tolerance": within,
                "success": bool(completed and not diverged and pr.stalls == 0 and within >= self.SUCCESS_FRACTION),
                "stalls": int(pr.stalls), "peak_normal_force": fn_peak,
                "rms_normal_force": fn_rms, "min_spindle_speed": float(self._w_min),
                "time": float(self.sim.time), "completed": bool(completed), "diverged": bool(diverged),
                "oscillation_transmission": self._oscillation_transmission() if not diverged else 0.0,
                "closure_violation": self.sim.closure_violation() if not diverged else 0.0}

    def _decorate_scene(self, scene) -> None:
        # the material profile near the tool, drawn in the world frame of the linkage
        pr, nom = self.process, self.sim.nominal
        bx, by = pr.base
        i0 = int(np.searchsorted(pr.x, bx - 0.02))
        i1 = int(np.searchsorted(pr.x, bx + 0.02))
        if i1 <= i0:
            return
        idx = np.linspace(i0, i1 - 1, 60).astype(int)
        for i in idx:
            x = nom[0] + pr.x[i] - bx
            y = nom[1] + pr.s[i] - by
            _add_box(scene, pos=(x, y + 0.004 + TOOL_RADIUS, 0.0), size=(0.0004, 0.004, 0.002),
                     rgba=(0.35, 0.45, 0.6, 1.0))
