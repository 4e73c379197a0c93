"""The 5-bar linkage of the active RCC: MJCF generated from :class:`RccParams`, closed-form kinematics,
and the paper's Jacobian (A1), mass matrix (A2), straight-line deviation (3) and manipulability (2).

Frames (Fig. 8): the mechanism moves in the world x-y plane, motor axes along z. Motor 1 sits at the
origin, motor 2 at (l2 + l4, l1 - l3). At the nominal pose theta1 = 90 deg, theta2 = 0, theta3 = 90 deg,
theta4 = 180 deg; then Xt = world x (moved by motor 1) and Xn = world y (moved by motor 2).
The paper's angles theta_i are absolute link angles (Fig. 19). MuJoCo's hinge coordinates are the
deviations from the nominal pose, so ``qpos = 0`` is the nominal, closed configuration:

    qpos[0] = theta1 - 90 deg          (motor 1)
    qpos[1] = theta2 - theta1 + 90 deg (passive joint A, link 1 -> link 2)
    qpos[2] = theta4 - 180 deg         (motor 2)
    qpos[3] = theta3 - theta4 + 90 deg (passive joint C, link 4 -> link 3)

The loop is closed at joint B by a MuJoCo ``connect`` equality between link 2 and link 3 (the only
way MuJoCo represents a kinematic loop in a tree of bodies). Its solref time constant is
``params.closure_timeconst`` (>= 2 physics steps, MuJoCo's guidance for a stable soft constraint) and
its solimp impedance 0.9999, so the steady violation under load, (1-d) a0 / (d k), is ~1e-8 m;
:func:`closure_violation` reads it for logging (measured: 7e-7 m at most during the Fig. 18 step,
below 1e-5 m under random H schedules; one resolver count moves the endpoint 6.6e-5 m). Integrator: semi-implicit
Euler; the model has no velocity-dependent passive forces for implicit integration to treat, and the controller and the
environment force are evaluated once per step anyway (see ``control.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from impedance_envs.rcc.params import DEFAULT_PARAMS, RccParams

NOMINAL_THETA = (math.pi / 2, 0.0, math.pi / 2, math.pi)  # theta1..theta4 of Fig. 8
MOTOR_RADIUS = 1.375 * 0.0254  # Section IV: each actuator has a 1.375 in radius (drawn only)
TOOL_RADIUS = 0.006  # grinder drawn as a 12 mm cylinder (geometry only; its inertia is tool_mass)
TOOL_LENGTH = 0.05


@dataclass(frozen=True)
class LinkInertial:
    """Mass [kg], centre-of-mass distance from the link's proximal joint x_i [m] and rotational
    inertia about the centre of mass [kg m^2] of one link (Fig. 19)."""

    mass: float
    com: float
    inertia_com: float

    @property
    def inertia_joint(self) -> float:
        """j_i of (A2): moment of inertia about the link's joint end (parallel axis)."""
        return self.inertia_com + self.mass * self.com**2


def link_lengths(p: RccParams) -> tuple[float, float, float, float]:
    """Rod lengths of links 1-4 [m]; link 2 runs from joint A to the endpoint (l5)."""
    return (p.crank1_length, p.l5, p.coupler3_length, p.crank4_length)


def rod_inertials(p: RccParams) -> tuple[LinkInertial, LinkInertial, LinkInertial, LinkInertial]:
    """Uniform rods of links 1-4 sharing ``links_mass`` in proportion to length (Section II)."""
    lengths = link_lengths(p)
    total = sum(lengths)
    return tuple(LinkInertial(p.links_mass * L / total, L / 2, p.links_mass * L / total * L**2 / 12)
                 for L in lengths)


def tool_inertia_com(p: RccParams) -> float:
    """Tool inertia about its own axis (solid cylinder of TOOL_RADIUS) [kg m^2]."""
    return 0.5 * p.tool_mass * TOOL_RADIUS**2


def paper_link_inertials(p: RccParams) -> tuple[LinkInertial, LinkInertial, LinkInertial, LinkInertial]:
    """Links as (A2) sees them: link 2 carries the tool at l5; links 1 and 4 carry the rotors."""
    r1, r2, r3, r4 = rod_inertials(p)
    mt, l5 = p.tool_mass, p.l5
    m2 = r2.mass + mt
    x2 = (r2.mass * r2.com + mt * l5) / m2
    i2 = r2.inertia_com + r2.mass * (r2.com - x2) ** 2 + tool_inertia_com(p) + mt * (l5 - x2) ** 2
    return (LinkInertial(r1.mass, r1.com, r1.inertia_com + p.rotor_inertia),
            LinkInertial(m2, x2, i2), r3,
            LinkInertial(r4.mass, r4.com, r4.inertia_com + p.rotor_inertia))


