"""Gymnasium environments of the active RCC (Kazerooni 1988): the agent schedules the compensator H of
Fig. 11 while the MuJoCo linkage and its digital impedance controller run underneath.

Both environments share the action: a float32 Box in [-1, 1]^3 mapped affinely to

    H_n = h_max_n (a0 + 1)/2 [m/N],   H_t = h_max_t (a1 + 1)/2 [m/N],
    f_c = 10^(log10(0.5) + (a2 + 1)/2 * (log10(200) - log10(0.5))) [Hz]

where f_c is the corner of the low-pass on the normal H path, H_n(s) = H_n w_c/(s + w_c) (the
frequency shaping of Fig. 6). The stability bound (kwarg ``stability``):

* ``"project"`` (default): (h_max_n, h_max_t) is 90 % of the largest constant H that keeps the
  sampled contact loop stable (:func:`~impedance_envs.rcc.control.bound_sampled`) for every
  environment the task can present, so the whole action box is admissible (projection by scaling,
  no flat region). RccContact takes the minimum over its stiffness range (damped walls) along Xn and
  free space along Xt; RccDeburr the normal bound against a stalled wheel on the part (the
  wheel-part ``contact_stiffness``, 1e5 N/m) and the tangential bound of a soft contact.
* ``"report"``: (h_max_n, h_max_t) = (H_N_MAX, H_T_MAX), beyond the bounds, and
  ``info["stability_violation"]`` says whether the bound for the *actual* environment of the
  episode is exceeded.

``env.unwrapped.h_to_action(h_n, h_t, corner_hz)`` and ``action_to_h(action)`` convert with the
env's own h_max. ``info["stability_bound"]`` is the (H_n, H_t) bound used for projection; the H
applied is in ``info["h_n"]``, ``info["h_t"]`` [m/N]. Constructor input is validated (ValueError
naming the argument). Time: one step is ``frame_skip`` control periods of 1 ms.
"""

from __future__ import annotations

import functools
import math
import numbers
import os

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from impedance_envs._validation import check_action, check_number, check_options
from impedance_envs.rcc import control as C
from impedance_envs.rcc.model import TOOL_RADIUS
from impedance_envs.rcc.deburr import DeburrParams, DeburrProcess, part_from_options, random_part
from impedance_envs.rcc.params import ENV_PARAMS, RccParams

H_N_MAX = 8.0e-3   # [m/N] 1.4 in/lbf: well above the normal stability bound (~4.4e-3)
H_T_MAX = 2.0e-2   # [m/N] 3.5 in/lbf: covers the Fig. 17 controller (2.43 in/lbf)
CORNER_RANGE_HZ = (0.5, 200.0)
ACTION_NAMES = ("H_n", "H_t", "corner")
PROJECTION_MARGIN = 0.9
#: Most control periods per agent step: 1 s at the 1 ms period, longer than any episode (0.6 s, ~2.2 s) needs
MAX_FRAME_SKIP = 1000
_LOG_CORNER = (math.log10(CORNER_RANGE_HZ[0]), math.log10(CORNER_RANGE_HZ[1]))


def _h_of(a0: float, a1: float, a2: float, h_max: tuple[float, float]) -> tuple[float, float, float]:
    """The affine maps of the module docstring for an action already clipped to [-1, 1]."""
    lo, hi = _LOG_CORNER
    return (h_max[0] * 0.5 * (a0 + 1.0), h_max[1] * 0.5 * (a1 + 1.0),
            2 * math.pi * 10 ** (lo + 0.5 * (a2 + 1.0) * (hi - lo)))


def action_to_h(action: np.ndarray, h_max: tuple[float, float] = (H_N_MAX, H_T_MAX)) -> tuple[float, float, float]:
    """(H_n [m/N], H_t [m/N], corner [rad/s]) of an action in [-1, 1]^3 (module docstring)."""
    a0, a1, a2 = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0).tolist()
    return _h_of(a0, a1, a2, h_max)


def h_to_action(h_n: float, h_t: float, corner_hz: float,
                h_max: tuple[float, float] = (H_N_MAX, H_T_MAX)) -> np.ndarray:
    """Inverse of :func:`action_to_h` (corner in Hz), clipped to the action box."""
    lo, hi = math.log10(CORNER_RANGE_HZ[0]), math.log10(CORNER_RANGE_HZ[1])
    a = [2 * h_n / h_max[0] - 1, 2 * h_t / h_max[1] - 1,
         2 * (math.log10(min(max(corner_hz, CORNER_RANGE_HZ[0]), CORNER_RANGE_HZ[1])) - lo) / (hi - lo) - 1]
    return np.clip(np.array(a, dtype=np.float32), -1, 1)


