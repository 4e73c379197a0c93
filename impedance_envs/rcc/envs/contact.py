"""``RccContact-v0``: reach a target contact force on a surface of unknown stiffness (Kazerooni 1988,
Sections V-VI). The shared action, its H maps and the stability projection: :mod:`~impedance_envs.rcc.envs.base`."""

from __future__ import annotations

import functools
import math

import numpy as np
from gymnasium import spaces

from impedance_envs._validation import check_number, check_options
from impedance_envs.rcc import control as C
from impedance_envs.rcc.envs import kernel as K
from impedance_envs.rcc.envs.base import (
    OBS_DTYPE,
    PROJECTION_MARGIN,
    _action_floats,
    _add_box,
    _bound,
    _RccEnv,
)
from impedance_envs.rcc.model import TOOL_RADIUS
from impedance_envs.rcc.params import RccParams
from impedance_envs.rcc.sim import ENV_PYTHON, RccSim, SpringWall


class RccContactEnv(_RccEnv):
    """## Description
    The active RCC of H. Kazerooni (1988) approaches a flat surface along Xn and must reach a target
    contact force quickly, without instability (chatter) or separation. The surface stiffness E and
    its distance are unknown. The command r_n ramps at 20 mm/s to 4 mm beyond the nominal endpoint and
    holds; the contact force is then set by the compensator H the agent schedules: in the band,
    F = (r - d_w) / (S_n + H_n + 1/E) (eqs. (6), (10)). Against stiff surfaces large H_n destabilizes
    the sampled loop (Section V, eqs. (8), (11)-(14)). MuJoCo simulates the 5-bar linkage (loop closed
    by an equality constraint), the PD position loop G at 1 kHz and the force sensor.

    ## Action Space
    ``Box(-1, 1, (3,), float32)``: H_n, H_t and the corner of the normal H low-pass (see module
    docstring for the affine maps).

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
    | 0   | endpoint deflection Xn                       | -10 | 10  | mm             |
    | 1   | endpoint velocity dXn/dt                     | -10 | 10  | 0.05 m/s       |
    | 2   | measured normal force Fn                     | -10 | 10  | 2 N            |
    | 3   | target force F*                              | 0   | 1   | 2 N            |
    | 4   | force error (Fn - F*) / F*                   | -10 | 10  | 1              |
    | 5   | normal command r_n                           | 0   | 1   | 4 mm           |
    | 6   | applied H_n / H_N_MAX                        | 0   | 1   | 1              |
    | 7   | applied H_t / H_T_MAX                        | 0   | 1   | 1              |
    | 8   | previous action a2 (corner)                  | -1  | 1   | 1              |
    | 9   | elapsed time / episode duration              | 0   | 1   | 1              |
    | 10  | endpoint deflection Xt                       | -10 | 10  | mm             |
    | 11  | measured tangential force Ft                 | -10 | 10  | 2 N            |

    ## Rewards
    ``reward = reward_force + reward_chatter + reward_separation + reward_success + reward_diverged``
    (each in ``info``): ``reward_force = -min(|Fn - F*| / F*, 2) / N`` (N steps per episode),
    ``reward_chatter = -0.5 min(|dFn| / F*, 2) / N`` (force change over the step),
    ``reward_separation = -0.2`` per loss of contact after the force first exceeded F*/2,
    ``reward_success = -1`` once, on the last step of an episode that runs its full length without
    ``success`` (metrics below; so the return ranks policies as the composite score does),
    ``reward_diverged = -10`` once if the simulation diverges (on that step the other terms are 0:
    a blown-up simulation has no force reading).

    ## Starting State
    Linkage at the nominal pose of Fig. 8 at rest. Per episode: E log-uniform in
    [3e3, 1e5] N/m (the surface is a spring with damping ratio 0.1 on the endpoint mass), wall
    distance uniform in [0.5, 1.5] mm, F* uniform in [1.0, 1.6] N (every such
    target is reachable by a constant H within the stability bound).

    ## Episode End
    Terminated when the simulation diverges (``info["diverged"] = True``; the observation stays
    finite). Truncated after 0.6 s (300 steps at the default frame_skip). ``info["metrics"]`` at
    the end: settle_time [s] (from which |Fn - F*| <= 5 % F* holds to the end; inf if never, and a
    diverged episode never settles), final_force_error (relative), rms_force_error (relative, after
    first contact; 1 if the force never exceeds F*/2), force_ripple (peak to peak over the last 20 %
    of the episode, relative to F*) -- relative errors clipped to 2, a diverged episode scores 2 on
    each --, peak_force [N], separations, diverged, success (settled by 80 % of the episode, i.e.
    0.48 s, no separation, not diverged; the per-object oracle of ``eval.oracle`` succeeds on 20 of 20
    training and 20 of 20 held-out surfaces, the paper's fixed H on 21 % and the tuned constant H on 33 % of
    48 training surfaces), time [s], stiffness [N/m], target_force [N],
    closure_violation [m] (the 5-bar's ``connect`` equality residual at the end).

    ## Arguments
    ``render_mode`` (None | "rgb_array"), ``frame_skip`` (control periods of 1 ms per step, 2),
    ``stability`` ("project" | "report"), ``params`` (:class:`RccParams`), ``width``, ``height``,
    ``duration`` [s] (0.6). ``reset(options=...)`` keys: ``stiffness`` [N/m], ``wall_distance`` [m],
    ``target_force`` [N] fix the surface for held-out evaluation.

    ## Version History
    * v0: initial version.
    """

    STIFFNESS_RANGE = (3.0e3, 1.0e5)
    WALL_RANGE = (0.5e-3, 1.5e-3)
    TARGET_RANGE = (1.0, 1.6)
    APPROACH_SPEED = 0.02
    WALL_DAMPING_RATIO = 0.1
    COMMAND_MAX = 4.0e-3
    #: the keys reset(options=...) accepts
    reset_option_keys = ("stiffness", "wall_distance", "target_force")

    def __init__(self, render_mode=None, frame_skip: int = 2, stability: str = "project",
                 params: RccParams | None = None, width: int = 480, height: int = 360,
                 duration: float = 0.6):
        super().__init__(render_mode, frame_skip, stability, params, width, height)
        check_number("duration", duration, low=0.0, low_open=True)
        if duration < self.dt:
            raise ValueError(f"duration = {duration!r} s is shorter than one step (frame_skip = {self.frame_skip} "
                             f"control periods = {self.dt!r} s)")
        self.duration = float(duration)
        self.n_steps = int(round(self.duration / self.dt))
        self.observation_space = spaces.Box(-10.0, 10.0, shape=(12,), dtype=np.float32)
        _, table = _contact_bound_table(self.params, self.STIFFNESS_RANGE, self.WALL_DAMPING_RATIO)
        self._bound = (PROJECTION_MARGIN * float(table.min()),
                       PROJECTION_MARGIN * _bound(self.params, 0, 0.0, 0.0))  # Xt: free space
        self.wall = SpringWall(self.STIFFNESS_RANGE[0], self.WALL_RANGE[0], axis=1, side=1)
        self.sim = RccSim(self.params, self.wall)
        # the compiled step's numbers (kernel.C_*) and the episode's normal forces (at most one per step)
        self._e = self._new_vector(K.N_CONTACT, self.n_steps)
        self._e[[K.C_SPEED, K.C_CMD_MAX]] = self.APPROACH_SPEED, self.COMMAND_MAX
        self._hist = np.zeros(self.n_steps + 1)
        self._take_episode_bound()

    target_force = property(lambda self: float(self._e[K.C_F]),
                            lambda self, v: self._e.__setitem__(K.C_F, v), doc="F* of the episode [N].")
    _separations = property(lambda self: int(self._e[K.C_SEPARATIONS]), doc="Separations so far in the episode.")

    @property
    def _forces(self) -> np.ndarray:
        """The normal force [N] at the end of every step of the episode so far (not after divergence)."""
        return self._hist[:int(self._e[K.C_N_HIST])]

    def _wall_damping(self, E: float, axis: int) -> float:
        return 2 * self.WALL_DAMPING_RATIO * math.sqrt(E * self.gains.mass[axis])

    def _actual_bound(self, actual_stiffness: tuple[float, float]) -> tuple[float, float]:
        """As the base class, with the normal bound read from a table over the stiffness range: the
        smaller of the two neighbouring grid values (a conservative flag, no bisection per episode)."""
        E_t, E_n = (float(v) for v in actual_stiffness)
        grid, bounds = _contact_bound_table(self.params, self.STIFFNESS_RANGE, self.WALL_DAMPING_RATIO)
        i = int(np.searchsorted(grid, E_n))
        if 0 < i < len(grid):
            b_n = min(bounds[i - 1], bounds[i])
        else:
            b_n = _bound(self.params, 1, E_n, self._wall_damping(E_n, 1))
        return b_n, _bound(self.params, 0, E_t, self._wall_damping(E_t, 0))

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = check_options(options)
        rng = self.np_random
        lo, hi = self.STIFFNESS_RANGE
        sampled = {"stiffness": math.exp(rng.uniform(math.log(lo), math.log(hi))),
                   "wall_distance": rng.uniform(*self.WALL_RANGE), "target_force": rng.uniform(*self.TARGET_RANGE)}
        unknown = set(options) - set(sampled)
        if unknown:
            raise ValueError(f"unknown reset options: {sorted(unknown)}; known: {sorted(sampled)}")
        E, d_w, F_t = (check_number(f"options[{name!r}]", options[name], low=0.0, low_open=True)
                       if name in options else float(v) for name, v in sampled.items())
        self.wall.stiffness, self.wall.position = E, d_w
        # a lightly damped surface: damping ratio 0.1 of the endpoint mass on the spring E
        self.wall.damping = self._wall_damping(E, 1)
        self.target_force = F_t
        self.sim.reset()
        self._reset_schedule()
        self._e[[K.C_F_PREV, K.C_CONTACT, K.C_SEPARATIONS, K.C_N_HIST]] = 0.0
        obs = np.empty(12, OBS_DTYPE)
        K.contact_observe(self.sim.address_row, self._e, obs)
        return obs, {"diverged": False}

    def step(self, action):
        a0, a1, a2 = _action_floats(action)
        obs = np.empty(12, OBS_DTYPE)
        sim = self.sim
        if sim.compiled and sim._env_kind != ENV_PYTHON:  # one compiled call: action, periods, the rest
            out = K.contact_step(sim._ptr, self._e, self._hist, a0, a1, a2, obs)
        else:
            sim.run_command(*self._act(a0, a1, a2))
            out = K.contact_finish(sim._ptr, self._e, self._hist, obs)
        return self._outputs(out, obs)

    def _act(self, a0: float, a1: float, a2: float) -> tuple:
        """Apply a checked action (clipped to [-1, 1]; the maps of the base module's docstring); returns the
        :meth:`RccSim.command` row of the step: ``frame_skip`` control periods on the approach ramp
        (``ramp_command`` at each period's end; the run stops on divergence)."""
        return K.contact_act(self._e, a0, a1, a2)

    def _finish_step(self):
        """The rest of :meth:`step` once the periods ran: (obs, reward, terminated, truncated, info)."""
        obs = np.empty(12, OBS_DTYPE)
        return self._outputs(K.contact_finish(self.sim._ptr, self._e, self._hist, obs), obs)

    def _outputs(self, out: tuple, obs: np.ndarray):
        """(obs, reward, terminated, truncated, info) of a step from what :func:`.kernel.contact_finish` returned
        (the step's bookkeeping, the reward terms but ``reward_success``, and the observation; class docstring,
        ## Rewards). Contact is read from the wall's force law: the sensor reading is filtered and includes the
        tool's inertial force. A diverged step pays only the divergence (and a missed success).

        The info is one dict literal (the hot path of every step): the ``FINISH_INFO`` entries in its order, then
        ``reward_success``, ``stability_bound``, ``stability_violation`` and, at the end, ``metrics``."""
        fn, diverged, truncated, r_force, r_chat, r_sep, r_div, h_n, h_t, n = out
        if n >= len(self._hist):
            self._hist = self._grown(self._hist, n)
        bn, bt = self._step_bound
        info = {"reward_force": r_force, "reward_chatter": r_chat, "reward_separation": r_sep,
                "reward_diverged": r_div, "diverged": diverged, "contact_force": fn, "h_n": h_n, "h_t": h_t,
                "reward_success": 0.0, "stability_bound": self._bound,
                "stability_violation": h_n > bn or h_t > bt}  # _violation with the episode's bound
        r_succ = 0.0
        if diverged or truncated:
            metrics = self._metrics(diverged)
            if truncated and not metrics["success"]:
                info["reward_success"] = r_succ = -self.SUCCESS_WEIGHT
            info["metrics"] = metrics
        return obs, self._reward(r_force, r_chat, r_sep, r_succ, r_div), diverged, truncated, info

    #: the entries of a step's info that :func:`.kernel.contact_finish` returns, by their place in what it returns
    #: (the batched env reads them from its output rows); the others: ``reward_success`` (0 but at a missed
    #: success), ``stability_bound``, ``stability_violation`` and, at the end, ``metrics``
    FINISH_INFO = {"reward_force": 3, "reward_chatter": 4, "reward_separation": 5, "reward_diverged": 6,
                   "diverged": 1, "contact_force": 0, "h_n": 7, "h_t": 8}

    @staticmethod
    def _reward(r_force, r_chat, r_sep, r_succ, r_div):
        """The step's reward from its terms (class docstring, ## Rewards); floats or arrays (the batched env)."""
        return r_force + r_chat + r_sep + r_succ + r_div

    def _actual_stiffness(self) -> tuple[float, float]:
        return (0.0, self.wall.stiffness)  # free space along Xt, the wall along Xn

    #: relative force errors are clipped to this in the metrics (as in the reward); a diverged episode scores it
    FORCE_ERROR_CAP = 2.0
    #: success: settled (within 5 %) by this fraction of the episode, no separation, not diverged
    SUCCESS_SETTLE_FRACTION = 0.8
    #: reward paid once at the end of an episode that missed ``success`` (the composite score's 1 - success)
    SUCCESS_WEIGHT = 1.0

    def _metrics(self, diverged: bool) -> dict:
        F = self.target_force
        f = self._forces
        err = np.minimum(np.abs(f - F) / F, self.FORCE_ERROR_CAP) if len(f) else np.array([1.0])
        ok = err <= 0.05
        settle = math.inf  # never settled (and a diverged episode never settles)
        if len(ok) and ok[-1] and not diverged:
            bad = np.nonzero(~ok)[0]
            settle = (bad[-1] + 1 if len(bad) else 0) * self.dt
        first = np.nonzero(f > 0.5 * F)[0] if len(f) else []
        rms = float(np.sqrt(np.mean(err[first[0]:] ** 2))) if len(first) else 1.0
        tail = f[int(0.8 * len(f)):] if len(f) >= 5 else np.zeros(1)
        ripple = min(float(np.ptp(tail) / F), self.FORCE_ERROR_CAP)
        final = float(err[-1])
        if diverged:
            rms = final = ripple = self.FORCE_ERROR_CAP
        success = bool(not diverged and settle <= self.SUCCESS_SETTLE_FRACTION * self.duration
                       and self._separations == 0)
        return {"settle_time": float(settle), "final_force_error": final, "rms_force_error": rms,
                "force_ripple": ripple,
                "peak_force": float(f.max()) if len(f) else 0.0, "separations": int(self._separations),
                "diverged": bool(diverged), "success": success, "time": float(self.sim.time),
                "stiffness": float(self.wall.stiffness),
                "target_force": float(F), "closure_violation": self.sim.closure_violation()}

    def _decorate_scene(self, scene) -> None:
        nx, ny = self.sim.nominal
        _add_box(scene, pos=(nx, ny + self.wall.position + 0.01 + TOOL_RADIUS, 0.0), size=(0.02, 0.01, 0.004),
                 rgba=(0.35, 0.45, 0.6, 1.0))


@functools.lru_cache(maxsize=16)
def _contact_bound_table(params: RccParams, stiffness_range: tuple[float, float], damping_ratio: float):
    """Normal stability bound of a damped spring wall on a log grid of its stiffness (RccContact)."""
    gains = C.design_gains(params)
    grid = np.geomspace(stiffness_range[0], stiffness_range[1], 49)
    bounds = [C.bound_sampled(gains, 1, E, damping=2 * damping_ratio * math.sqrt(E * gains.mass[1])) for E in grid]
    return grid, np.array(bounds)
