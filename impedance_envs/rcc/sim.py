"""The simulator of the active RCC: the MuJoCo 5-bar linkage (:mod:`~impedance_envs.rcc.model`) run by the
digital impedance controller of Fig. 11 (Kazerooni 1988), and the environments the tool meets.

* :class:`Environment` -- the force law of the world on the tool (E of Fig. 11), :class:`SpringWall` the
  flat stiff surface of Figs. 8 and 16-17; the deburring process (:mod:`~impedance_envs.rcc.deburr`) is
  another.
* :func:`_controller_kernel` -- the controller arithmetic of one period (force reading, H path, servo
  torques, saturation), the only implementation.
* :class:`RccSim` -- one control period per :meth:`RccSim.tick`: the controller, then the physics steps
  with the environment force re-evaluated at each.

Conventions (endpoint coordinates, force sign, the inner loop G, the compensator): the module docstring
of :mod:`~impedance_envs.rcc.control`, which also designs the gains (:func:`~impedance_envs.rcc.control.design_gains`).
"""

from __future__ import annotations

import math

import mujoco
import numba
import numpy as np

from impedance_envs.rcc import model as rcc_model
from impedance_envs.rcc.control import design_gains
from impedance_envs.rcc.params import DEFAULT_PARAMS, RccParams

# ---------------------------------------------------------------------------------------------
# Environments seen by the tool
# ---------------------------------------------------------------------------------------------

class Environment:
    """Force law of the world on the tool. ``force(x, v, t)`` gets the endpoint position and velocity
    (Xt, Xn) [m, m/s] relative to the nominal endpoint and the time [s]; returns the force ON THE TOOL
    (world x, y) [N]. Called once per physics step, so it may integrate its own state."""

    def reset(self) -> None:
        pass

    def force(self, x: float, y: float, vx: float, vy: float, t: float) -> tuple[float, float]:
        return 0.0, 0.0


class SpringWall(Environment):
    """A stiff flat surface, the E of Fig. 11: a unilateral spring of stiffness E [N/m] (and optional
    damping [N s/m]) whose face is at ``position`` along ``axis`` (0 = Xt, 1 = Xn), the tool pressing
    towards +axis when ``side`` = +1. Figs. 8, 16-17: the edge of a part."""

    def __init__(self, stiffness: float, position: float, axis: int = 1, side: int = 1,
                 damping: float = 0.0):
        if not (math.isfinite(stiffness) and stiffness > 0):
            raise ValueError(f"stiffness must be finite and positive, got {stiffness!r}")
        if axis not in (0, 1) or side not in (-1, 1):
            raise ValueError(f"axis must be 0 or 1 and side +-1, got axis={axis!r}, side={side!r}")
        self.stiffness, self.position, self.axis, self.side, self.damping = stiffness, position, axis, side, damping

    def force(self, x, y, vx, vy, t):
        s = self.side
        pen = s * ((y if self.axis else x) - self.position)
        if pen <= 0.0:
            return 0.0, 0.0
        f = self.stiffness * pen + self.damping * s * (vy if self.axis else vx)
        f = -s * max(f, 0.0)
        return (0.0, f) if self.axis else (f, 0.0)


# ---------------------------------------------------------------------------------------------
# The simulator: MuJoCo linkage + digital controller of Fig. 11
# ---------------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _sensor_world(sens, xmat, f_step):  # pragma: no cover
    """Force sensor reading in the world frame (Xt, Xn), quantized to ``f_step`` (0: not quantized).
    MuJoCo's force sensor gives the force link 2 exerts on the tool in the site frame; quasi-
    statically that is the force the tool exerts on the environment (F of Fig. 11)."""
    f_t = xmat[0] * sens[0] + xmat[1] * sens[1] + xmat[2] * sens[2]
    f_n = xmat[3] * sens[0] + xmat[4] * sens[1] + xmat[5] * sens[2]
    if f_step > 0.0:
        f_t = round(f_t / f_step) * f_step
        f_n = round(f_n / f_step) * f_step
    return f_t, f_n