def motor2_position(p: RccParams) -> np.ndarray:
    """Motor-2 axis (l2 + l4, l1 - l3) [m] so that the nominal pose of Fig. 8 closes."""
    return np.array([p.coupler2_length + p.crank4_length, p.crank1_length - p.coupler3_length])


def mjcf(p: RccParams = DEFAULT_PARAMS) -> str:
    """MJCF of the linkage, generated from the parameters (geometry follows the record)."""
    l1, l2, l3, l4 = p.crank1_length, p.coupler2_length, p.coupler3_length, p.crank4_length
    l5 = p.l5
    o2 = [float(v) for v in motor2_position(p)]
    r1, r2, r3, r4 = rod_inertials(p)
    tl = p.torque_limit
    tool_i = tool_inertia_com(p)
    tool_ixy = p.tool_mass * (3 * TOOL_RADIUS**2 + TOOL_LENGTH**2) / 12

    def inertial(r: LinkInertial) -> str:
        # rod along local x: inertia about the COM is m L^2/12 about y and z; a thin rod about x.
        tiny = max(r.inertia_com * 1e-3, 1e-12)
        return (f'<inertial pos="{r.com!r} 0 0" mass="{r.mass!r}" '
                f'diaginertia="{tiny!r} {r.inertia_com!r} {r.inertia_com!r}"/>')

    half_pi = math.pi / 2
    return f"""<mujoco model="kazerooni1988_active_rcc">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{p.physics_timestep!r}" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <visual><global offwidth="640" offheight="480"/></visual>
  <default>
    <geom contype="0" conaffinity="0" density="0"/>
    <joint type="hinge" axis="0 0 1"/>
  </default>
  <asset>
    <material name="alu" rgba="0.75 0.77 0.8 1"/>
    <material name="motor" rgba="0.2 0.2 0.22 1"/>
    <material name="tool" rgba="0.8 0.5 0.2 1"/>
    <material name="part" rgba="0.35 0.45 0.6 1"/>
  </asset>
  <worldbody>
    <light pos="0.05 0 0.4" dir="0 0 -1"/>
    <camera name="top" pos="{l5 / 2!r} {(l1 - l3) / 2!r} 0.28" xyaxes="1 0 0 0 1 0"/>
    <geom name="motor1_housing" type="cylinder" pos="0 0 -0.03" size="{MOTOR_RADIUS!r} 0.025" material="motor"/>
    <geom name="motor2_housing" type="cylinder" pos="{o2[0]!r} {o2[1]!r} -0.03" size="{MOTOR_RADIUS!r} 0.025"
          material="motor"/>
    <site name="nominal_endpoint" pos="{l5!r} {l1!r} 0" size="0.0015" rgba="0 1 0 1"/>
    <body name="link1" euler="0 0 {half_pi!r}">
      <joint name="motor1" armature="{p.rotor_inertia!r}"/>
      {inertial(r1)}
      <geom type="capsule" fromto="0 0 0 {l1!r} 0 0" size="0.003" material="alu"/>
      <body name="link2" pos="{l1!r} 0 0" euler="0 0 {-half_pi!r}">
        <joint name="joint_a"/>
        {inertial(r2)}
        <geom type="capsule" fromto="0 0 0.004 {l5!r} 0 0.004" size="0.003" material="alu"/>
        <site name="joint_b" pos="{l2!r} 0 0" size="0.002"/>
        <site name="endpoint" pos="{l5!r} 0 0" size="0.002"/>
        <body name="tool" pos="{l5!r} 0 0">
          <inertial pos="0 0 0" mass="{p.tool_mass!r}" diaginertia="{tool_ixy!r} {tool_ixy!r} {tool_i!r}"/>
          <geom name="tool" type="cylinder" pos="0 0 {-TOOL_LENGTH / 2!r}" size="{TOOL_RADIUS!r} {TOOL_LENGTH / 2!r}"
                material="tool"/>
          <site name="force_sensor" pos="0 0 0" size="0.002"/>
        </body>
      </body>
    </body>
    <body name="link4" pos="{o2[0]!r} {o2[1]!r} 0" euler="0 0 {math.pi!r}">
      <joint name="motor2" armature="{p.rotor_inertia!r}"/>
      {inertial(r4)}
      <geom type="capsule" fromto="0 0 0 {l4!r} 0 0" size="0.003" material="alu"/>
      <body name="link3" pos="{l4!r} 0 0" euler="0 0 {-half_pi!r}">
        <joint name="joint_c"/>
        {inertial(r3)}
        <geom type="capsule" fromto="0 0 -0.004 {l3!r} 0 -0.004" size="0.003" material="alu"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="closure_b" body1="link2" body2="link3" anchor="{l2!r} 0 0"
             solref="{p.closure_timeconst!r} 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
  </equality>
  <actuator>
    <motor name="motor1" joint="motor1" ctrlrange="{-tl!r} {tl!r}"/>
    <motor name="motor2" joint="motor2" ctrlrange="{-tl!r} {tl!r}"/>
  </actuator>
  <sensor>
    <force name="force_sensor" site="force_sensor"/>
  </sensor>
</mujoco>
"""


