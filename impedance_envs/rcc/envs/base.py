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
import os

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from impedance_envs._validation import check_action
from impedance_envs.rcc import control as C
from impedance_envs.rcc.envs import kernel as K
from impedance_envs.rcc.params import ENV_PARAMS, RccParams
from impedance_envs.rcc.sim import RccSim

H_N_MAX = 8.0e-3   # [m/N] 1.4 in/lbf: well above the normal stability bound (~4.4e-3)
H_T_MAX = 2.0e-2   # [m/N] 3.5 in/lbf: covers the Fig. 17 controller (2.43 in/lbf)
CORNER_RANGE_HZ = (0.5, 200.0)
ACTION_NAMES = ("H_n", "H_t", "corner")
PROJECTION_MARGIN = 0.9
#: Most control periods per agent step: 1 s at the 1 ms period, longer than any episode (0.6 s, ~2.2 s) needs
MAX_FRAME_SKIP = 1000
_LOG_CORNER = (math.log10(CORNER_RANGE_HZ[0]), math.log10(CORNER_RANGE_HZ[1]))


def _action_vector(n: int, h_max: tuple[float, float], control_period: float, frame_skip: int = 1,
                   n_steps: int = 1) -> np.ndarray:
    """A zeroed env vector of the compiled step (:mod:`~impedance_envs.rcc.envs.kernel`, length ``n``) with the
    constants of the action maps and the frame set."""
    e = np.zeros(n)
    e[[K.E_HMAX_N, K.E_HMAX_T, K.E_LOG_LO, K.E_LOG_HI, K.E_TWO_PI, K.E_TEN, K.E_PERIOD, K.E_FRAME_SKIP, K.E_N_STEPS,
       K.E_H_N_MAX, K.E_H_T_MAX]] = (*h_max, *_LOG_CORNER, 2 * math.pi, 10.0, control_period, frame_skip, n_steps,
                                     H_N_MAX, H_T_MAX)
    return e


#: the dtypes of :func:`_action_floats`' fast path (native float32 and float64; any other takes the full check)
_F32, _F64 = np.dtype(np.float32), np.dtype(np.float64)
#: the observation arrays of the single envs (a fresh one per step: the caller may keep it)
OBS_DTYPE = _F32


def _action_floats(action) -> tuple[float, float, float] | list[float]:
    """The entries of an action checked by :func:`~impedance_envs._validation.check_action` (the policy of the env
    docstrings: ValueError for a bad one, clipped to the box), as three floats. A native float32 or float64 array
    of shape (3,) inside the box, the common case, is taken as is without numpy's per-call overhead (check_action
    would return it unchanged; its ``tolist`` gives the same floats)."""
    if type(action) is np.ndarray and action.shape == (3,):
        dtype = action.dtype
        if dtype is _F32 or dtype is _F64:  # the singletons: an equal dtype object that is not takes the check
            values = action.tolist()
            a0, a1, a2 = values
            if -1.0 <= a0 <= 1.0 and -1.0 <= a1 <= 1.0 and -1.0 <= a2 <= 1.0:  # False for NaN
                return values
    a0, a1, a2 = (float(v) for v in check_action(action, (3,), labels=ACTION_NAMES).tolist())
    return a0, a1, a2


