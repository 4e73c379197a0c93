"""Property-based fuzzing (hypothesis) of every registered env's inputs: actions, constructor arguments and
reset options. Each input either raises a ValueError/TypeError whose message names the offending field, or the
env runs with finite observations, rewards and reward terms and a consistent episode end.

Two hypothesis profiles: ``fuzz-ci`` (the default suite: a few examples per env, the whole file in well under
a minute on 2 cores) and ``fuzz-long`` (the same properties with many more examples, ``-m slow``). The envs
come from the registry (``impedance_envs.registry.ENVS``), so a new env is fuzzed the moment it is
registered. The end of the file holds the reproducers of defects found by an earlier fuzz audit.
"""

from __future__ import annotations

import inspect
import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import impedance_envs  # noqa: F401  (registers the ids)
from impedance_envs.registry import ENVS
from impedance_envs.gripper import GripperParams
from impedance_envs.gripper.envs.base import _COMMON_KW
from impedance_envs.gripper.envs.objects import DEFAULT_RANGES

ENV_IDS = sorted(r.id for r in ENVS)
VECTOR_IDS = sorted(r.id for r in ENVS if r.vector_entry_point)

settings.register_profile("fuzz-ci", max_examples=25, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile("fuzz-long", max_examples=300, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
CI = settings.get_profile("fuzz-ci")
LONG = settings.get_profile("fuzz-long")
#: agent steps after a successful construction or reset (enough to touch the ball in a short episode)
N_STEPS = 4


def _make(env_id, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, disable_env_checker=True, **kwargs)


_ENVS: dict[str, gym.Env] = {}


def _shared(env_id):
    """One env per id for the action and reset properties (construction is the costly part)."""
    if env_id not in _ENVS:
        _ENVS[env_id] = _make(env_id)
    return _ENVS[env_id]


def _constructor_names(env_id) -> list[str]:
    """Keyword arguments the env's entry point documents in its signature (gripper: the common ones and its
    task's)."""
    cls = gym.envs.registration.load_env_creator(gym.spec(env_id).entry_point)
    task = getattr(cls, "task_class", None)
    if task is None:
        names = [p for p in inspect.signature(cls.__init__).parameters if p != "self"]
    else:
        sig = inspect.signature(task.__init__).parameters
        names = [*_COMMON_KW, "params", "hardware", "duration", "render_mode", "record",
                 *[p for p, v in sig.items()
                   if p not in ("self", "params", "period") and v.kind == v.POSITIONAL_OR_KEYWORD]]
        if any(v.kind == v.VAR_KEYWORD for p, v in sig.items() if p == "ranges"):
            names += list(DEFAULT_RANGES)
    return names


def _check_step(env, out):
    obs, reward, terminated, truncated, info = out
    assert np.all(np.isfinite(obs)), obs
    assert isinstance(reward, float) and math.isfinite(reward), reward
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    assert not (terminated and truncated)
    terms = {k: v for k, v in info.items() if k.startswith("reward_")}
    assert all(math.isfinite(v) for v in terms.values()), terms
    assert sum(terms.values()) == pytest.approx(reward, rel=1e-9, abs=1e-12)
    if terminated or truncated:
        metrics = info["metrics"]
        assert isinstance(metrics, dict) and metrics
        if terminated and "completed" not in metrics:  # the gripper and RccContact end early only on divergence
            assert metrics["diverged"] is True
        if metrics.get("diverged"):
            assert terminated


def _run(env, seed=0, options=None, n=N_STEPS):
    obs, info = env.reset(seed=seed, options=options)
    assert np.all(np.isfinite(obs)), obs
    for _ in range(n):
        out = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        _check_step(env, out)
        if out[2] or out[3]:
            break


def _names(message: str, *fields: str) -> bool:
    low = message.lower()
    return any(f.lower() in low or repr(f).lower() in low for f in fields)


# --- strategies ----------------------------------------------------------------------------------------

FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64)
NASTY = st.one_of(
    st.none(), st.booleans(), st.text(max_size=4), FLOATS, st.integers(-10**12, 10**12),
    st.sampled_from([0.0, -1.0, 1e-12, 1e-3, 0.5, 1.0, 3.0, 1e3, 1e6, 1e12, 1e300, math.nan, math.inf]),
    st.tuples(FLOATS, FLOATS), st.lists(FLOATS, max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)


def _actions(shape):
    n = int(np.prod(shape))
    good = st.floats(-1.0, 1.0, width=32)
    anyf = st.floats(allow_nan=True, allow_infinity=True, width=32)
    return st.one_of(
        st.lists(good, min_size=n, max_size=n).map(lambda v: np.array(v, np.float32).reshape(shape)),
        st.lists(anyf, min_size=n, max_size=n).map(lambda v: np.array(v, np.float32).reshape(shape)),
        st.lists(st.floats(-1e30, 1e30), min_size=n, max_size=n).map(lambda v: np.array(v).reshape(shape)),
        st.lists(st.one_of(good, st.none()), min_size=n, max_size=n),
        st.lists(good, min_size=0, max_size=n + 2).filter(lambda v: len(v) != n),
        FLOATS, st.none(), st.text(max_size=3),
        st.lists(good, min_size=n, max_size=n).map(lambda v: np.array(v).reshape((1, *shape))),
        st.lists(good, min_size=n, max_size=n).map(lambda v: np.array(v, complex).reshape(shape)),
        st.lists(st.booleans(), min_size=n, max_size=n),
    )


# --- properties ----------------------------------------------------------------------------------------


def _prop_action(env_id, data):
    env = _shared(env_id)
    env.reset(seed=data.draw(st.integers(0, 1000), label="seed"))
    shape = env.action_space.shape
    action = data.draw(_actions(shape), label="action")
    arr = np.asarray(action) if not isinstance(action, (str, type(None))) else None
    valid = (arr is not None and arr.dtype.kind in "fiu" and arr.shape == shape and np.all(np.isfinite(arr)))
    clone = pickle.loads(pickle.dumps(env)) if valid else None
    try:
        out = env.step(action)
    except ValueError as exc:
        assert not valid, f"a valid action was refused: {exc}"
        assert "action" in str(exc), exc
        if arr is not None and arr.dtype.kind == "f" and arr.shape == shape:
            j = int(np.argwhere(~np.isfinite(arr))[0][0])
            assert f"action[{j}]" in str(exc), exc
        return
    assert valid, f"an invalid action {action!r} was accepted"
    _check_step(env, out)
    # finite values outside the box act as the box's nearest point
    ref = clone.step(np.clip(arr, env.action_space.low, env.action_space.high))
    np.testing.assert_array_equal(out[0], ref[0])
    assert out[1] == ref[1]
    if out[2] or out[3]:
        env.reset()


def _prop_constructor(env_id, data):
    names = _constructor_names(env_id)
    name = data.draw(st.sampled_from(names), label="argument")
    value = data.draw(NASTY, label="value")
    # the entry point itself: gym.make inspects render_mode before the env does (and fails on a non-string)
    cls = gym.envs.registration.load_env_creator(gym.spec(env_id).entry_point)
    try:
        env = cls(**{name: value})
    except (ValueError, TypeError) as exc:
        assert _names(str(exc), name, "GripperParams", "RccParams", "DeburrParams"), (name, value, str(exc))
        return
    try:
        _run(env, seed=data.draw(st.integers(0, 1000), label="seed"))
    except (ValueError, TypeError) as exc:
        pytest.fail(f"{name}={value!r} was accepted at construction but failed at reset/step: {exc}")


def _options(env):
    keys = tuple(getattr(env.unwrapped, "reset_option_keys", ()))
    field = st.sampled_from(["radius", "mass", "stiffness", "damping", "position", "junk"])
    values = st.one_of(NASTY, st.dictionaries(field, NASTY, max_size=3),
                       st.dictionaries(field, st.floats(1e-3, 2e-2), max_size=5),
                       st.tuples(st.floats(-0.04, 0.04), st.floats(-0.04, 0.04)))
    known = st.dictionaries(st.sampled_from(keys), values, min_size=1, max_size=3) if keys else st.nothing()
    return st.one_of(st.none(), st.text(max_size=3), st.integers(), st.lists(st.integers(), max_size=2),
                     st.dictionaries(st.text(min_size=1, max_size=5).filter(lambda k: k not in keys), NASTY,
                                     min_size=1, max_size=2),
                     known)


def _prop_reset(env_id, data):
    env = _shared(env_id)
    options = data.draw(_options(env), label="options")
    try:
        env.reset(seed=data.draw(st.integers(0, 1000), label="seed"), options=options)
    except (ValueError, TypeError) as exc:
        assert options is not None
        fields = ["options"] + (list(options) if isinstance(options, dict) else [])
        assert _names(str(exc), *fields), (options, str(exc))
        return
    _run(env, seed=data.draw(st.integers(0, 1000), label="seed2"), options=options)


_VENVS: dict[str, gym.vector.VectorEnv] = {}


def _prop_vector_action(env_id, data):
    """The batched env: the same policy, the error naming the env row and the index."""
    if env_id not in _VENVS:
        _VENVS[env_id] = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
        _VENVS[env_id].reset(seed=0)
    venv = _VENVS[env_id]
    shape = (3, *venv.single_action_space.shape)
    action = data.draw(_actions(shape), label="actions")
    arr = np.asarray(action) if not isinstance(action, (str, type(None))) else None
    valid = (arr is not None and arr.dtype.kind in "fiu" and arr.shape == shape and np.all(np.isfinite(arr)))
    try:
        obs, reward, terminated, truncated, info = venv.step(action)
    except ValueError as exc:
        assert not valid, f"valid actions were refused: {exc}"
        assert "actions" in str(exc), exc
        if arr is not None and arr.dtype.kind == "f" and arr.shape == shape:
            r, j = (int(i) for i in np.argwhere(~np.isfinite(arr))[0])
            assert f"actions[{r}, {j}] (env {r}, index {j}" in str(exc), exc
        return
    assert valid, f"invalid actions {action!r} were accepted"
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))