class _RccEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, render_mode: str | None = None, frame_skip: int = 2, stability: str = "project",
                 params: RccParams | None = None, width: int = 480, height: int = 360):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if isinstance(frame_skip, (bool, np.bool_)) or not (isinstance(frame_skip, (int, np.integer))
                                                           and 1 <= frame_skip <= MAX_FRAME_SKIP):
            raise ValueError(f"frame_skip must be an int in [1, {MAX_FRAME_SKIP}], got {frame_skip!r}")
        if stability not in ("project", "report"):
            raise ValueError(f"stability must be 'project' or 'report', got {stability!r}")
        if params is not None and not isinstance(params, RccParams):
            raise ValueError(f"params must be an RccParams, got {type(params).__name__}")
        for name, v in (("width", width), ("height", height)):
            if isinstance(v, (bool, np.bool_)) or not (isinstance(v, (int, np.integer)) and 16 <= v <= 4096):
                raise ValueError(f"{name} must be an int in [16, 4096], got {v!r}")
        self.render_mode = render_mode
        self.frame_skip = int(frame_skip)
        self.stability = stability
        self.params = params if params is not None else ENV_PARAMS  # see ENV_PARAMS in params.py
        self.width, self.height = int(width), int(height)
        self.dt = self.frame_skip * self.params.control_period
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / self.dt)))
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.gains = C.design_gains(self.params)
        self._renderer = None
        self._ep_bound_key = None
        self._s_n = 1.0 / float(self.gains.stiffness[1])  # S_n(0) [m/N]
        self._j22 = float(self.gains.jacobian[1])
        self.sim: C.RccSim | None = None

    # -- H schedule ----------------------------------------------------------------------------
    def _apply_action(self, action) -> None:
        a0, a1, a2 = check_action(action, (3,), labels=ACTION_NAMES).tolist()
        h_n, h_t, corner = _h_of(a0, a1, a2, self.h_max)
        self.h_n, self.h_t, self.corner = h_n, h_t, corner
        self._a2 = a2

    @property
    def h_max(self) -> tuple[float, float]:
        """(H_n, H_t) [m/N] at a0 = a1 = +1: the projected bound or (H_N_MAX, H_T_MAX) (module docstring)."""
        return self._bound if self.stability == "project" else (H_N_MAX, H_T_MAX)

    def h_to_action(self, h_n: float, h_t: float, corner_hz: float) -> np.ndarray:
        """The action applying H = (h_n, h_t) [m/N] and normal corner [Hz] in this env (clipped)."""
        return h_to_action(h_n, h_t, corner_hz, self.h_max)

    def action_to_h(self, action) -> tuple[float, float, float]:
        """(H_n, H_t [m/N], corner [rad/s]) this env applies for ``action``."""
        return action_to_h(action, self.h_max)

    def _wall_damping(self, E: float, axis: int) -> float:
        return 0.0

    def _actual_bound(self, actual_stiffness: tuple[float, float]) -> tuple[float, float]:
        """Stability bounds (H_n, H_t) [m/N] for an environment of stiffness (E_t, E_n) [N/m]."""
        E_t, E_n = (float(v) for v in actual_stiffness)
        return (_bound(self.params, 1, E_n, self._wall_damping(E_n, 1)),
                _bound(self.params, 0, E_t, self._wall_damping(E_t, 0)))

    def _stability_info(self, actual_stiffness: tuple[float, float]) -> dict:
        if self._ep_bound_key != actual_stiffness:
            self._ep_bound_key = actual_stiffness
            self._ep_bound = self._actual_bound(actual_stiffness)
        bn, bt = self._ep_bound
        return {"stability_bound": self._bound, "stability_violation": self.h_n > bn or self.h_t > bt}

    # -- rendering -----------------------------------------------------------------------------
    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            import mujoco
            if os.environ.get("MUJOCO_GL") is None and not os.environ.get("DISPLAY"):
                raise RuntimeError("rendering needs an OpenGL context and no display is set: set "
                                   "MUJOCO_GL=egl (headless EGL) or MUJOCO_GL=osmesa (software)")
            try:
                self._renderer = mujoco.Renderer(self.sim.model, self.height, self.width)
            except Exception as exc:  # no GL context
                raise RuntimeError(
                    "rendering needs an OpenGL context: set MUJOCO_GL=egl (GPU/headless EGL) or "
                    f"MUJOCO_GL=osmesa (software); MUJOCO_GL is {os.environ.get('MUJOCO_GL')!r}. "
                    f"Cause: {exc}") from exc
        self._renderer.update_scene(self.sim.data, camera="top")
        self._decorate_scene(self._renderer.scene)
        return self._renderer.render()

    def _decorate_scene(self, scene) -> None:
        pass

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state

    def _check_diverged(self, obs: np.ndarray) -> bool:
        return bool(self.sim.diverged or not np.all(np.isfinite(obs)))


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
        self.wall = C.SpringWall(self.STIFFNESS_RANGE[0], self.WALL_RANGE[0], axis=1, side=1)
        self.sim = C.RccSim(self.params, self.wall)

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
        self.step_count = 0
        self.h_n = self.h_t = 0.0
        self.corner = 2 * math.pi * CORNER_RANGE_HZ[1]
        self._a2 = 1.0
        self._f_prev = 0.0
        self._contact = False
        self._separations = 0
        self._forces = []
        self._diverged = False
        obs = self._obs()
        return obs, {"diverged": False}

    def _command(self, t: float) -> float:
        return min(self.APPROACH_SPEED * t, self.COMMAND_MAX)

    def _obs(self) -> np.ndarray:
        sim = self.sim
        xt, xn = sim.endpoint()
        vn = sim._qvel.item(2) * self._j22
        ft, fn = sim.force_reading
        F = self.target_force
        return _finite_clip([xn / 1e-3, vn / 0.05, fn / 2.0, F / 2.0, (fn - F) / F,
                             self._command(sim.time) / self.COMMAND_MAX, self.h_n / H_N_MAX, self.h_t / H_T_MAX,
                             self._a2, self.step_count / self.n_steps, xt / 1e-3, ft / 2.0])

    def step(self, action):
        self._apply_action(action)
        sim = self.sim
        T = self.params.control_period
        for _ in range(self.frame_skip):
            sim.tick(0.0, self._command(sim.time + T), self.h_t, self.h_n, self.corner)
            if sim.diverged:
                break
        self.step_count += 1
        fn = sim.force_reading[1]
        F = self.target_force
        N = self.n_steps
        diverged = sim.diverged or not math.isfinite(fn)
        r_sep = 0.0
        if diverged:
            r_force = r_chat = 0.0
            r_div = -10.0
            obs = np.zeros(12, dtype=np.float32)
        else:
            r_force = -min(abs(fn - F) / F, 2.0) / N
            r_chat = -0.5 * min(abs(fn - self._f_prev) / F, 2.0) / N
            r_div = 0.0
            # contact from the wall's force law (the sensor reading is filtered and includes inertia)
            f_wall = -sim.env_force[1]
            if fn > 0.5 * F and f_wall > 0.0:
                self._contact = True
            elif self._contact and f_wall <= 0.0:
                self._separations += 1
                self._contact = False
                r_sep = -0.2
            self._forces.append(fn)
            self._f_prev = fn
            obs = self._obs()
        terminated = diverged
        truncated = (not terminated) and self.step_count >= N
        r_succ = 0.0
        metrics = self._metrics(diverged) if terminated or truncated else None
        if truncated and not metrics["success"]:
            r_succ = -self.SUCCESS_WEIGHT  # the episode ran its full length without meeting ``success``
        info = {"reward_force": r_force, "reward_chatter": r_chat, "reward_separation": r_sep,
                "reward_success": r_succ, "reward_diverged": r_div, "diverged": diverged, "contact_force": fn,
                "h_n": self.h_n, "h_t": self.h_t, **self._stability_info((0.0, self.wall.stiffness))}
        if metrics is not None:
            info["metrics"] = metrics
        return obs, r_force + r_chat + r_sep + r_succ + r_div, terminated, truncated, info

    #: relative force errors are clipped to this in the metrics (as in the reward); a diverged episode scores it
    FORCE_ERROR_CAP = 2.0
    #: success: settled (within 5 %) by this fraction of the episode, no separation, not diverged
    SUCCESS_SETTLE_FRACTION = 0.8
    #: reward paid once at the end of an episode that missed ``success`` (the composite score's 1 - success)
    SUCCESS_WEIGHT = 1.0

    def _metrics(self, diverged: bool) -> dict:
        F = self.target_force
        f = np.asarray(self._forces, dtype=float)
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
        _add_box(scene, pos=(self.sim._nominal[0], self.sim._nominal[1] + self.wall.position + 0.01 + TOOL_RADIUS, 0.0),
                 size=(0.02, 0.01, 0.004), rgba=(0.35, 0.45, 0.6, 1.0))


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
    over the first 0.5 mm of the edge and out over the last 0.5 mm, from the wheel front's position),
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
    |s| <= tol), success (see below), stalls, peak_normal_force [N], rms_normal_force [N],
    min_spindle_speed (fraction of free speed), time [s], completed, diverged,
    oscillation_transmission (amplitude of the surface error at the robot oscillation over its
    amplitude A_r, floored at 0.02 mm: 1 = copied, 0 = compensated), closure_violation [m] (the 5-bar's
    ``connect`` equality residual at the end).

    ``success``: the pass completed without divergence or stall and at least 95 % of the edge lies
    within the tolerance (|s| <= 0.07 mm; ``SUCCESS_FRACTION``). Measured (``eval.deburr_h_search``,
    96 held-out parts, seeds 2000-2095): the paper's fixed H 83 %, the best constant H of a grid on 32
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
      meaning or scale). Agents trained on the earlier process need retraining.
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
        self._inv_f_nom = 1.0 / self.nominal_force
        self.command_depth = self.dp.normal_preload
        self.process = DeburrProcess(self.dp, random_part(np.random.default_rng(0), self.dp),
                                     dt=self.params.physics_timestep)
        self.sim = C.RccSim(self.params, self.process)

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
        self.step_count = 0
        self.h_n = self.h_t = 0.0
        self.corner = 2 * math.pi * CORNER_RANGE_HZ[1]
        self._a2 = 1.0
        self._final_index = 0
        self._stalls_seen = 0
        self._fn = []
        self._w_min = 1.0
        self._n_x = len(self.process.x)
        self._inv_tol = 1.0 / self.dp.tolerance
        return self._obs(), {"diverged": False}

    def _obs(self) -> np.ndarray:
        sim, pr = self.sim, self.process
        xt, xn = sim.endpoint()
        J = sim.gains.jacobian
        vt, vn = float(sim.data.qvel[0]) * J[0], float(sim.data.qvel[2]) * J[1]
        ft, fn = sim.force_reading
        progress = (pr.base[0] + self.dp.lead_in) / (self.dp.pass_length + 2 * self.dp.lead_in)
        f = self._inv_f_nom
        return _finite_clip([xt / 1e-3, xn / 1e-3, vt / 0.02, vn / 0.02, 2.0 * ft * f, fn * f, progress,
                             pr.spindle_speed_ratio, self.h_n / H_N_MAX, self.h_t / H_T_MAX,
                             self._a2, sim.force_filtered_n * f])

    PROGRAM_RAMP = 0.5e-3  # [m] of the wheel front's travel on the part over which r_n ramps in
    EXIT_RAMP = 0.5e-3     # [m] before the part's end over which r_n ramps out

    def _program(self) -> float:
        """The robot program's scale of the normal command (0..1), from the wheel front's position
        (base plus the measured deflection Xt): 0 before the part, so the tool meets the part's end
        face at the line instead of preloaded 2 mm into it; ramps to 1 over the first 0.5 mm of the
        edge; 0 again once the front has passed the part's end (no roll-over of the exit corner)."""
        x = self.process.tool[0]
        L = self.dp.pass_length
        if x >= L:
            return 0.0
        rho_out = min((L - x) / self.EXIT_RAMP, 1.0) if self.EXIT_RAMP > 0 else 1.0
        return min(max(x / self.PROGRAM_RAMP, 0.0), 1.0, rho_out)

    def _state_finite(self) -> bool:
        """Every physics quantity the step reads is finite (else the step is flagged as divergence)."""
        sim, pr = self.sim, self.process
        ft, fn = sim.force_reading
        return (not pr.faulted and math.isfinite(ft) and math.isfinite(fn) and math.isfinite(sim.force_filtered_n)
                and math.isfinite(pr.omega) and bool(np.all(np.isfinite(sim.data.qpos)))
                and bool(np.all(np.isfinite(sim.data.qvel))))

    def step(self, action):
        self._apply_action(action)
        sim, pr = self.sim, self.process
        r_n = self._program() * self.command_depth  # the robot program's preload (Section III)
        for _ in range(self.frame_skip):
            sim.tick(0.0, r_n, self.h_t, self.h_n, self.corner)
            if sim.diverged or pr.faulted:
                break
        self.step_count += 1
        fn = sim.force_reading[1]
        diverged = sim.diverged or not self._state_finite()
        dp = self.dp
        # cells behind the wheel's rear edge (at its furthest) are final
        new_final = int(math.floor((pr.tool_x_max - dp.wheel_radius - self.FINAL_MARGIN) / dp.cell)) + 1
        new_final = min(max(new_final, 0), self._n_x)
        surf = 0.0
        if new_final > self._final_index and not diverged:
            err = np.abs(pr.s[self._final_index:new_final]) * self._inv_tol
            surf = -float(np.sum(np.minimum(err, 5.0))) / self._n_x
            self._final_index = new_final
        new_stalls = pr.stalls - self._stalls_seen
        self._stalls_seen = pr.stalls
        lim = dp.normal_force_limit
        r_stall = -1.0 * new_stalls
        if diverged:
            r_force, r_div = 0.0, -10.0
        else:
            r_force = -min(max(fn - lim, 0.0) / lim, 5.0) / self.n_steps if fn > lim else 0.0
            r_div = 0.0
            self._fn.append(fn)
            self._w_min = min(self._w_min, pr.spindle_speed_ratio)
        completed = (not diverged) and pr.tool_x_max >= dp.pass_length + dp.lead_in
        terminated = diverged or completed
        truncated = (not terminated) and self.step_count >= self.max_steps
        obs = np.zeros(12, dtype=np.float32) if diverged else self._obs()
        if completed and self._final_index < self._n_x:
            # the wheel has left the part: every remaining cell is final
            surf -= float(np.sum(np.minimum(np.abs(pr.s[self._final_index:]) * self._inv_tol, 5.0))) / self._n_x
            self._final_index = self._n_x
        info = {"reward_surface": surf, "reward_stall": r_stall, "reward_force": r_force, "reward_diverged": r_div,
                "diverged": diverged, "stalled": pr.stalled, "h_n": self.h_n, "h_t": self.h_t,
                **self._stability_info((1.0e3, dp.contact_stiffness))}
        if terminated or truncated:
            info["metrics"] = self._metrics(completed, diverged)
        return obs, surf + r_stall + r_force + r_div, terminated, truncated, info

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
        fn = np.asarray(self._fn, dtype=float) if self._fn else np.zeros(1)
        within = float(np.mean(err <= tol))
        e_max = float(err.max())
        e_rms = e_max * float(np.sqrt(np.mean((err / e_max) ** 2))) if e_max > 0 else 0.0  # no overflow
        return {"surface_error_max": e_max * 1e3, "surface_error_rms": e_rms * 1e3,
                "within_tolerance": within,
                "success": bool(completed and not diverged and pr.stalls == 0 and within >= self.SUCCESS_FRACTION),
                "stalls": int(pr.stalls), "peak_normal_force": float(fn.max()),
                "rms_normal_force": _rms(fn), "min_spindle_speed": float(self._w_min),
                "time": float(self.sim.time), "completed": bool(completed), "diverged": bool(diverged),
                "oscillation_transmission": self._oscillation_transmission() if not diverged else 0.0,
                "closure_violation": self.sim.closure_violation() if not diverged else 0.0}

    def _decorate_scene(self, scene) -> None:
        # the material profile near the tool, drawn in the world frame of the linkage
        pr, nom = self.process, self.sim._nominal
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


