"""RccContact-v0 and RccDeburr-v0: API standards, reward bookkeeping, metrics, reset options,
stability projection, baselines; plus the contact force of the fixed-H baseline against (6)/(10)."""

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

from conftest import requires_gl
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from stable_baselines3.common.evaluation import evaluate_policy

import impedance_envs  # noqa: F401  (registers the ids)
from impedance_envs.baselines import RccContactModelBaseline, RccFixedHBaseline
from impedance_envs.rcc import control as C
from impedance_envs.rcc import deburr as rcc_deburr
from impedance_envs.rcc.deburr import DeburrParams
from impedance_envs.rcc.model import driving_map
from impedance_envs.rcc.envs import H_N_MAX, RccContactEnv, RccDeburrEnv, action_to_h, h_to_action

SHORT_DEBURR = DeburrParams(pass_length=2e-3)  # ~200 steps per episode


def _short(cls):
    return RccContactEnv(duration=0.1) if cls is RccContactEnv else RccDeburrEnv(deburr_params=SHORT_DEBURR)


@pytest.mark.parametrize("env_id", ["impedance_envs/RccContact-v0", "impedance_envs/RccDeburr-v0"])
def test_registered_and_spec_matches_env_limit(env_id):
    env = gym.make(env_id)
    u = env.unwrapped
    limit = u.n_steps if isinstance(u, RccContactEnv) else u.max_steps
    assert env.spec.max_episode_steps == limit
    assert env.action_space.dtype == np.float32 and env.observation_space.dtype == np.float32


@pytest.mark.parametrize("cls", [RccContactEnv, RccDeburrEnv])
def test_checkers_pass(cls):
    gym_check_env(_short(cls), skip_render_check=True)
    sb3_check_env(_short(cls), warn=True)


@pytest.mark.parametrize("cls", [RccContactEnv, RccDeburrEnv])
def test_observations_in_the_box_and_metrics_at_episode_end(cls):
    # the reward terms are checked against the docstrings' formulas in tests/test_reward_formulas.py
    env = _short(cls)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(2000):
        obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        assert obs.dtype == np.float32 and np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        if term or trunc:
            break
    assert term or trunc
    m = info["metrics"]
    keys = ({"settle_time", "final_force_error", "rms_force_error", "peak_force", "separations", "time"}
            if cls is RccContactEnv else
            {"surface_error_max", "surface_error_rms", "within_tolerance", "success", "stalls",
             "peak_normal_force", "rms_normal_force", "time"})
    assert keys <= set(m)
    # every metric finite, but the settle time, which is inf when the force never settles (documented)
    assert all(np.isfinite(float(v)) for k, v in m.items() if k != "settle_time")
    # the loop stays closed to < 10 um under random H (one resolver count moves the endpoint 66 um)
    assert m["closure_violation"] < 1e-5


@pytest.mark.parametrize("cls", [RccContactEnv, RccDeburrEnv])
def test_same_seed_same_rollout_and_pickle_continues_identically(cls):
    def roll(env, n=60):
        return np.array([env.step(np.array([0.4, -0.3, 0.2], np.float32))[0] for _ in range(n)])
    a, b = _short(cls), _short(cls)
    a.reset(seed=7)
    b.reset(seed=7)
    np.testing.assert_array_equal(roll(a), roll(b))
    c = pickle.loads(pickle.dumps(a))
    np.testing.assert_array_equal(roll(a, 30), roll(c, 30))


def test_contact_reset_options_fix_the_surface():
    env = RccContactEnv(duration=0.05)
    opts = {"stiffness": 2.0e4, "wall_distance": 1.0e-3, "target_force": 1.2}
    o1, _ = env.reset(seed=1, options=opts)
    e1 = (env.wall.stiffness, env.wall.position, env.target_force)
    o2, _ = env.reset(seed=99, options=opts)
    assert (env.wall.stiffness, env.wall.position, env.target_force) == e1 == (2.0e4, 1.0e-3, 1.2)
    np.testing.assert_array_equal(o1, o2)
    with pytest.raises(ValueError, match="stiffness"):
        env.reset(options={"stiffness": -1.0})
    with pytest.raises(ValueError, match="unknown"):
        env.reset(options={"hardness": 1.0})