def action_to_h(action: np.ndarray, h_max: tuple[float, float] = (H_N_MAX, H_T_MAX)) -> tuple[float, float, float]:
    """(H_n [m/N], H_t [m/N], corner [rad/s]) of an action in [-1, 1]^3 (module docstring; the maps are the
    compiled step's, :func:`impedance_envs.rcc.envs.kernel._act`)."""
    a0, a1, a2 = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0).tolist()
    e = _action_vector(K.N_COMMON, h_max, 1.0)
    K._act(e, a0, a1, a2)
    return float(e[K.E_H_N]), float(e[K.E_H_T]), float(e[K.E_CORNER])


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
        self.sim: RccSim | None = None

    def _new_vector(self, n: int, n_steps: int) -> np.ndarray:
        """The env vector of the compiled step (length ``n``), the shared constants set (call once h_max is known)."""
        return _action_vector(n, self.h_max, self.params.control_period, self.frame_skip, n_steps)

    def _reset_schedule(self) -> None:
        """Start of an episode (its environment set): step count 0, H = 0 and the normal corner at its top
        (a2 = +1), and the episode's bound for ``stability_violation`` (:meth:`_take_episode_bound`)."""
        e = self._e
        e[[K.E_STEP, K.E_H_N, K.E_H_T, K.E_CORNER, K.E_A2]] = (0, 0.0, 0.0, 2 * math.pi * CORNER_RANGE_HZ[1], 1.0)
        self._take_episode_bound()

    def _take_episode_bound(self) -> None:
        """``_step_bound``: :meth:`_episode_bound` of :meth:`_actual_stiffness`, which every step's
        ``stability_violation`` compares H with (:meth:`_violation`'s comparison; the batched env reads it per
        row), taken once the environment is set (construction and reset) instead of per step."""
        self._step_bound = self._episode_bound(self._actual_stiffness())

    # the applied schedule, kept in the env vector of the compiled step
    step_count = property(lambda self: int(self._e[K.E_STEP]), doc="Steps taken in this episode.")
    h_n = property(lambda self: float(self._e[K.E_H_N]), doc="The applied H_n [m/N].")
    h_t = property(lambda self: float(self._e[K.E_H_T]), doc="The applied H_t [m/N].")
    corner = property(lambda self: float(self._e[K.E_CORNER]), doc="The applied normal corner [rad/s].")
    _a2 = property(lambda self: float(self._e[K.E_A2]), doc="The last action's a2 (corner), +1 after a reset.")

    @staticmethod
    def _grown(hist: np.ndarray, n: int) -> np.ndarray:
        """The per-step history buffer with room for the next step's entry (``n`` entries used)."""
        return hist if n < len(hist) else np.concatenate([hist, np.zeros(len(hist))])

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

    def _actual_stiffness(self) -> tuple[float, float]:
        """(E_t, E_n) [N/m] of the episode's environment, whose bound ``info["stability_violation"]`` checks."""
        raise NotImplementedError

    def _episode_bound(self, actual_stiffness: tuple[float, float]) -> tuple[float, float]:
        """:meth:`_actual_bound` of ``actual_stiffness``, kept while it stays the same (an episode)."""
        if self._ep_bound_key != actual_stiffness:
            self._ep_bound_key = actual_stiffness
            self._ep_bound = self._actual_bound(actual_stiffness)
        return self._ep_bound

    def _violation(self, actual_stiffness: tuple[float, float], h_n: float, h_t: float) -> bool:
        """``info["stability_violation"]``: H = (h_n, h_t) exceeds the bound of the actual environment (the steps
        of the single and the batched env compare the same way with the episode's ``_step_bound``,
        :meth:`_take_episode_bound`)."""
        bn, bt = self._episode_bound(actual_stiffness)
        return h_n > bn or h_t > bt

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


@functools.lru_cache(maxsize=4096)
def _bound(params: RccParams, axis: int, stiffness: float, damping: float) -> float:
    return C.bound_sampled(C.design_gains(params), axis, stiffness, damping=damping)


def _rms(v: np.ndarray) -> float:
    """Root mean square without overflow for huge finite entries."""
    m = float(np.max(np.abs(v)))
    return m * float(np.sqrt(np.mean((v / m) ** 2))) if m > 0 else 0.0


def _add_box(scene, pos, size, rgba) -> None:
    import mujoco
    if scene.ngeom >= scene.maxgeom:
        return
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_BOX, np.asarray(size, float), np.asarray(pos, float),
                        np.eye(3).ravel(), np.asarray(rgba, np.float32))
    scene.ngeom += 1