@pytest.mark.parametrize("env_id", ENV_IDS)
@CI
@given(data=st.data())
def test_fuzz_actions(env_id, data):
    _prop_action(env_id, data)


@pytest.mark.parametrize("env_id", VECTOR_IDS)
@CI
@given(data=st.data())
def test_fuzz_batched_actions(env_id, data):
    _prop_vector_action(env_id, data)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", VECTOR_IDS)
@LONG
@given(data=st.data())
def test_fuzz_batched_actions_long(env_id, data):
    _prop_vector_action(env_id, data)


@pytest.mark.parametrize("env_id", ENV_IDS)
@CI
@given(data=st.data())
def test_fuzz_constructor_arguments(env_id, data):
    _prop_constructor(env_id, data)


@pytest.mark.parametrize("env_id", ENV_IDS)
@CI
@given(data=st.data())
def test_fuzz_reset_options(env_id, data):
    _prop_reset(env_id, data)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ENV_IDS)
@LONG
@given(data=st.data())
def test_fuzz_actions_long(env_id, data):
    _prop_action(env_id, data)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ENV_IDS)
@LONG
@given(data=st.data())
def test_fuzz_constructor_arguments_long(env_id, data):
    _prop_constructor(env_id, data)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ENV_IDS)
@LONG
@given(data=st.data())
def test_fuzz_reset_options_long(env_id, data):
    _prop_reset(env_id, data)