def test_deburr_reset_options_fix_the_part():
    env = RccDeburrEnv(deburr_params=SHORT_DEBURR)
    env.reset(seed=3, options={"part_seed": 11})
    part = env.process.part.as_options()
    s0 = env.process.s0.copy()
    env.reset(seed=4, options={"part_seed": 11})
    np.testing.assert_array_equal(env.process.s0, s0)
    env.reset(seed=5, options=part)
    np.testing.assert_array_equal(env.process.s0, s0)
    assert env.process.part.specific_energy == part["specific_energy"]
    env.reset(seed=5)
    assert not np.array_equal(env.process.s0, s0) or env.process.part.specific_energy != part["specific_energy"]


def test_stability_projection_and_report():
    proj = RccContactEnv(duration=0.02)
    proj.reset(seed=0, options={"stiffness": 1e5})
    _, _, _, _, info = proj.step(np.ones(3, np.float32))
    grid = np.geomspace(*RccContactEnv.STIFFNESS_RANGE, 49)
    bound = min(C.bound_sampled(proj.gains, 1, E, damping=proj._wall_damping(E, 1)) for E in grid)
    assert info["h_n"] == pytest.approx(0.9 * bound) and info["h_n"] < H_N_MAX
    assert not info["stability_violation"]
    rep = RccContactEnv(duration=0.02, stability="report")
    rep.reset(seed=0, options={"stiffness": 1e5})
    _, _, _, _, info = rep.step(np.ones(3, np.float32))
    assert info["h_n"] == pytest.approx(H_N_MAX) and info["stability_violation"]


def test_h_beyond_bound_chatters_projected_h_does_not():
    opts = {"stiffness": 1e5, "wall_distance": 1e-3, "target_force": 1.3}
    out = {}
    for mode in ("project", "report"):
        env = RccContactEnv(stability=mode)
        env.reset(seed=0, options=opts)
        a = env.h_to_action(H_N_MAX, 0.0, 200.0)  # clipped to a0 = 1: the bound when projecting
        while True:
            _, _, term, trunc, info = env.step(a)
            if term or trunc:
                break
        out[mode] = info["metrics"]
    # beyond the bound the contact force oscillates; the projected H settles
    assert out["report"]["force_ripple"] > 0.2
    assert out["project"]["force_ripple"] < 0.05 and out["project"]["separations"] == 0


def test_diverging_simulation_is_flagged_with_finite_observation():
    env = RccContactEnv()
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(3, np.float32))
    # a blow-up consistent with the loop closure: motor 1 at 1000 rad/s leaves the workspace in a step
    env.sim.data.qvel[:] = 1e3 * driving_map(env.sim.model, env.sim.data)[:, 0]
    obs, reward, term, trunc, info = env.step(np.zeros(3, np.float32))
    assert term and info["diverged"] and np.all(np.isfinite(obs))
    assert reward == info["reward_diverged"] == -10.0  # the documented penalty, the other terms 0
    assert info["metrics"]["diverged"]


def test_fixed_h_baseline_contact_force_matches_eq6():
    env = RccContactEnv()
    opts = {"stiffness": 2.0e4, "wall_distance": 1.0e-3, "target_force": 1.3}
    obs, _ = env.reset(seed=0, options=opts)
    pol = RccFixedHBaseline(env)
    while True:
        act, _ = pol.predict(obs)
        obs, _, term, trunc, info = env.step(act)
        if term or trunc:
            break
    p = env.params
    expected = C.contact_force_static(env.gains, 1, p.paper_normal_compensator, env.COMMAND_MAX - 1.0e-3, 2.0e4)
    # quasi-static: within one sensor count plus 1 % of the settling residue at 0.6 s
    assert info["contact_force"] == pytest.approx(expected, rel=0.01, abs=p.force_resolution)


@pytest.mark.parametrize("cls,baseline", [(RccContactEnv, RccFixedHBaseline), (RccContactEnv, RccContactModelBaseline),
                                          (RccDeburrEnv, RccFixedHBaseline)])
def test_baselines_predict_single_and_batch_and_evaluate(cls, baseline):
    env = _short(cls)
    pol = baseline(env)
    obs, _ = env.reset(seed=0)
    a, state = pol.predict(obs)
    assert a.shape == (3,) and a.dtype == np.float32 and state is None and env.action_space.contains(a)
    batch, _ = pol.predict(np.stack([obs, obs, obs]))
    assert batch.shape == (3, 3)
    mean, std = evaluate_policy(pol, env, n_eval_episodes=2)
    assert np.isfinite(mean) and np.isfinite(std)


