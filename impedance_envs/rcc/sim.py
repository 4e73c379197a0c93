"""The simulator of the active RCC: the MuJoCo 5-bar linkage (:mod:`~impedance_envs.rcc.model`) run by the
digital impedance controller of Fig. 11 (Kazerooni 1988) against an environment force.

* :func:`_controller_kernel` -- the controller arithmetic of one period (force reading, H path, servo
  torques, saturation), the only implementation.
* :class:`RccSim` -- one control period per :meth:`RccSim.tick` (or ``n`` of them per :meth:`RccSim.run`):
  the controller, then the physics steps with the environment force re-evaluated at each.
* The environments the tool meets, :class:`~impedance_envs.rcc.environment.Environment` and
  :class:`~impedance_envs.rcc.environment.SpringWall` (re-exported here), and the deburring process
  (:mod:`~impedance_envs.rcc.deburr`).

Two loops run the same periods. The compiled loop (:func:`_periods_kernel`, the default) calls MuJoCo's
C functions ``mj_step1`` / ``mj_step2`` from numba, so a whole agent step runs without Python; it
evaluates the compiled laws of :class:`SpringWall`, the deburring process and free space. The Python
loop (``RccSim(compiled=False)``, and always for any other :class:`Environment` subclass) makes the same
calls through the MuJoCo bindings; the two give the same trajectories bit for bit (tested).

Conventions (endpoint coordinates, force sign, the inner loop G, the compensator): the module docstring
of :mod:`~impedance_envs.rcc.control`, which also designs the gains
(:func:`~impedance_envs.rcc.control.design_gains`).
"""

from __future__ import annotations

import glob
import math
import os

import llvmlite.binding as llvm
import mujoco
import numba
import numpy as np
from numba import types
from numba.extending import intrinsic

from impedance_envs.rcc import deburr as rcc_deburr
from impedance_envs.rcc import model as rcc_model
from impedance_envs.rcc.control import design_gains
from impedance_envs.rcc.environment import Environment, SpringWall, _wall_force
from impedance_envs.rcc.params import DEFAULT_PARAMS, RccParams

__all__ = ["Environment", "RccSim", "SpringWall", "native_stepping_available", "ramp_command", "run_batch"]


def _load_mujoco_library() -> bool:
    """Open the MuJoCo shared library of the ``mujoco`` package with global symbols, so the compiled loop
    can call ``mj_step1`` / ``mj_step2`` / ``mj_getState`` (the library the bindings already loaded: the
    same instance). False when it is not found (the Python loop then runs)."""
    here = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco*.dll"):
        for path in sorted(glob.glob(os.path.join(here, pattern))):
            try:
                llvm.load_library_permanently(path)
                return True
            except RuntimeError:
                continue
    return False


_NATIVE = _load_mujoco_library()


def native_stepping_available() -> bool:
    """Whether the compiled loop can call MuJoCo (the shared library was found)."""
    return _NATIVE


# MuJoCo's C API (mujoco.h): void mj_step1(const mjModel*, mjData*), mj_step2 likewise, and
# void mj_getState(const mjModel*, const mjData*, mjtNum* state, int sig); pointers passed as addresses
_mj_step1 = types.ExternalFunction("mj_step1", types.void(types.intp, types.intp))
_mj_step2 = types.ExternalFunction("mj_step2", types.void(types.intp, types.intp))
_mj_getState = types.ExternalFunction("mj_getState", types.void(types.intp, types.intp, types.intp, types.intc))

# environment laws the compiled loop evaluates
ENV_PYTHON, ENV_FREE, ENV_WALL, ENV_DEBURR = -1, 0, 1, 2
_NO_ARRAY = np.zeros(1)

# The simulator's numbers the compiled loop reads and writes, packed in one float64 vector (RccSim._f):
# the controller constants and state of _controller_kernel (layouts there), the physics constants (P_*)
# and the simulator state (S_*), at these offsets
N_PR, N_ST = 11, 6
(P_NX, P_NY, P_DT, P_INV_DT, P_NSUB, P_MOTOR_LIMIT, P_FORCE_LIMIT, P_PERIOD, P_WARN0, P_WARN1, P_WARN2, P_STATE_TIME,
 N_PHYS) = range(13)