def test_every_registered_env_is_fuzzed_with_its_arguments():
    assert len(ENV_IDS) == len(ENVS) >= 5
    for env_id in ENV_IDS:
        assert len(_constructor_names(env_id)) >= 5, env_id


# --- reproducers of the fuzz audit's findings (each failed before its fix) ------------------------------

GRASP = "impedance_envs/GripperGrasp-v0"


@pytest.mark.parametrize("field", ["max_cm_position_gain", "max_cm_velocity_gain"])
def test_zero_common_mode_gain_range_is_refused(field):
    # accepted before, and the action map divided by it: obs[17] was NaN after reset(seed=0)
    with pytest.raises(ValueError, match=f"GripperParams.{field} must be > 0"):
        GripperParams(differentiator_tau=1e-4, **{field: 0.0})


@pytest.mark.parametrize("env_id", [i for i in ENV_IDS if "Gripper" in i])
@pytest.mark.parametrize("flag", ["hardware", "record", "privileged_obs", "control_reference",
                                  "common_mode_acceleration"])
@pytest.mark.parametrize("value", ["no", "yes", 0, 1, [], None, np.float64(1.0)])
def test_gripper_flags_must_be_bools(env_id, flag, value):
    # hardware="no" used to turn the hardware preset on (truthiness)
    with pytest.raises(ValueError, match=f"{flag} must be True or False"):
        _make(env_id, **{flag: value})