def test_model_baseline_beats_fixed_h_on_contact():
    scores = {}
    for baseline in (RccFixedHBaseline, RccContactModelBaseline):
        env = RccContactEnv()
        tot = []
        for seed in range(4):
            obs, _ = env.reset(seed=seed)
            pol, ret = baseline(env), 0.0
            while True:
                obs, r, term, trunc, _ = env.step(pol.predict(obs)[0])
                ret += r
                if term or trunc:
                    break
            tot.append(ret)
        scores[baseline.__name__] = np.mean(tot)
    assert scores["RccContactModelBaseline"] > scores["RccFixedHBaseline"]


def test_action_maps_round_trip():
    a = h_to_action(1e-3, 5e-3, 3.0)
    h_n, h_t, corner = action_to_h(a)
    assert h_n == pytest.approx(1e-3, rel=1e-6) and h_t == pytest.approx(5e-3, rel=1e-6)
    assert corner / (2 * math.pi) == pytest.approx(3.0, rel=1e-5)
    env = RccContactEnv(duration=0.02)
    env.reset(seed=0)
    a = env.h_to_action(1e-3, 5e-3, 3.0)
    _, _, _, _, info = env.step(a)
    assert info["h_n"] == pytest.approx(1e-3, rel=1e-6) and info["h_t"] == pytest.approx(5e-3, rel=1e-6)
    # projection scales the box: a0 = -1 .. 1 spans 0 .. the bound, no flat region
    assert env.action_to_h(np.array([0.0, 0.0, 0.0]))[0] == pytest.approx(0.5 * env.h_max[0])


@pytest.mark.parametrize("kwargs,field", [({"frame_skip": 0}, "frame_skip"), ({"stability": "maybe"}, "stability"),
                                          ({"render_mode": "human"}, "render_mode"), ({"width": 3}, "width"),
                                          ({"params": 1.0}, "params")])
def test_bad_constructor_input(kwargs, field):
    for cls in (RccContactEnv, RccDeburrEnv):
        with pytest.raises(ValueError, match=field):
            cls(**kwargs)
    with pytest.raises(ValueError, match="duration"):
        RccContactEnv(duration=-1.0)
    with pytest.raises(ValueError, match="deburr_params"):
        RccDeburrEnv(deburr_params=3)


@requires_gl
@pytest.mark.parametrize("cls", [RccContactEnv, RccDeburrEnv])
def test_render_rgb_array(cls):
    env = RccContactEnv(render_mode="rgb_array", width=96, height=64) if cls is RccContactEnv else \
        RccDeburrEnv(render_mode="rgb_array", width=96, height=64, deburr_params=SHORT_DEBURR)
    env.reset(seed=0)
    env.step(np.zeros(3, np.float32))
    img = env.render()
    assert img.shape == (64, 96, 3) and img.dtype == np.uint8 and img.max() > img.min()
    env.close()


def test_every_contact_target_is_reachable_within_the_projected_bound():
    env = RccContactEnv()
    for E in RccContactEnv.STIFFNESS_RANGE:
        for d_w in RccContactEnv.WALL_RANGE:
            for F in RccContactEnv.TARGET_RANGE:
                h = C.compensator_for_force(env.gains, 1, RccContactEnv.COMMAND_MAX - d_w, F, E)
                assert 0.0 <= h <= env._bound[0]


@pytest.mark.parametrize("options,key", [
    ({"fixture": (math.nan, 0.0)}, "fixture"), ({"fixture": (0.0, 0.0, 1.0)}, "fixture"),
    ({"oscillation": (math.nan, 1.0, 0.0)}, "oscillation"), ({"oscillation": (1e-3, math.inf, 0.0)}, "oscillation"),
    ({"oscillation": (1e-3, 1.0)}, "oscillation"), ({"force_ratio": math.inf}, "force_ratio"),
    ({"specific_energy": math.nan}, "specific_energy"), ({"burrs": [[1e-3, 1e-3]]}, "burrs"),
    ({"burrs": np.zeros((2, 4))}, "burrs"), ({"part_seed": 1.5}, "part_seed"), ({"part_seed": "7"}, "part_seed"),
    ({"part_seed": -1}, "part_seed"), ({"part_seed": True}, "part_seed"), ({"hardness": 1.0}, "unknown"),
])
def test_deburr_bad_reset_options_raise_naming_the_key(options, key):
    env = RccDeburrEnv(deburr_params=SHORT_DEBURR)
    with pytest.raises(ValueError, match=key):
        env.reset(seed=0, options=options)