@functools.lru_cache(maxsize=4096)
def _bound(params: RccParams, axis: int, stiffness: float, damping: float) -> float:
    return C.bound_sampled(C.design_gains(params), axis, stiffness, damping=damping)


@functools.lru_cache(maxsize=16)
def _contact_bound_table(params: RccParams, stiffness_range: tuple[float, float], damping_ratio: float):
    """Normal stability bound of a damped spring wall on a log grid of its stiffness (RccContact)."""
    gains = C.design_gains(params)
    grid = np.geomspace(stiffness_range[0], stiffness_range[1], 49)
    bounds = [C.bound_sampled(gains, 1, E, damping=2 * damping_ratio * math.sqrt(E * gains.mass[1])) for E in grid]
    return grid, np.array(bounds)


def _rms(v: np.ndarray) -> float:
    """Root mean square without overflow for huge finite entries."""
    m = float(np.max(np.abs(v)))
    return m * float(np.sqrt(np.mean((v / m) ** 2))) if m > 0 else 0.0


def _finite_clip(values: list) -> np.ndarray:
    """float32 observation clipped to the box [-10, 10]; non-finite entries (never expected) -> 0."""
    return np.array([(v if v < 10.0 else 10.0) if v > -10.0 else -10.0 if v == v else 0.0 for v in values],
                    dtype=np.float32)


def _add_box(scene, pos, size, rgba) -> None:
    import mujoco
    if scene.ngeom >= scene.maxgeom:
        return
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_BOX, np.asarray(size, float), np.asarray(pos, float),
                        np.eye(3).ravel(), np.asarray(rgba, np.float32))
    scene.ngeom += 1