def build_model(p: RccParams = DEFAULT_PARAMS) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(mjcf(p))


# ---------------------------------------------------------------------------------------------
# Closed-form kinematics (Fig. 19)
# ---------------------------------------------------------------------------------------------

def _u(a: float) -> np.ndarray:
    return np.array([math.cos(a), math.sin(a)])


def closure(theta1: float, theta4: float, p: RccParams = DEFAULT_PARAMS) -> tuple[float, float]:
    """Passive angles (theta2, theta3) closing the loop for driving angles theta1, theta4 [rad]
    (intersection of the circles of radius l2 about joint A and l3 about the link-4 tip; the branch
    of Fig. 8)."""
    A = p.crank1_length * _u(theta1)
    C = motor2_position(p) + p.crank4_length * _u(theta4)
    l2, l3 = p.coupler2_length, p.coupler3_length
    dv = C - A
    d = float(np.hypot(*dv))
    if not (abs(l2 - l3) < d < l2 + l3):
        raise ValueError(f"driving angles ({theta1}, {theta4}) leave the linkage open (|AC| = {d})")
    a = (l2**2 - l3**2 + d**2) / (2 * d)
    h = math.sqrt(max(l2**2 - a**2, 0.0))
    e = dv / d
    B = A + a * e + h * np.array([-e[1], e[0]])
    return math.atan2(B[1] - A[1], B[0] - A[0]), math.atan2(B[1] - C[1], B[0] - C[0])


def endpoint_position(theta1: float, theta4: float, p: RccParams = DEFAULT_PARAMS) -> np.ndarray:
    """Endpoint (x, y) = (Xt, Xn) [m] for driving angles theta1, theta4."""
    theta2, _ = closure(theta1, theta4, p)
    return p.crank1_length * _u(theta1) + p.l5 * _u(theta2)


def qpos_from_motors(dtheta1: float, dtheta4: float, p: RccParams = DEFAULT_PARAMS) -> np.ndarray:
    """MuJoCo qpos (closed loop) for motor deviations from the nominal pose [rad]."""
    t1, t4 = NOMINAL_THETA[0] + dtheta1, NOMINAL_THETA[3] + dtheta4
    t2, t3 = closure(t1, t4, p)
    return np.array([dtheta1, t2 - t1 + math.pi / 2, dtheta4, t3 - t4 + math.pi / 2])


def thetas_from_qpos(qpos: np.ndarray) -> tuple[float, float, float, float]:
    """Absolute link angles theta1..theta4 from MuJoCo's qpos."""
    t1 = math.pi / 2 + qpos[0]
    t4 = math.pi + qpos[2]
    return t1, t1 - math.pi / 2 + qpos[1], t4 - math.pi / 2 + qpos[3], t4


# ---------------------------------------------------------------------------------------------
# The paper's formulas
# ---------------------------------------------------------------------------------------------

def abcd(theta, p: RccParams = DEFAULT_PARAMS) -> tuple[float, float, float, float]:
    """Coefficients a, b, c, d of the Appendix. Note the paper's a and c are the *negatives* of
    d(theta2)/d(theta1) and d(theta3)/d(theta1); b and d equal d(theta2)/d(theta4), d(theta3)/d(theta4)."""
    t1, t2, t3, t4 = theta
    l1, l2, l3, l4 = p.crank1_length, p.coupler2_length, p.coupler3_length, p.crank4_length
    den2 = l2 * math.sin(t2 - t3)
    den3 = l3 * math.sin(t2 - t3)
    return (l1 * math.sin(t1 - t3) / den2, l4 * math.sin(t4 - t3) / den2,
            l1 * math.sin(t1 - t2) / den3, l4 * math.sin(t4 - t2) / den3)


def jacobian_a1(theta, p: RccParams = DEFAULT_PARAMS) -> np.ndarray:
    """J0 of (A1): d(Xt, Xn) / d(theta1, theta4) [m/rad]."""
    t1, t2, _, _ = theta
    a, b, _, _ = abcd(theta, p)
    l1, l5 = p.crank1_length, p.l5
    return np.array([[-l1 * math.sin(t1) + a * l5 * math.sin(t2), -b * l5 * math.sin(t2)],
                     [l1 * math.cos(t1) - a * l5 * math.cos(t2), b * l5 * math.cos(t2)]])