def test_numpy_bools_are_flags():
    assert _make(GRASP, privileged_obs=np.bool_(True)).observation_space.shape == (28,)


@pytest.mark.parametrize("env_id, kwargs, field", [
    (GRASP, dict(success_impact_ratio=math.nan), "success_impact_ratio"),
    (GRASP, dict(success_impact_ratio=-1.0), "success_impact_ratio"),
    (GRASP, dict(success_centering=0.0), "success_centering"),
    ("impedance_envs/GripperTransport-v0", dict(success_force_error=-0.1), "success_force_error"),
    ("impedance_envs/GripperTransport-v0", dict(success_centering=math.inf), "success_centering"),
    ("impedance_envs/GripperPosition-v0", dict(settle_tolerance=math.nan), "settle_tolerance"),
    ("impedance_envs/GripperPosition-v0", dict(settle_tolerance=-1e-4), "settle_tolerance"),
    ("impedance_envs/GripperPosition-v0", dict(success_chatter=-1.0), "success_chatter"),
    ("impedance_envs/GripperPosition-v0", dict(success_settle_time=0.0), "success_settle_time"),
    (GRASP, dict(baseline_acceleration_gain=1.0), "baseline_acceleration_gain"),
    (GRASP, dict(baseline_acceleration_gain=-1.0), "baseline_acceleration_gain"),
    (GRASP, dict(baseline_stiffness=1e12), "baseline_stiffness"),
    (GRASP, dict(baseline_stiffness=0.0), "baseline_stiffness"),
    ("impedance_envs/GripperTransport-v0", dict(baseline_stiffness=6.7e-186), "baseline_stiffness"),
    ("impedance_envs/GripperPosition-v0", dict(baseline_position_gain=1e-3), "baseline_position_gain"),
    ("impedance_envs/GripperTransport-v0", dict(baseline_acceleration_gain=0.5), "baseline_acceleration_gain"),
    ("impedance_envs/GripperTransport-v0", dict(baseline_stiffness=-5.0), "baseline_stiffness"),
    ("impedance_envs/GripperPosition-v0", dict(baseline_position_gain=1e5), "baseline_position_gain"),
])
def test_success_thresholds_and_baseline_gains_are_bounded(env_id, kwargs, field):
    with pytest.raises(ValueError, match=field):
        _make(env_id, **kwargs)


def test_baseline_bounds_are_the_mdac_range_and_the_action_maps_a():
    # c_max * Km/rg = 4177 A/m * 5.506 N/A = 23,000 N/m in 255 steps of 90.2 N/m (Sec. II); a_min = -0.11 at the
    # paper's masses
    _make(GRASP, baseline_stiffness=23000.0, baseline_acceleration_gain=-0.11).reset(seed=0)
    _make("impedance_envs/GripperTransport-v0", baseline_stiffness=23000.0 / 255).reset(seed=0)
    with pytest.raises(ValueError, match="baseline_stiffness must be >= 90.19"):
        _make(GRASP, baseline_stiffness=90.0)
    with pytest.raises(ValueError, match="baseline_stiffness must be <= 23000"):
        _make(GRASP, baseline_stiffness=23001.0)
    with pytest.raises(ValueError, match="baseline_acceleration_gain must be >= -0.11"):
        _make(GRASP, baseline_acceleration_gain=-0.1101)
    # the hardware's lighter finger (Sec. V) lowers |a_min| with the effective mass (3 % of it left)
    with pytest.raises(ValueError, match="baseline_acceleration_gain must be >= -0.0"):
        _make(GRASP, hardware=True, baseline_acceleration_gain=-0.11)


