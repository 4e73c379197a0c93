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


# --- the batched envs: env i equals the single env reset with seed s + i, bit for bit -----------------------

def _vector_vs_single(vec_cls, env_cls, kw, n=3, steps=700, seed=10):
    """Step the batched env and n single envs (gymnasium's NEXT_STEP autoreset done by hand) with the same
    random actions; every observation, reward, flag, reward term and info entry both have must agree. Returns the
    episode ends seen."""
    venv = vec_cls(n, **kw)
    singles = [env_cls(**kw) for _ in range(n)]
    obs, _ = venv.reset(seed=seed)
    for i, s in enumerate(singles):
        np.testing.assert_array_equal(obs[i], s.reset(seed=seed + i)[0])
    rng = np.random.default_rng(0)
    pending, ends = [False] * n, 0
    for _ in range(steps):
        a = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
        o, r, te, tr, info = venv.step(a)
        for i, s in enumerate(singles):
            if pending[i]:
                oi, _ = s.reset()
                ri, tei, tri, ii = 0.0, False, False, {}
                pending[i] = False
            else:
                oi, ri, tei, tri, ii = s.step(a[i])
                pending[i] = tei or tri
                ends += pending[i]
            np.testing.assert_array_equal(o[i], oi)
            assert (r[i], te[i], tr[i]) == (ri, tei, tri)
            for key in (k for k in ii if k.startswith("reward_")):
                assert info[f"_{key}"][i] and info[key][i] == ii[key]
            if ii:  # the single env's info holds the kernel's FINISH_INFO entries, equal to the batched env's
                assert set(env_cls.FINISH_INFO) <= set(ii)
                for key in (k for k in ii if k != "metrics" and k in info):
                    np.testing.assert_array_equal(info[key][i], ii[key], err_msg=key)
            if "metrics" in ii:
                assert info["_metrics"][i] and info["metrics"]["success"][i] == ii["metrics"]["success"]
    return ends


def test_contact_batched_equals_single_envs():
    from impedance_envs.rcc.envs import RccContactVectorEnv
    assert _vector_vs_single(RccContactVectorEnv, RccContactEnv, {"stability": "report"}) >= 3  # 300-step episodes


def test_deburr_batched_equals_single_envs():
    from impedance_envs.rcc.envs import RccDeburrVectorEnv
    assert _vector_vs_single(RccDeburrVectorEnv, RccDeburrEnv, {"deburr_params": SHORT_DEBURR}) >= 3


def test_batched_same_step_autoreset_and_sb3_adapter():
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    import impedance_envs  # noqa: F401  (registers the ids)
    from impedance_envs.rcc.envs.sb3 import make_sb3_vec_env

    venv = gym.make_vec("impedance_envs/RccContact-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.SAME_STEP, duration=0.01)  # 5-step episodes
    single = RccContactEnv(duration=0.01)
    venv.reset(seed=4)
    single.reset(seed=4)
    for _ in range(5):
        obs, _, _, trunc, info = venv.step(np.zeros((2, 3), np.float32))
        o1, *_ = single.step(np.zeros(3, np.float32))
    assert trunc.all() and info["_final_obs"].all()
    np.testing.assert_array_equal(info["final_obs"][0], o1)  # the last observation of the episode
    np.testing.assert_array_equal(obs[0], single.reset()[0])  # the reset observation (the env's own RNG)
    assert info["final_info"]["_metrics"].all()
    assert info["final_info"]["metrics"]["time"][0] == pytest.approx(0.01)
    sb3 = make_sb3_vec_env("impedance_envs/RccContact-v0", n_envs=2, seed=4, duration=0.01)
    sb3.reset()
    for _ in range(5):
        _, rew, done, infos = sb3.step(np.zeros((2, 3), np.float32))
    assert done.all() and infos[0]["TimeLimit.truncated"] and "terminal_observation" in infos[0]
    assert set(infos[0]["metrics"]) >= {"rms_force_error", "success"} and "reward_force" in infos[0]
    assert rew[0] == pytest.approx(sum(v for k, v in infos[0].items() if k.startswith("reward_")))


def test_sb3_adapter_infos_are_each_envs_step_info():
    """The SB3 adapter's per-env infos (reward terms; a finished env's from its final_info, with its metrics) as a
    per-env reading of the batched infos gives them, on steps where some envs end and others go on."""
    from impedance_envs.rcc.envs.sb3 import make_sb3_vec_env

    sb3 = make_sb3_vec_env("impedance_envs/RccContact-v0", n_envs=3, seed=4, duration=0.01)  # 5-step episodes
    sb3.reset()
    venv = sb3.venv
    venv.envs[1].reset(seed=9)  # env 1 two steps ahead: it ends while the others go on
    for _ in range(2):
        venv.envs[1].step(np.zeros(3, np.float32))
    checked = set()
    for _ in range(7):
        _, _, term, trunc, info = venv.step(np.full((3, 3), 0.3, np.float32))
        done = term | trunc
        want = []
        for i in range(3):
            src = info["final_info"] if done[i] else info
            want.append({k: float(v[i]) for k, v in src.items() if k.startswith("reward_") and src[f"_{k}"][i]})
            if done[i]:
                want[i]["metrics"] = {k: v[i].item() for k, v in src["metrics"].items() if not k.startswith("_")}
        assert sb3.env_infos(info, done) == want
        checked.add((bool(done.any()), bool(done.all())))
    assert (True, False) in checked and (False, False) in checked


def test_batched_env_pickles_and_continues_identically():
    import pickle

    from impedance_envs.rcc.envs import RccDeburrVectorEnv
    venv = RccDeburrVectorEnv(2, deburr_params=SHORT_DEBURR)
    venv.reset(seed=1)
    a = np.zeros((2, 3), np.float32)
    for _ in range(200):  # into the cut
        venv.step(a)
    copy = pickle.loads(pickle.dumps(venv))
    assert not np.array_equal(copy._ptrs, venv._ptrs)  # its own simulators
    for _ in range(50):
        o1, r1, *_ = venv.step(a)
        o2, r2, *_ = copy.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
