"""The compiled loop of the RCC simulator (MuJoCo's mj_step1 / mj_step2 called from numba) against the Python
loop through the bindings, the reference: the same trajectories bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from impedance_envs.rcc.deburr import DeburrParams
from impedance_envs.rcc.envs import RccContactEnv, RccDeburrEnv
from impedance_envs.rcc.model import driving_map
from impedance_envs.rcc.params import DEFAULT_PARAMS
from impedance_envs.rcc.sim import RccSim, SpringWall, native_stepping_available

pytestmark = pytest.mark.skipif(not native_stepping_available(), reason="MuJoCo's shared library not found")

SHORT_DEBURR = DeburrParams(pass_length=0.004)


def _episode(env, compiled: bool, seed: int, options=None, kick_at: int | None = None, max_steps: int = 2000):
    """Every observation, reward and info of one episode with random actions (seeded), in one loop."""
    env.sim.compiled = compiled
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed, options=options)
    out = [obs]
    for k in range(max_steps):
        if k == kick_at:  # a blow-up consistent with the loop closure: motor 1 at 1000 rad/s
            env.sim.data.qvel[:] = 1e3 * driving_map(env.sim.model, env.sim.data)[:, 0]
        obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        out.append((obs, reward, term, trunc, repr(sorted(info.items()))))
        if term or trunc:
            break
    return out


def _assert_identical(a, b):
    assert len(a) == len(b)
    np.testing.assert_array_equal(a[0], b[0])
    for x, y in zip(a[1:], b[1:], strict=True):
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1:] == y[1:]


@pytest.mark.parametrize("stability", ["project", "report"])
def test_contact_episode_compiled_equals_python_loop(stability):
    env = RccContactEnv(stability=stability)
    _assert_identical(_episode(env, True, 3), _episode(env, False, 3))


def test_deburr_episode_compiled_equals_python_loop():
    env = RccDeburrEnv(deburr_params=SHORT_DEBURR, stability="report")
    a, b = _episode(env, True, 5), _episode(env, False, 5)
    assert a[-1][2]  # the pass completed (terminated), so the whole process ran
    _assert_identical(a, b)


@pytest.mark.parametrize("cls", [RccContactEnv, RccDeburrEnv])
def test_diverging_episode_compiled_equals_python_loop(cls):
    env = cls() if cls is RccContactEnv else cls(deburr_params=SHORT_DEBURR)
    a, b = _episode(env, True, 1, kick_at=5), _episode(env, False, 1, kick_at=5)
    assert a[-1][2] and "('diverged', True)" in a[-1][4]
    _assert_identical(a, b)


def test_spring_wall_sim_compiled_equals_python_loop():
    # the simulator alone: a damped wall along Xt, a command and H that vary per period, several periods
    # per call; every number the simulator keeps, and MuJoCo's state, bit for bit
    sims = [RccSim(DEFAULT_PARAMS, SpringWall(3e4, 2e-4, axis=0, side=1, damping=5.0), compiled=c)
            for c in (True, False)]
    met = 0.0
    for k in range(60):
        for s in sims:
            s.run(3, 1e-3 * np.sin(0.1 * k), 5e-4, 2e-3, 1e-3, 2 * np.pi * 30.0 if k % 2 else None)
        met = max(met, -sims[0].env_force[0])
    a, b = sims
    np.testing.assert_array_equal(a._f, b._f)
    for name in ("qpos", "qvel", "qacc", "ctrl", "sensordata", "xfrc_applied"):
        np.testing.assert_array_equal(getattr(a.data, name), getattr(b.data, name))
    assert a.data.time == b.data.time and a.time == pytest.approx(60 * 3 * DEFAULT_PARAMS.control_period)
    assert met > 0.1  # the wall was met [N]


def test_compiled_option_is_validated():
    with pytest.raises(ValueError, match="compiled"):
        RccSim(DEFAULT_PARAMS, compiled="yes")
