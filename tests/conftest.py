"""Shared test fixtures and markers."""

from __future__ import annotations

import functools
import os
import subprocess
import sys

import pytest

# The rendering tests use the backend the probe below checks: EGL unless the caller chose one. Set before any test
# module imports mujoco, which reads MUJOCO_GL once at import.
os.environ.setdefault("MUJOCO_GL", "egl")

@functools.lru_cache(maxsize=1)
def gl_context() -> tuple[bool, str]:
    """Probe an offscreen OpenGL context for MuJoCo in a subprocess (a failing GLFW/EGL backend may abort)."""
    code = "import mujoco; r = mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 16, 16); r.close()"
    env = dict(os.environ)
    try:
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    except subprocess.TimeoutExpired:  # seen on a 2-core machine under 7 training processes: skip, saying so
        return False, f"the offscreen OpenGL probe (MUJOCO_GL={env['MUJOCO_GL']!r}) did not finish in 120 s"
    if res.returncode != 0:
        return False, (f"no offscreen OpenGL context with MUJOCO_GL={env['MUJOCO_GL']!r} (install libegl1 or "
                       f"libosmesa6 and set MUJOCO_GL=egl or osmesa): {res.stderr.strip()[-200:]}")
    return True, ""


#: Rendering tests run where MuJoCo can make an offscreen GL context and are skipped, with the reason, elsewhere.
requires_gl = pytest.mark.skipif(not gl_context()[0], reason=gl_context()[1] or "GL available")