@numba.njit(cache=True)
def _controller_kernel(qpos, qvel, sens, xmat, st, pr, ctrl, r_t, r_n, h_t, h_n, a_corner):  # pragma: no cover
    """The digital controller of Fig. 11 for one period (the only implementation; RccSim.tick).

    Samples the force sensor (MuJoCo's force sensor of the last step, site frame -> world, quantized
    to ``pr[0]``, first-order low-pass ``pr[1]``), the normal H-path low-pass (``a_corner``), the
    resolvers (quantized to ``pr[2]``) and tachometers; forms e = r - H F, maps it to the motors by the
    diagonal nominal J0 (``pr[3:5]``), and writes the saturated PD torques
    tau_i = kp_i (e_qi - q_i) + kd_i (dr_qi/dt - dq_i) into ``ctrl``. Returns True when saturated.

    pr = [f_step, a_force, q_step, J11, J22, 1/T, kp1, kp2, kd1, kd2, torque_limit]
    st = [F_t reading, F_n reading, F_n after the H low-pass, r_q1 previous, r_q2 previous, started]
    """
    f_t, f_n = _sensor_world(sens, xmat, pr[0])
    st[0] += pr[1] * (f_t - st[0])
    st[1] += pr[1] * (f_n - st[1])
    st[2] += a_corner * (st[1] - st[2])
    q1, q4 = qpos[0], qpos[2]
    if pr[2] > 0.0:
        q1 = round(q1 / pr[2]) * pr[2]
        q4 = round(q4 / pr[2]) * pr[2]
    eq1 = (r_t - h_t * st[0]) / pr[3]          # Fig. 11: e = r - H F, through J0^-1
    eq4 = (r_n - h_n * st[2]) / pr[4]
    rq1, rq4 = r_t / pr[3], r_n / pr[4]
    if st[5] == 0.0:
        st[3], st[4], st[5] = rq1, rq4, 1.0
    de1 = (rq1 - st[3]) * pr[5]
    de4 = (rq4 - st[4]) * pr[5]
    st[3], st[4] = rq1, rq4
    t1 = pr[6] * (eq1 - q1) + pr[8] * (de1 - qvel[0])
    t2 = pr[7] * (eq4 - q4) + pr[9] * (de4 - qvel[2])
    lim = pr[10]
    ctrl[0] = min(max(t1, -lim), lim)
    ctrl[1] = min(max(t2, -lim), lim)
    return abs(t1) > lim or abs(t2) > lim


