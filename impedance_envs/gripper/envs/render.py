"""Rendering of the gripper envs: an offscreen MuJoCo scene posed from the state (``render_mode="rgb_array"``)
and a paper-style matplotlib page of a recorded episode (``plot_episode``).

MuJoCo here only draws: the MJCF scene's slide joints are set from the simulated positions, nothing is
integrated by MuJoCo (the physics is :mod:`impedance_envs.gripper.dynamics`).
"""

from __future__ import annotations

import os

import numpy as np

from impedance_envs.gripper import dynamics as dyn
from impedance_envs.gripper.layout import K, S
from impedance_envs.gripper.params import FULLY_OPEN

#: Scene: table, gripper body, two fingers on slides (x), the ball on the table (x). Metres.
SCENE_XML = f"""
<mujoco model="brown1985_gripper">
  <visual><global offwidth="640" offheight="480"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".85 .85 .85" rgb2=".75 .75 .75" width="64" height="64"/>
    <material name="grid" texture="grid" texrepeat="20 20"/>
  </asset>
  <worldbody>
    <light pos="0 -0.2 0.4" dir="0 0.5 -1"/>
    <geom name="table" type="plane" size="0.1 0.1 0.01" material="grid"/>
    <geom name="body" type="box" pos="0 0 0.075" size="0.045 0.012 0.006" rgba=".3 .3 .35 1"/>
    <geom name="rail" type="box" pos="0 0 0.066" size="{FULLY_OPEN + 0.01} 0.004 0.002" rgba=".5 .5 .5 1"/>
    <body name="left" pos="0 0 0.04">
      <joint name="left" type="slide" axis="1 0 0"/>
      <geom type="box" pos="-0.003 0 0" size="0.003 0.008 0.03" rgba=".2 .4 .8 1"/>
    </body>
    <body name="right" pos="0 0 0.04">
      <joint name="right" type="slide" axis="1 0 0"/>
      <geom type="box" pos="0.003 0 0" size="0.003 0.008 0.03" rgba=".8 .3 .2 1"/>
    </body>
    <body name="ball" pos="0 0 0.04">
      <joint name="ball" type="slide" axis="1 0 0"/>
      <geom name="ball" type="sphere" size="0.01" rgba=".1 .7 .2 1"/>
    </body>
  </worldbody>
</mujoco>
"""


class GripperRenderer:
    """Offscreen MuJoCo renderer of the scene (EGL by default; set MUJOCO_GL=osmesa for software GL)."""

    def __init__(self, width: int = 320, height: int = 240):
        os.environ.setdefault("MUJOCO_GL", "egl")
        import mujoco

        self._mj = mujoco
        self.model = mujoco.MjModel.from_xml_string(SCENE_XML)
        self.data = mujoco.MjData(self.model)
        try:
            _prefer_headless_gl()
            self.renderer = mujoco.Renderer(self.model, height, width)
        except Exception as exc:  # no GL context could be made
            raise RuntimeError(
                f"cannot create an offscreen OpenGL context for MuJoCo (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): "
                f"{exc}. Install EGL (Debian: apt-get install libegl1) or OSMesa (apt-get install libosmesa6 and "
                f"set MUJOCO_GL=osmesa).") from exc
        self.camera = mujoco.MjvCamera()
        self.camera.lookat[:] = (0.0, 0.0, 0.04)
        self.camera.distance = 0.16
        self.camera.azimuth = 90.0
        self.camera.elevation = -15.0
        self._ball_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "ball")
        self._ball_body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "ball")

    def render(self, left: float, right: float, ball: float | None, radius: float) -> np.ndarray:
        d = self.data
        d.qpos[:] = (left, right, ball if ball is not None else 0.0)
        self.model.geom_size[self._ball_geom, 0] = radius if ball is not None else 1e-6
        self.model.body_pos[self._ball_body, 2] = radius  # the ball rests on the table (Sec. IV)
        self.model.geom_rgba[self._ball_geom, 3] = 1.0 if ball is not None else 0.0
        self._mj.mj_forward(self.model, d)
        self.renderer.update_scene(d, camera=self.camera)
        return self.renderer.render()

    def close(self):
        self.renderer.close()