# S_FN_MAX, S_FN_SQ, S_FN_N: the largest normal force reading of the periods since reset, the sum of their
# squares and their number (:func:`_record_reading`): metrics over every 1 ms control period, whatever the
# env's frame_skip
S_TIME, S_X_PREV, S_Y_PREV, S_FX, S_FY, S_SATURATED, S_DIVERGED, S_FN_MAX, S_FN_SQ, S_FN_N, N_SIM = range(11)
O_PR, O_ST = 0, N_PR
O_PP = O_ST + N_ST
O_SS = O_PP + N_PHYS
N_F = O_SS + N_SIM
# ... and one row of addresses (RccSim._ptr) from which the compiled loop finds everything of one simulator:
# the MuJoCo structs, the mjData arrays it reads and writes (they live in mjData's buffer, allocated once with
# the mjData), the packed vector above, and the environment law's kind and packed arrays, with their lengths.
# The row holds the owners' arrays, which the simulator keeps alive (RccSim._keep).
(A_MODEL, A_DATA, A_QPOS, A_NQ, A_QVEL, A_NV, A_CTRL, A_NU, A_SENS, A_NSENS, A_XMAT_F, A_XPOS_E, A_XFRC, A_WARN,
 A_NWARN, A_TIME, A_F, A_KIND, A_ENV_P, A_N_ENV_P, A_ENV_S, A_N_ENV_S, A_PROF_S, A_PROF_FIN, A_N_PROF,
 N_PTR) = range(26)


def _pointer_codegen(ptr_type):
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(ptr_type))
    return codegen


@intrinsic
def _f64_ptr(typingctx, addr):
    """The memory address ``addr`` as a float64 pointer (for numba.carray)."""
    ptr_type = types.CPointer(types.float64)
    return ptr_type(types.intp), _pointer_codegen(ptr_type)


@intrinsic
def _i32_ptr(typingctx, addr):
    """The memory address ``addr`` as an int32 pointer (for numba.carray)."""
    ptr_type = types.CPointer(types.int32)
    return ptr_type(types.intp), _pointer_codegen(ptr_type)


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


def ramp_command(rate: float, t: float, r_max: float) -> float:
    """A command ramping at ``rate`` [m/s] from 0 at t = 0 to ``r_max`` [m], at time t [s] (plain Python for
    callers in Python; the compiled loop calls its compiled twin :func:`_ramp_command`)."""
    return min(rate * t, r_max)


_ramp_command = numba.njit(cache=True)(ramp_command)


@numba.njit(cache=True)
def _environment_force(kind, env_p, env_s, prof_s, prof_fin, x, y, vx, vy, t):  # pragma: no cover
    """The compiled environment laws: free space, :func:`~impedance_envs.rcc.environment._wall_force`,
    the deburring process (:func:`~impedance_envs.rcc.deburr._process_force`)."""
    if kind == ENV_WALL:
        return _wall_force(env_p, x, y, vx, vy)
    if kind == ENV_DEBURR:
        return rcc_deburr._process_force(env_p, env_s, prof_s, prof_fin, x, y, t)
    return 0.0, 0.0


@numba.njit(cache=True)
def _mjdata_views(ptr):  # pragma: no cover
    """The mjData arrays at the addresses of ``ptr`` (A_*): qpos, qvel, ctrl, sensordata, the force sensor's
    site_xmat, the endpoint's site_xpos, the tool's xfrc_applied, the warning counters (int32, stride 2)."""
    return (numba.carray(_f64_ptr(ptr[A_QPOS]), ptr[A_NQ]), numba.carray(_f64_ptr(ptr[A_QVEL]), ptr[A_NV]),
            numba.carray(_f64_ptr(ptr[A_CTRL]), ptr[A_NU]), numba.carray(_f64_ptr(ptr[A_SENS]), ptr[A_NSENS]),
            numba.carray(_f64_ptr(ptr[A_XMAT_F]), 9), numba.carray(_f64_ptr(ptr[A_XPOS_E]), 3),
            numba.carray(_f64_ptr(ptr[A_XFRC]), 6), numba.carray(_i32_ptr(ptr[A_WARN]), 2 * ptr[A_NWARN]))