def test_deburr_contact_too_stiff_for_the_sampled_loop_raises():
    with pytest.raises(ValueError, match="contact_stiffness"):
        RccDeburrEnv(deburr_params=DeburrParams(contact_stiffness=1e7))


def test_deburr_degenerate_burr_ranges_raise_instead_of_hanging():
    # the part generator advanced by length + gap = 0 per burr and never returned
    with pytest.raises(ValueError, match="burr_length_range"):
        gym.make("impedance_envs/RccDeburr-v0",
                 deburr_params=DeburrParams(burr_length_range=(0, 0), burr_gap_range=(0, 0)))


@pytest.mark.parametrize("const", ["C_E0", "C_AMP", "C_U"])
def test_deburr_nan_in_the_physics_is_flagged_as_divergence(const):
    # a NaN that got past validation (set in the process's packed constants directly: fixture offset,
    # oscillation amplitude, specific energy): the step is flagged, the episode ends, reward and metrics
    # stay finite
    env = RccDeburrEnv(deburr_params=SHORT_DEBURR)
    env.reset(seed=0, options={"part_seed": 3})
    for _ in range(300):  # into the cut, where every attribute is read
        env.step(np.zeros(3, np.float32))
    env.process._c[getattr(rcc_deburr, const)] = math.nan
    obs, reward, term, _, info = env.step(np.zeros(3, np.float32))
    assert info["diverged"] and term and math.isfinite(reward) and np.all(np.isfinite(obs))
    assert info["reward_diverged"] == -10.0
    assert info["metrics"]["diverged"] and all(np.isfinite(float(v)) for v in info["metrics"].values())


def test_deburr_zero_action_pass_has_finite_rewards():
    env = RccDeburrEnv()
    env.reset(seed=0)
    total = 0.0
    while True:
        _, r, term, trunc, info = env.step(np.zeros(3, np.float32))
        assert math.isfinite(r) and not info["diverged"]
        total += r
        if term or trunc:
            break
    assert info["metrics"]["completed"] and math.isfinite(total)


def test_deburr_force_metrics_cover_every_control_period_whatever_the_frame_skip():
    """peak_normal_force and rms_normal_force are of the reading of every 1 ms control period: at frame_skip 1
    (one period per step) they equal the per-step force history's max and rms; at frame_skip 10 that history
    sees every tenth period only, and the metrics its bound (the peak at least its max), not its value."""
    action = np.zeros(3, dtype=np.float32)
    found_higher = False
    for part_seed in (3, 4):
        metrics, hist = {}, {}
        for fs in (1, 10):
            env = RccDeburrEnv(frame_skip=fs)
            env.reset(options={"part_seed": part_seed})
            done = False
            while not done:
                _, _, term, trunc, info = env.step(action)
                done = term or trunc
            metrics[fs], hist[fs] = info["metrics"], env.unwrapped._forces.copy()
            assert not metrics[fs]["diverged"]
        m1, f1 = metrics[1], hist[1]
        assert m1["peak_normal_force"] == pytest.approx(f1.max(), rel=1e-12)
        assert m1["rms_normal_force"] == pytest.approx(np.sqrt(np.mean(f1 ** 2)), rel=1e-9)
        assert metrics[10]["peak_normal_force"] >= hist[10].max()
        found_higher |= metrics[10]["peak_normal_force"] > hist[10].max() + 1e-3
        # a constant action runs the same periods at either frame skip (the program too: per period), so the same
        # peak; the rms differs by the few periods after the pass's end that the longer last step adds
        assert metrics[10]["peak_normal_force"] == m1["peak_normal_force"]
        assert metrics[10]["rms_normal_force"] == pytest.approx(m1["rms_normal_force"], rel=5e-3)
    assert found_higher  # the per-step history misses the peak at frame_skip 10