class RccSim:
    """The linkage in MuJoCo with the digital impedance controller of Fig. 11.

    One :meth:`tick` is one control period: sample the resolvers (quantized), tachometers and force
    sensor (quantized), form ``e = r - H F``, command the PD torques (saturated, zero-order hold),
    then advance ``physics_substeps`` MuJoCo steps, the environment force re-evaluated each step.

    Divergence is flagged (:attr:`diverged`), never returned as NaN: a motor beyond :attr:`MOTOR_LIMIT`, a
    non-finite joint rate, a state MuJoCo had to reset, or an environment force that is not finite or
    exceeds :attr:`FORCE_LIMIT` (that force is not applied: the step runs with zero environment force).
    """

    MOTOR_LIMIT = math.radians(25.0)  # beyond this the linkage is far outside Fig. 8: flag divergence
    #: [N] an environment force beyond this (or non-finite) is divergence: the device presses at most tens of
    #: newtons (torque limit over J0), the stiffest environments here give ~1e2 N; 1e6 N is no physical contact
    FORCE_LIMIT = 1.0e6

    def __init__(self, params: RccParams = DEFAULT_PARAMS, environment: Environment | None = None,
                 quantize: bool = True, motor_limit: float | None = None):
        """``motor_limit`` [rad]: joint deflection flagged as divergence (default MOTOR_LIMIT); the
        Figs. 16-17 runs deflect the linkage 0.5 in and raise it."""
        self.params = params
        if motor_limit is not None:
            if not (math.isfinite(motor_limit) and 0 < motor_limit < math.pi / 2):
                raise ValueError(f"motor_limit must be in (0, pi/2) rad, got {motor_limit!r}")
            self.MOTOR_LIMIT = motor_limit
        self.gains = design_gains(params)
        self.model = rcc_model.build_model(params)
        self.data = mujoco.MjData(self.model)
        self.environment = environment if environment is not None else Environment()
        self.quantize = quantize
        m = self.model
        self._tool = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "tool")
        self._site_e = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "endpoint")
        self._site_f = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "force_sensor")
        self._nominal = np.array(rcc_model.endpoint_position(math.pi / 2, math.pi, params))
        self._vel6 = np.zeros(6)
        self._tlim = params.torque_limit
        self._kp, self._kd = self.gains.kp, self.gains.kd
        self._jac = self.gains.jacobian
        self._a_force = 1.0 - math.exp(-2 * math.pi * params.force_filter_bandwidth * params.control_period)
        self._inv_period = 1.0 / params.control_period
        self._dt_phys = params.physics_timestep
        self._inv_dt_phys = 1.0 / params.physics_timestep
        self._n_sub = params.physics_substeps
        self._nominal_xy = (float(self._nominal[0]), float(self._nominal[1]))
        # controller constants and state for _controller_kernel (layouts documented there)
        self._pr = np.array([params.force_resolution if quantize else 0.0, self._a_force,
                             params.resolver_step if quantize else 0.0, self._jac[0], self._jac[1],
                             self._inv_period, self._kp[0], self._kp[1], self._kd[0], self._kd[1],
                             self._tlim], dtype=np.float64)
        self._st = np.zeros(6)
        self._bind_views()
        self.reset()

    def _bind_views(self) -> None:
        d = self.data
        self._qpos, self._qvel, self._ctrl, self._sens = d.qpos, d.qvel, d.ctrl, d.sensordata
        self._xmat_f = d.site_xmat[self._site_f]
        self._xpos_e = d.site_xpos[self._site_e]
        self._xfrc = d.xfrc_applied[self._tool]
        self._warn = tuple(d.warning[int(k)] for k in (mujoco.mjtWarning.mjWARN_BADQPOS,
                                                         mujoco.mjtWarning.mjWARN_BADQVEL,
                                                         mujoco.mjtWarning.mjWARN_BADQACC))

    _VIEWS = ("_qpos", "_qvel", "_ctrl", "_sens", "_xmat_f", "_xpos_e", "_xfrc", "_warn")

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._bind_views()

    # -- state -------------------------------------------------------------------------------
    def reset(self, dtheta=(0.0, 0.0)) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = rcc_model.qpos_from_motors(dtheta[0], dtheta[1], self.params)
        mujoco.mj_forward(self.model, self.data)
        self.environment.reset()
        self._p_prev = self.endpoint()
        self.time = 0.0
        self._st[:] = 0.0
        self._corner_cached = None
        self._a_corner = 1.0
        self.env_force = (0.0, 0.0)
        self.saturated = False
        self.diverged = False

    def endpoint(self) -> tuple[float, float]:
        """(Xt, Xn) [m] relative to the nominal endpoint."""
        p = self.data.site_xpos[self._site_e]
        return float(p[0] - self._nominal[0]), float(p[1] - self._nominal[1])

    @property
    def nominal(self) -> tuple[float, float]:
        """World (x, y) [m] of the nominal endpoint (Fig. 8), the origin of the endpoint coordinates."""
        return self._nominal_xy

    def tachometer_velocity(self) -> tuple[float, float]:
        """(dXt/dt, dXn/dt) [m/s] as the controller sees it: the motor rates (tachometers) through the
        nominal Jacobian J0, J11 dq1 and J22 dq4 (Section IV: J0 is diagonal)."""
        v = self._qvel
        return float(v[0]) * self._jac[0], float(v[2]) * self._jac[1]

    def state_finite(self) -> bool:
        """Whether every joint position and velocity is finite."""
        return bool(np.all(np.isfinite(self._qpos))) and bool(np.all(np.isfinite(self._qvel)))

    def endpoint_velocity(self) -> tuple[float, float]:
        """(dXt/dt, dXn/dt) [m/s] of the endpoint site (MuJoCo's site velocity, world frame)."""
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self._site_e, self._vel6, 0)
        return float(self._vel6[3]), float(self._vel6[4])

    def measured_force(self) -> tuple[float, float]:
        """(Ft, Fn) [N] from the force sensor now: force of the tool on the environment, world frame,
        quantized to the sensor resolution (Section VI: 2.2e-3 lbf) unless ``quantize`` is off."""
        f_t, f_n = _sensor_world(self._sens, self._xmat_f, self._pr[0])
        return float(f_t), float(f_n)

    # -- control period ----------------------------------------------------------------------
    def tick(self, r_t: float, r_n: float, h_t: float, h_n: float, normal_corner: float | None = None) -> None:
        """One control period with command r = (r_t, r_n) [m] and compensator H = diag(h_t, h_n)
        [m/N]; ``normal_corner`` [rad/s] low-passes the normal H path (None: constant H). The
        controller arithmetic is :func:`_controller_kernel`; then the physics steps."""
        if normal_corner is None:
            a_c = 1.0
        else:
            if normal_corner != self._corner_cached:
                self._corner_cached = normal_corner
                self._a_corner = 1.0 - math.exp(-normal_corner * self.params.control_period)
            a_c = self._a_corner
        self.saturated = _controller_kernel(self._qpos, self._qvel, self._sens, self._xmat_f, self._st,
                                            self._pr, self._ctrl, r_t, r_n, h_t, h_n, a_c)
        self.step_physics()

    @property
    def force_reading(self) -> tuple[float, float]:
        """The low-passed force reading (Ft, Fn) [N] the controller used in the last period."""
        return float(self._st[0]), float(self._st[1])

    @property
    def force_filtered_n(self) -> float:
        """The normal force after the H-path low-pass (the F of e_n = r_n - h_n F) [N]."""
        return float(self._st[2])

    @property
    def torque(self) -> tuple[float, float]:
        """Motor torques of the last period [N m] (after saturation)."""
        return float(self._ctrl[0]), float(self._ctrl[1])

    def step_physics(self) -> None:
        """``physics_substeps`` MuJoCo steps; the environment force is evaluated at each step's
        state (endpoint velocity from the change of the endpoint over the last step, which for
        semi-implicit Euler is J0 v at the current velocity up to O(dt))."""
        m, d, force = self.model, self.data, self.environment.force
        dt, inv_dt = self._dt_phys, self._inv_dt_phys
        xfrc, pe = self._xfrc, self._xpos_e
        nx, ny = self._nominal_xy
        x0, y0 = self._p_prev
        f_lim = self.FORCE_LIMIT
        fx = fy = 0.0
        for _ in range(self._n_sub):
            mujoco.mj_step1(m, d)
            px, py, _ = pe.tolist()
            x, y = px - nx, py - ny
            fx, fy = force(x, y, (x - x0) * inv_dt, (y - y0) * inv_dt, self.time)
            if not (abs(fx) < f_lim and abs(fy) < f_lim):  # also catches NaN
                self.diverged = True
                fx = fy = 0.0
            x0, y0 = x, y
            xfrc[0] = fx
            xfrc[1] = fy
            mujoco.mj_step2(m, d)
            self.time += dt
        self._p_prev = (x0, y0)
        self.env_force = (fx, fy)
        q1, _, q4, _ = self._qpos.tolist()
        v1, _, v4, _ = self._qvel.tolist()
        lim = self.MOTOR_LIMIT
        # MuJoCo resets the data (time -> 0) when it meets a non-finite state: that is divergence too
        if not (abs(q1) < lim and abs(q4) < lim and math.isfinite(v1) and math.isfinite(v4)
                and abs(d.time - self.time) < 1e-6 and self._bad_state_warnings() == 0):
            self.diverged = True

    def _bad_state_warnings(self) -> int:
        a, b, c = self._warn
        return a.number + b.number + c.number

    def closure_violation(self) -> float:
        """Residual [m] of the 5-bar's ``connect`` equality now (:func:`.model.closure_violation`)."""
        return rcc_model.closure_violation(self.model, self.data)