@numba.njit(cache=True)
def _physics_kernel(ptr, qpos, qvel, xpos_e, xfrc, warn, pp, ss, kind, env_p, env_s, prof_s,
                    prof_fin):  # pragma: no cover
    """The physics steps of one control period, as :meth:`RccSim.step_physics` (the Python loop) makes
    them: per step ``mj_step1``, the environment force at the new endpoint (velocity from the change of
    the endpoint over the last step), ``xfrc_applied``, ``mj_step2``; then the divergence checks.
    ``ptr``: the addresses (A_*); constants ``pp`` and state ``ss`` (P_*, S_*)."""
    mp, dp = ptr[A_MODEL], ptr[A_DATA]
    dt, inv_dt, nx, ny, f_lim = pp[P_DT], pp[P_INV_DT], pp[P_NX], pp[P_NY], pp[P_FORCE_LIMIT]
    x0, y0 = ss[S_X_PREV], ss[S_Y_PREV]
    fx = fy = 0.0
    for _ in range(int(pp[P_NSUB])):
        _mj_step1(mp, dp)
        x, y = xpos_e[0] - nx, xpos_e[1] - ny
        fx, fy = _environment_force(kind, env_p, env_s, prof_s, prof_fin, x, y, (x - x0) * inv_dt,
                                    (y - y0) * inv_dt, ss[S_TIME])
        if not (abs(fx) < f_lim and abs(fy) < f_lim):  # also catches NaN
            ss[S_DIVERGED] = 1.0
            fx = fy = 0.0
        x0, y0 = x, y
        xfrc[0] = fx
        xfrc[1] = fy
        _mj_step2(mp, dp)
        ss[S_TIME] += dt
    ss[S_X_PREV], ss[S_Y_PREV], ss[S_FX], ss[S_FY] = x0, y0, fx, fy
    _mj_getState(mp, dp, ptr[A_TIME], int(pp[P_STATE_TIME]))
    d_time = numba.carray(_f64_ptr(ptr[A_TIME]), 1)[0]
    lim = pp[P_MOTOR_LIMIT]
    bad = warn[2 * int(pp[P_WARN0])] + warn[2 * int(pp[P_WARN1])] + warn[2 * int(pp[P_WARN2])]
    # MuJoCo resets the data (time -> 0) when it meets a non-finite state: that is divergence too
    if not (abs(qpos[0]) < lim and abs(qpos[2]) < lim and math.isfinite(qvel[0]) and math.isfinite(qvel[2])
            and abs(d_time - ss[S_TIME]) < 1e-6 and bad == 0):
        ss[S_DIVERGED] = 1.0


@numba.njit(cache=True)
def _record_reading(ss, st):  # pragma: no cover
    """The period's normal force reading (``st[1]``, what the controller used) into the running peak, sum of
    squares and count of the simulator state (S_FN_MAX, S_FN_SQ, S_FN_N); a non-finite reading is left out
    (the step that read it is flagged as diverged by its env)."""
    fn = st[1]
    if math.isfinite(fn):
        if ss[S_FN_N] == 0.0 or fn > ss[S_FN_MAX]:
            ss[S_FN_MAX] = fn
        ss[S_FN_SQ] += fn * fn
        ss[S_FN_N] += 1.0