@pytest.mark.parametrize("options", ["x", 5, ["ball"], ("target_force", 3.0)])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_options_that_are_not_a_dict(env_id, options):
    env = _shared(env_id)
    with pytest.raises(ValueError, match="options must be a dict"):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize("value", ["x", None, [1.0], {"a": 1}, True, math.nan, -1.0, 0.0])
@pytest.mark.parametrize("key", ["stiffness", "wall_distance", "target_force"])
def test_rcc_contact_options_name_the_key(key, value):
    env = _shared("impedance_envs/RccContact-v0")
    with pytest.raises(ValueError, match=rf"options\['{key}'\]"):
        env.reset(seed=0, options={key: value})


def test_control_sample_rate_error_names_the_rate():
    # with a fixed step the sample period must be a whole number of steps; with the per-object rule ("auto",
    # the default) it must divide the 1 ms agent period
    with pytest.raises(ValueError, match=r"GripperParams.control_sample_rate = 3333 Hz.*nearest: 3333.33 Hz"):
        _make(GRASP, params=GripperParams(differentiator_tau=1e-4, control_sample_rate=3333), physics_step=2e-5)
    with pytest.raises(ValueError, match=r"GripperParams.control_sample_rate = 3333 Hz.*nearest: 3000 Hz"):
        _make(GRASP, params=GripperParams(differentiator_tau=1e-4, control_sample_rate=3333))
    _make(GRASP, params=GripperParams(differentiator_tau=1e-4, control_sample_rate=5000)).reset(seed=0)


def test_radius_range_too_wide_fails_at_construction():
    # used to pass construction and fail at reset naming Ball.position
    with pytest.raises(ValueError, match="radius_range"):
        _make(GRASP, radius_range=(0.03, 0.04))
    with pytest.raises(ValueError, match="radius_range"):
        _make("impedance_envs/GripperTransport-v0", radius_range=(0.005, 0.031))
    env = _make(GRASP, radius_range=(0.03, 0.0307))
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(obs))


@pytest.mark.parametrize("env_id", ["impedance_envs/GripperGrasp-v0", "impedance_envs/GripperTransport-v0"])
def test_target_force_is_bounded_by_the_drivers(env_id):
    # Transport starts holding the ball at the target: 1e300 N used to give infinite currents in the observation
    f_max = 8.0 * 0.0446 / 0.0081  # I_max * Km/rg, Sec. IV: 44.0 N
    env = _make(env_id)
    with pytest.raises(ValueError, match=r"options\['target_force'\] = 1e\+300 N exceeds 44.05 N"):
        env.reset(seed=0, options={"target_force": 1e300})
    _run(env, options={"target_force": f_max})
    with pytest.raises(ValueError, match="target_force_range"):
        _make(env_id, target_force_range=(2.0, 45.0))


def test_denormal_physics_step_is_refused():
    with pytest.raises(ValueError, match="physics_step = 2.2250738585e-313 s is too small"):
        _make("impedance_envs/GripperPosition-v0", physics_step=2.2250738585e-313)
    with pytest.raises(ValueError, match=r"physics_step = 1e-09 s gives 1e\+06 steps per period"):
        _make("impedance_envs/GripperPosition-v0", physics_step=1e-9)


def test_duration_is_bounded_with_a_message_not_a_memory_error():
    with pytest.raises(ValueError, match="duration = 10000000.0 s is 1e\\+10 agent periods; at most 100000"):
        _make(GRASP, duration=1e7)
    with pytest.raises(ValueError, match="duration = 0.5 s is shorter than one agent period"):
        _make(GRASP, period=1.0)


@pytest.mark.parametrize("env_id", [i for i in ENV_IDS if "Rcc" in i])
@pytest.mark.parametrize("value", [True, False, np.bool_(True), 1.5, 0, "2"])
def test_rcc_frame_skip_must_be_a_positive_int(env_id, value):
    # frame_skip=True was silently 1
    with pytest.raises(ValueError, match="frame_skip"):
        _make(env_id, frame_skip=value)