def _prefer_headless_gl() -> None:
    """MuJoCo picks its GL backend when it is first imported. If that happened before MUJOCO_GL was set (another
    module imported mujoco first), it chose GLFW, which needs a display: switch to EGL (or OSMesa) then."""
    from mujoco.rendering.classic import gl_context

    if getattr(gl_context, "_MUJOCO_GL", "x") != "" or os.environ.get("DISPLAY"):
        return
    want = os.environ.get("MUJOCO_GL", "egl").lower()
    try:
        if want == "osmesa":
            from mujoco.osmesa import GLContext
        else:
            from mujoco.egl import GLContext
    except ImportError:
        return
    gl_context.GLContext = GLContext


def render_frame(renderer: GripperRenderer, core, i: int) -> np.ndarray:
    x = core.X[i]
    has_ball = core.P[i, dyn.P_BALL] > 0
    return renderer.render(x[S.X1], x[S.X2], x[S.XB] if has_ball else None, core.P[i, dyn.P_R])


def plot_episode(env, trace: list, path=None):
    """Paper-style page (Brown 1985 Figs. 4-10): finger and ball positions, motor voltages and currents,
    contact forces, gains; every physics step of the recorded episode. Returns the figure (saved if ``path``)."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if not trace:
        raise ValueError("no steps recorded yet: reset and step the env (built with record=True) first")
    core = env.core
    h = core.h
    xs = np.concatenate([t[0] for t in trace])
    os_ = np.concatenate([t[1] for t in trace])
    gains = np.array([t[3] for t in trace])
    time = np.arange(len(xs)) * h
    tk = (np.arange(len(trace)) + 0.5) * core.period
    fig, ax = plt.subplots(5, 1, figsize=(7.5, 10), sharex=True)
    ax[0].plot(time, xs[:, S.X1] * 100, label="left finger")
    ax[0].plot(time, xs[:, S.X2] * 100, label="right finger")
    if core.P[0, dyn.P_BALL] > 0:
        ax[0].plot(time, xs[:, S.XB] * 100, label="ball", color="g")
    ax[0].plot(tk, gains[:, 0] * 100, "--", lw=0.8, label="command left")
    ax[0].plot(tk, gains[:, 1] * 100, "--", lw=0.8, label="command right")
    ax[0].set_ylabel("position [cm]")
    ax[1].plot(time, os_[:, dyn.O_V1], label="left")
    ax[1].plot(time, os_[:, dyn.O_V2], label="right")
    ax[1].set_ylabel("motor voltage [V]")
    ax[2].plot(time, os_[:, dyn.O_IA1], label="left")
    ax[2].plot(time, os_[:, dyn.O_IA2], label="right")
    ax[2].set_ylabel("motor current [A]")
    ax[3].plot(time, os_[:, dyn.O_FL], label="left")
    ax[3].plot(time, os_[:, dyn.O_FR], label="right")
    if "target_force" in (env.episode or {}):
        ax[3].axhline(env.episode["target_force"], color="k", ls=":", lw=0.8, label="target")
    ax[3].set_ylabel("contact force [N]")
    for j, name in enumerate("abcdef"):
        k = core.k
        full = {"a": -k[K.AMIN], "b": k[K.BMAX], "c": k[K.CMAX], "d": k[K.DMAX] or 1.0,
                "e": k[K.EMAX], "f": k[K.FMAX]}[name]
        ax[4].step(tk, gains[:, 2 + j] / full, where="mid", label=name)
    ax[4].set_ylabel("gain / full scale")
    ax[4].set_xlabel("time [s]")
    for a in ax:
        a.legend(fontsize=7, loc="upper right")
        a.grid(alpha=0.3)
    fig.suptitle(f"{type(env).__name__}: Brown (1985) gripper episode")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=100)
        plt.close(fig)
    return fig