@numba.njit(cache=True)
def _periods_kernel(ptr, n, r_t, r_n, r_n_rate, r_n_max, h_t, h_n, a_corner):  # pragma: no cover
    """``n`` control periods (:meth:`RccSim.run`) of the simulator whose address row is ``ptr`` (A_*): per
    period the command r_n (``r_n``, or :func:`ramp_command` at the period's end when ``r_n_rate`` != 0),
    the controller (:func:`_controller_kernel`) and :func:`_physics_kernel`; stops after the period that
    diverged or in which the deburring process faulted. Returns the number of periods run."""
    qpos, qvel, ctrl, sens, xmat_f, xpos_e, xfrc, warn = _mjdata_views(ptr)
    f = numba.carray(_f64_ptr(ptr[A_F]), N_F)
    pr, st, pp, ss = f[O_PR:O_ST], f[O_ST:O_PP], f[O_PP:O_SS], f[O_SS:N_F]
    kind = ptr[A_KIND]
    env_p = numba.carray(_f64_ptr(ptr[A_ENV_P]), ptr[A_N_ENV_P])
    env_s = numba.carray(_f64_ptr(ptr[A_ENV_S]), ptr[A_N_ENV_S])
    prof_s = numba.carray(_f64_ptr(ptr[A_PROF_S]), ptr[A_N_PROF])
    prof_fin = numba.carray(_f64_ptr(ptr[A_PROF_FIN]), ptr[A_N_PROF])
    for k in range(n):
        rn = _ramp_command(r_n_rate, ss[S_TIME] + pp[P_PERIOD], r_n_max) if r_n_rate != 0.0 else r_n
        if kind == ENV_DEBURR:  # the robot program, at the wheel's position now
            rn *= rcc_deburr.program_scale(env_p, env_s)
        sat = _controller_kernel(qpos, qvel, sens, xmat_f, st, pr, ctrl, r_t, rn, h_t, h_n, a_corner)
        ss[S_SATURATED] = 1.0 if sat else 0.0
        _record_reading(ss, st)
        _physics_kernel(ptr, qpos, qvel, xpos_e, xfrc, warn, pp, ss, kind, env_p, env_s, prof_s, prof_fin)
        if ss[S_DIVERGED] != 0.0 or (kind == ENV_DEBURR and env_s[rcc_deburr.S_FAULTED] != 0.0):
            return k + 1
    return n


@numba.njit(cache=True, parallel=True)
def _periods_batch(ptrs, commands, done):  # pragma: no cover
    """:func:`_periods_kernel` for every row of ``ptrs`` with the arguments of the same row of ``commands``
    (n, r_t, r_n, r_n_rate, r_n_max, h_t, h_n, a_corner), threads over the rows; the periods run into
    ``done``. The same function per row as the single simulator, so a row equals it bit for bit."""
    for i in numba.prange(ptrs.shape[0]):
        c = commands[i]
        done[i] = _periods_kernel(ptrs[i], int(c[0]), c[1], c[2], c[3], c[4], c[5], c[6], c[7])


def run_batch(ptrs: np.ndarray, commands: np.ndarray) -> np.ndarray:
    """Run the periods of several compiled simulators in one call (threads over them): ``ptrs`` stacks their
    address rows (:attr:`RccSim.address_row`), ``commands`` their :meth:`RccSim.command` rows. Returns the
    number of periods each ran. The rows must belong to live simulators whose environments are compiled
    laws (:attr:`RccSim.native`)."""
    done = np.zeros(ptrs.shape[0], dtype=np.int64)
    _periods_batch(ptrs, commands, done)
    return done