def mass_matrix_a2(theta, p: RccParams = DEFAULT_PARAMS, sign_corrected: bool = True) -> np.ndarray:
    """M0 of (A2) in the driving coordinates (theta1, theta4) [kg m^2].

    As printed, (A2) uses a and c with the sign of d(theta2)/d(theta1) and d(theta3)/d(theta1) while
    (A1) uses their negatives; the two agree at the nominal pose (a = 0, d = 0 there). With
    ``sign_corrected`` the cross terms use a -> -a, c -> -c, the kinetic-energy derivation that
    matches MuJoCo away from the nominal pose; with False, (A2) exactly as printed.
    """
    t1, t2, t3, t4 = theta
    a, b, c, d = abcd(theta, p)
    if sign_corrected:
        a, c = -a, -c
    L1, L2, L3, L4 = paper_link_inertials(p)
    l1, l4 = p.crank1_length, p.crank4_length
    j1, j2, j3, j4 = L1.inertia_joint, L2.inertia_joint, L3.inertia_joint, L4.inertia_joint
    m2, m3, x2, x3 = L2.mass, L3.mass, L2.com, L3.com
    m11 = j1 + m2 * l1**2 + j2 * a**2 + j3 * c**2 + 2 * x2 * l1 * math.cos(t1 - t2) * a * m2
    m12 = (j2 * a * b + b * math.cos(t1 - t2) * x2 * l1 * m2
           + j3 * c * d + c * math.cos(t4 - t3) * x3 * l4 * m3)
    m22 = 2 * m3 * l4 * x3 * d * math.cos(t4 - t3) + j3 * d**2 + j4 + m3 * l4**2 + j2 * b**2
    return np.array([[m11, m12], [m12, m22]])


def straight_line_deviation_eq3(alpha: float, p: RccParams = DEFAULT_PARAMS) -> float:
    """delta e of (3): Xn deviation of the endpoint for theta1 = 90 deg + alpha, theta4 fixed [m]."""
    l1, l2, l3, l5 = p.crank1_length, p.coupler2_length, p.coupler3_length, p.l5
    return l1 / (2 * l2) * alpha**2 * (l5 - l2 - l1 * l5 / l3)


def manipulability_eq2(J0: np.ndarray, M0: np.ndarray) -> float:
    """Dynamic manipulability omega_d of (2): sqrt(det(J0 M0^-1 M0^-T J0^T)) = |det(J0 M0^-1)|."""
    A = J0 @ np.linalg.inv(M0)
    return float(math.sqrt(max(np.linalg.det(A @ A.T), 0.0)))


# ---------------------------------------------------------------------------------------------
# The same quantities measured from MuJoCo
# ---------------------------------------------------------------------------------------------

def _ids(m: mujoco.MjModel):
    def body(n: str) -> int:
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)

    def site(n: str) -> int:
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n)

    return body("link2"), body("link3"), site("joint_b"), site("endpoint")


def driving_map(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """Phi = dq/d(q_motor1, q_motor2) (4x2) at the current (closed) pose, from the constraint
    Jacobian of joint B: the passive joints follow the motors so that the loop stays closed."""
    b2, b3, sb, _ = _ids(m)
    point = d.site_xpos[sb].copy()
    jp2, jp3 = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jp2, None, point, b2)
    mujoco.mj_jac(m, d, jp3, None, point, b3)
    Jg = (jp2 - jp3)[:2]  # planar closure residual rows
    Ju, Jv = Jg[:, [0, 2]], Jg[:, [1, 3]]
    dv = -np.linalg.solve(Jv, Ju)
    Phi = np.zeros((4, 2))
    Phi[[0, 2], [0, 1]] = 1.0
    Phi[[1, 3], :] = dv
    return Phi


def mujoco_j0_m0(m: mujoco.MjModel, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """(J0, M0) measured from MuJoCo at the pose in ``d`` (after mj_forward): the endpoint Jacobian
    and the joint-space mass matrix (mj_fullM, includes the rotor armature) reduced to the driving
    coordinates through :func:`driving_map`."""
    _, _, _, se = _ids(m)
    Phi = driving_map(m, d)
    jp = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jp, None, se)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return jp[:2] @ Phi, Phi.T @ M @ Phi


def closure_violation(m: mujoco.MjModel, d: mujoco.MjData) -> float:
    """Distance [m] between the two halves of joint B (the `connect` equality residual)."""
    b2, b3, sb, _ = _ids(m)
    # anchor on link 3, expressed in world: body2 anchor was fixed at compile time from qpos0
    p3 = d.xpos[b3] + d.xmat[b3].reshape(3, 3) @ m.eq_data[0, 3:6]
    return float(np.linalg.norm(d.site_xpos[sb] - p3))