class RccSim:
    """The linkage in MuJoCo with the digital impedance controller of Fig. 11.

    One :meth:`tick` is one control period: sample the resolvers (quantized), tachometers and force
    sensor (quantized), form ``e = r - H F``, command the PD torques (saturated, zero-order hold),
    then advance ``physics_substeps`` MuJoCo steps, the environment force re-evaluated each step.
    :meth:`run` runs several periods in one call.

    Divergence is flagged (:attr:`diverged`), never returned as NaN: a motor beyond :attr:`MOTOR_LIMIT`, a
    non-finite joint rate, a state MuJoCo had to reset, or an environment force that is not finite or
    exceeds :attr:`FORCE_LIMIT` (that force is not applied: the step runs with zero environment force).

    ``compiled`` (default: when :func:`native_stepping_available`): run the periods in the compiled loop
    (:func:`_periods_kernel`) for the environments it knows (free space, :class:`SpringWall`,
    :class:`~impedance_envs.rcc.deburr.DeburrProcess`, exactly those classes); False: always the Python
    loop, the reference the compiled one is tested against.
    """

    MOTOR_LIMIT = math.radians(25.0)  # beyond this the linkage is far outside Fig. 8: flag divergence
    #: [N] an environment force beyond this (or non-finite) is divergence: the device presses at most tens of
    #: newtons (torque limit over J0), the stiffest environments here give ~1e2 N; 1e6 N is no physical contact
    FORCE_LIMIT = 1.0e6

    def __init__(self, params: RccParams = DEFAULT_PARAMS, environment: Environment | None = None,
                 quantize: bool = True, motor_limit: float | None = None, compiled: bool | None = None):
        """``motor_limit`` [rad]: joint deflection flagged as divergence (default MOTOR_LIMIT); the
        Figs. 16-17 runs deflect the linkage 0.5 in and raise it."""
        self.params = params
        if motor_limit is not None:
            if not (math.isfinite(motor_limit) and 0 < motor_limit < math.pi / 2):
                raise ValueError(f"motor_limit must be in (0, pi/2) rad, got {motor_limit!r}")
            self.MOTOR_LIMIT = motor_limit
        if compiled is not None and not isinstance(compiled, bool):
            raise ValueError(f"compiled must be None or a bool, got {compiled!r}")
        if compiled and not _NATIVE:
            raise ValueError("compiled=True needs MuJoCo's shared library, which was not found beside the "
                             "mujoco package")
        self.compiled = _NATIVE if compiled is None else compiled
        self.gains = design_gains(params)
        self.model = rcc_model.build_model(params)
        self.data = mujoco.MjData(self.model)
        self.quantize = quantize
        m = self.model
        self._tool = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "tool")
        self._site_e = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "endpoint")
        self._site_f = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "force_sensor")
        self._nominal = np.array(rcc_model.endpoint_position(math.pi / 2, math.pi, params))
        self._vel6 = np.zeros(6)
        self._jac = self.gains.jacobian
        self._nominal_xy = (float(self._nominal[0]), float(self._nominal[1]))
        kp, kd = self.gains.kp, self.gains.kd
        a_force = 1.0 - math.exp(-2 * math.pi * params.force_filter_bandwidth * params.control_period)
        # one packed vector (O_*): controller constants and state for _controller_kernel (layouts
        # documented there), physics constants and simulator state of _physics_kernel (P_*, S_*)
        self._f = np.zeros(N_F)
        self._pr, self._st = self._f[O_PR:O_ST], self._f[O_ST:O_PP]
        self._pp, self._ss = self._f[O_PP:O_SS], self._f[O_SS:N_F]
        self._pr[:] = (params.force_resolution if quantize else 0.0, a_force, params.resolver_step if quantize else 0.0,
                       self._jac[0], self._jac[1], 1.0 / params.control_period, kp[0], kp[1], kd[0], kd[1],
                       params.torque_limit)
        W = mujoco.mjtWarning
        self._pp[[P_NX, P_NY, P_DT, P_INV_DT, P_NSUB, P_MOTOR_LIMIT, P_FORCE_LIMIT, P_PERIOD]] = (
            *self._nominal_xy, params.physics_timestep, 1.0 / params.physics_timestep, params.physics_substeps,
            self.MOTOR_LIMIT, self.FORCE_LIMIT, params.control_period)
        self._pp[[P_WARN0, P_WARN1, P_WARN2]] = (int(W.mjWARN_BADQPOS), int(W.mjWARN_BADQVEL), int(W.mjWARN_BADQACC))
        self._pp[P_STATE_TIME] = int(mujoco.mjtState.mjSTATE_TIME)
        self._time_buf = np.zeros(1)
        self._bind_views()
        self.environment = environment if environment is not None else Environment()
        self.reset()

    def _bind_views(self) -> None:
        d = self.data
        self._qpos, self._qvel, self._ctrl, self._sens = d.qpos, d.qvel, d.ctrl, d.sensordata
        self._xmat_f = d.site_xmat[self._site_f]
        self._xpos_e = d.site_xpos[self._site_e]
        self._xfrc = d.xfrc_applied[self._tool]
        self._warn = d.warning.number  # a view of the warning counters in mjData (int32, stride 8 bytes)
        ptr = np.zeros(N_PTR, dtype=np.intp)
        ptr[[A_MODEL, A_DATA, A_TIME, A_F]] = self.model._address, d._address, self._time_buf.ctypes.data, \
            self._f.ctypes.data
        for a, n, view in ((A_QPOS, A_NQ, self._qpos), (A_QVEL, A_NV, self._qvel), (A_CTRL, A_NU, self._ctrl),
                           (A_SENS, A_NSENS, self._sens), (A_XMAT_F, None, self._xmat_f),
                           (A_XPOS_E, None, self._xpos_e), (A_XFRC, None, self._xfrc), (A_WARN, A_NWARN, self._warn)):
            ptr[a] = view.ctypes.data
            if n is not None:
                ptr[n] = view.shape[0]
        if not (self._warn.strides == (8,) and self._xmat_f.flags.c_contiguous and self._xfrc.flags.c_contiguous):
            raise RuntimeError("unexpected mjData layout: the compiled loop cannot run")  # pragma: no cover
        self._ptr = ptr
        if "_environment" in self.__dict__:
            self.environment = self._environment

    _VIEWS = ("_qpos", "_qvel", "_ctrl", "_sens", "_xmat_f", "_xpos_e", "_xfrc", "_warn", "_ptr", "_pr", "_st", "_pp",
              "_ss", "_keep")

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}

    def __setstate__(self, state):
        self.__dict__.update(state)
        f = self._f
        self._pr, self._st, self._pp, self._ss = f[O_PR:O_ST], f[O_ST:O_PP], f[O_PP:O_SS], f[O_SS:N_F]
        self._bind_views()

    @property
    def environment(self) -> Environment:
        """The force law of the world on the tool (assignable; the loop follows it)."""
        return self._environment

    @environment.setter
    def environment(self, env: Environment) -> None:
        self._environment = env
        kind = {Environment: ENV_FREE, SpringWall: ENV_WALL, rcc_deburr.DeburrProcess: ENV_DEBURR}.get(type(env))
        self._env_kind = ENV_PYTHON if kind is None else kind
        if kind == ENV_WALL:
            arrays = (env._p, _NO_ARRAY, _NO_ARRAY, _NO_ARRAY)
        elif kind == ENV_DEBURR:
            arrays = (env._c, env._st, env.s, env.fin_top)
        else:
            arrays = (_NO_ARRAY,) * 4
        if not (all(a.dtype == np.float64 and a.flags.c_contiguous for a in arrays)
                and arrays[2].shape == arrays[3].shape):
            raise ValueError("the environment's packed arrays must be contiguous float64 (profile and fin alike)")
        ptr = self._ptr
        ptr[A_KIND] = self._env_kind
        ptr[[A_ENV_P, A_ENV_S, A_PROF_S, A_PROF_FIN]] = [a.ctypes.data for a in arrays]
        ptr[[A_N_ENV_P, A_N_ENV_S, A_N_PROF]] = arrays[0].size, arrays[1].size, arrays[2].size
        self._keep = arrays  # the row points into them

    @property
    def native(self) -> bool:
        """Whether :meth:`run` takes the compiled loop (``compiled`` and an environment law it knows)."""
        return self.compiled and self._env_kind != ENV_PYTHON

    @property
    def address_row(self) -> np.ndarray:
        """The row of addresses the compiled loop reads this simulator from (A_*; for :func:`run_batch`)."""
        return self._ptr

    # -- state -------------------------------------------------------------------------------
    def reset(self, dtheta=(0.0, 0.0)) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = rcc_model.qpos_from_motors(dtheta[0], dtheta[1], self.params)
        mujoco.mj_forward(self.model, self.data)
        self.environment.reset()
        self._st[:] = 0.0
        self._ss[:] = 0.0
        self._ss[S_X_PREV], self._ss[S_Y_PREV] = self.endpoint()
        self._corner_cached = None
        self._a_corner = 1.0

    time = property(lambda self: float(self._ss[S_TIME]), doc="Simulated time [s] (sum of the physics steps).")
    saturated = property(lambda self: bool(self._ss[S_SATURATED]),
                         doc="Whether a motor torque saturated in the last period.")
    diverged = property(lambda self: bool(self._ss[S_DIVERGED]), doc="Divergence flag (class docstring).")

    @property
    def env_force(self) -> tuple[float, float]:
        """Force of the environment on the tool at the last physics step [N] (0 where not applied)."""
        return float(self._ss[S_FX]), float(self._ss[S_FY])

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
        return all(map(math.isfinite, self._qpos.tolist())) and all(map(math.isfinite, self._qvel.tolist()))

    def endpoint_velocity(self) -> tuple[float, float]:
        """(dXt/dt, dXn/dt) [m/s] of the endpoint site (MuJoCo's site velocity, world frame)."""
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self._site_e, self._vel6, 0)
        return float(self._vel6[3]), float(self._vel6[4])

    def measured_force(self) -> tuple[float, float]:
        """(Ft, Fn) [N] from the force sensor now: force of the tool on the environment, world frame,
        quantized to the sensor resolution (Section VI: 2.2e-3 lbf) unless ``quantize`` is off."""
        f_t, f_n = _sensor_world(self._sens, self._xmat_f, self._pr[0])
        return float(f_t), float(f_n)

    # -- control periods ---------------------------------------------------------------------
    def _corner_coefficient(self, normal_corner: float | None) -> float:
        """The per-period coefficient of the normal H-path low-pass (1: no low-pass)."""
        if normal_corner is None:
            return 1.0
        if normal_corner != self._corner_cached:
            self._corner_cached = normal_corner
            self._a_corner = 1.0 - math.exp(-normal_corner * self.params.control_period)
        return self._a_corner

    def tick(self, r_t: float, r_n: float, h_t: float, h_n: float, normal_corner: float | None = None) -> None:
        """One control period with command r = (r_t, r_n) [m] and compensator H = diag(h_t, h_n)
        [m/N]; ``normal_corner`` [rad/s] low-passes the normal H path (None: constant H). The
        controller arithmetic is :func:`_controller_kernel`; then the physics steps."""
        self.run(1, r_t, r_n, h_t, h_n, normal_corner)

    def command(self, n: int, r_t: float, r_n: float, h_t: float, h_n: float, normal_corner: float | None = None,
                r_n_rate: float = 0.0, r_n_max: float = math.inf) -> tuple:
        """The arguments of :meth:`run` as the compiled loop takes them (n, r_t, r_n, r_n_rate, r_n_max, h_t,
        h_n, the low-pass coefficient of ``normal_corner``): one row of :func:`run_batch`."""
        return n, r_t, r_n, r_n_rate, r_n_max, h_t, h_n, self._corner_coefficient(normal_corner)

    def run(self, n: int, r_t: float, r_n: float, h_t: float, h_n: float, normal_corner: float | None = None,
            r_n_rate: float = 0.0, r_n_max: float = math.inf) -> int:
        """Up to ``n`` control periods as :meth:`tick`, stopping after the period that diverged or in which
        the environment faulted; returns the number run. ``r_n_rate`` [m/s] != 0 replaces the constant
        normal command by :func:`ramp_command` at the period's end, t + T (t the time at its start). With a
        :class:`~impedance_envs.rcc.deburr.DeburrProcess` environment r_n is scaled in every period by its robot
        program at the wheel's position then (:func:`impedance_envs.rcc.deburr.program_scale`)."""
        return self.run_command(n, r_t, r_n, r_n_rate, r_n_max, h_t, h_n, self._corner_coefficient(normal_corner))

    def run_command(self, n: int, r_t: float, r_n: float, r_n_rate: float, r_n_max: float, h_t: float, h_n: float,
                    a_corner: float) -> int:
        """:meth:`run` from a :meth:`command` row (the low-pass coefficient ``a_corner`` instead of the corner)."""
        if self.compiled and self._env_kind != ENV_PYTHON:
            return _periods_kernel(self._ptr, n, r_t, r_n, r_n_rate, r_n_max, h_t, h_n, a_corner)
        ss, T = self._ss, self.params.control_period
        for k in range(n):
            rn = ramp_command(r_n_rate, ss[S_TIME] + T, r_n_max) if r_n_rate != 0.0 else r_n
            if self._env_kind == ENV_DEBURR:  # the robot program, at the wheel's position now
                rn *= self._environment.program_scale()
            sat = _controller_kernel(self._qpos, self._qvel, self._sens, self._xmat_f, self._st, self._pr,
                                     self._ctrl, r_t, rn, h_t, h_n, a_corner)
            ss[S_SATURATED] = 1.0 if sat else 0.0
            _record_reading(ss, st=self._st)
            self.step_physics()
            if ss[S_DIVERGED] != 0.0 or self._environment.faulted:
                return k + 1
        return n

    @property
    def force_reading(self) -> tuple[float, float]:
        """The low-passed force reading (Ft, Fn) [N] the controller used in the last period."""
        return float(self._st[0]), float(self._st[1])

    @property
    def normal_reading_stats(self) -> tuple[float, float, int]:
        """(peak, rms, count) of the normal force reading [N] over every control period since :meth:`reset`
        (0, 0, 0 before the first): the force the controller saw at its 1 ms rate, independent of how many
        periods an env step runs."""
        n = int(self._ss[S_FN_N])
        if n == 0:
            return 0.0, 0.0, 0
        return float(self._ss[S_FN_MAX]), math.sqrt(float(self._ss[S_FN_SQ]) / n), n

    @property
    def force_filtered_n(self) -> float:
        """The normal force after the H-path low-pass (the F of e_n = r_n - h_n F) [N]."""
        return float(self._st[2])

    @property
    def torque(self) -> tuple[float, float]:
        """Motor torques of the last period [N m] (after saturation)."""
        return float(self._ctrl[0]), float(self._ctrl[1])

    def step_physics(self) -> None:
        """The physics steps of one period in Python, the reference of :func:`_physics_kernel`:
        ``physics_substeps`` MuJoCo steps; the environment force is evaluated at each step's state
        (endpoint velocity from the change of the endpoint over the last step, which for semi-implicit
        Euler is J0 v at the current velocity up to O(dt))."""
        m, d, force = self.model, self.data, self._environment.force
        ss, pp = self._ss, self._pp
        dt, inv_dt = pp[P_DT], pp[P_INV_DT]
        xfrc, pe = self._xfrc, self._xpos_e
        nx, ny = self._nominal_xy
        x0, y0 = float(ss[S_X_PREV]), float(ss[S_Y_PREV])
        f_lim = pp[P_FORCE_LIMIT]
        fx = fy = 0.0
        for _ in range(self.params.physics_substeps):
            mujoco.mj_step1(m, d)
            px, py, _ = pe.tolist()
            x, y = px - nx, py - ny
            fx, fy = force(x, y, (x - x0) * inv_dt, (y - y0) * inv_dt, float(ss[S_TIME]))
            if not (abs(fx) < f_lim and abs(fy) < f_lim):  # also catches NaN
                ss[S_DIVERGED] = 1.0
                fx = fy = 0.0
            x0, y0 = x, y
            xfrc[0] = fx
            xfrc[1] = fy
            mujoco.mj_step2(m, d)
            ss[S_TIME] += dt
        ss[S_X_PREV], ss[S_Y_PREV], ss[S_FX], ss[S_FY] = x0, y0, fx, fy
        q1, _, q4, _ = self._qpos.tolist()
        v1, _, v4, _ = self._qvel.tolist()
        lim = pp[P_MOTOR_LIMIT]
        w = self._warn
        bad = int(w[int(pp[P_WARN0])]) + int(w[int(pp[P_WARN1])]) + int(w[int(pp[P_WARN2])])
        # MuJoCo resets the data (time -> 0) when it meets a non-finite state: that is divergence too
        if not (abs(q1) < lim and abs(q4) < lim and math.isfinite(v1) and math.isfinite(v4)
                and abs(d.time - ss[S_TIME]) < 1e-6 and bad == 0):
            ss[S_DIVERGED] = 1.0

    def closure_violation(self) -> float:
        """Residual [m] of the 5-bar's ``connect`` equality now (:func:`.model.closure_violation`)."""
        return rcc_model.closure_violation(self.model, self.data)
