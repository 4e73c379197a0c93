"""agents.hold_lookup: the GripperGrasp policy that detects the touch-down, estimates the object and looks its hold
up. Its approach replays the agent it wraps exactly; the hold starts at the detection plus the window and is the
table's mean of the nearest training objects to the MLP's estimate (rule mean) or the one of their actions with the
least mean cost on them (rule robust; the cost table is the single env's episode); bad files are refused naming
the field."""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import impedance_envs  # noqa: F401
from agents import hold_lookup as hl

ZOO = Path(__file__).resolve().parents[1] / "agents" / "zoo" / "GripperGrasp-v0"
TRAIN = ZOO / "probes" / "hold_oracle_train512.json"


def _fit_24(tmp_path_factory, **kw):
    """A policy fitted on 24 of the committed hold-oracle training objects (fast; the numbers do not matter):
    (its JSON's path, the 24 objects)."""
    d = json.loads(TRAIN.read_text())
    d["objects"] = [o for o in d["objects"] if o["schedule"]["kind"] == "two_phase"][:24]
    root = tmp_path_factory.mktemp("hl")
    (root / "train.json").write_text(json.dumps(d))
    path = root / "policy.json"
    path.write_text(json.dumps(hl.fit(root / "train.json", seed=0, window=5, **{"k": 3, **kw})))
    return path, d["objects"]


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    return _fit_24(tmp_path_factory)[0]


def _play(policy, seed):
    env = gym.make(hl.ENV)
    obs, _ = env.reset(seed=seed)
    policy.begin_episode(seed, None)
    trace, actions, done = [obs], [], False
    while not done:
        a, _ = policy.predict(obs)
        actions.append(np.asarray(a, dtype=np.float32))
        obs, _, term, trunc, info = env.step(a)
        trace.append(obs)
        done = term or trunc
    return np.stack(trace), np.stack(actions), info["metrics"]


def test_the_approach_replays_the_wrapped_agent_exactly(fitted, tmp_path):
    """With a detector that never fires the policy is its approach: eval.compare's rows of the policy equal those of
    the agent it wraps (the shipped LB384G1 seed 0), metric for metric."""
    from eval.compare import Args, compare

    d = json.loads(fitted.read_text())
    d["detector"]["threshold"] = 1e9
    never = tmp_path / "never" / "policy.json"
    never.parent.mkdir()
    never.write_text(json.dumps(d))
    res = compare(Args(env=hl.ENV, policies=[d["approach_model"], str(never)], n_objects=3, seed=12_600_000,
                       plot_objects=0, out=str(tmp_path / "report")))
    rows = [res["policies"][label]["rows"] for label in res["policies"]]
    for a, b in zip(*rows, strict=True):
        assert a["metrics"] == b["metrics"]


def test_the_hold_starts_after_the_window_and_is_the_nearest_objects_mean(fitted):
    policy = hl.HoldLookupPolicy(fitted)
    d = policy.d
    trace, actions, _ = _play(policy, 12_600_000)
    c = hl.detected_step(trace, d["detector"]["threshold"])
    assert c is not None and policy.detected == c + 1  # the observation after step c is the first above threshold
    start = policy.detected + d["window"]
    q = hl.window_features(trace, c, d["window"], policy.period, policy.force_per_amp)
    est = hl.mlp_predict(d["mlp"], q)[0]
    near = np.argsort(np.linalg.norm(np.asarray(d["table"]["keys"]) - est, axis=1))[:d["k"]]
    hold = np.asarray(d["table"]["holds"])[near].mean(axis=0).astype(np.float32)
    np.testing.assert_array_equal(actions[start:], np.tile(hold, (len(actions) - start, 1)))
    assert np.all(actions[:start] == actions[0])  # the approach: one gain vector chosen by the target force
    assert not np.array_equal(actions[0], hold)
    # a second episode starts from the approach again (begin_episode resets the history and the detection)
    _, again, _ = _play(policy, 12_600_000)
    np.testing.assert_array_equal(again, actions)


def test_estimator_objects_train_the_mlp_only(fitted, tmp_path_factory):
    """``estimator_objects``: the approach action of an object is the wrapped agent's (equal to the hold-oracle
    file's ``action1`` on the table's objects); an estimator object's MLP sample is the window of its single-env
    episode played with that action; the table is the fit's without them, the MLP is not, and the file says which
    seeds trained it."""
    base = json.loads(fitted.read_text())
    path, objs = _fit_24(tmp_path_factory, estimator_objects=6)
    d = json.loads(path.read_text())
    first = np.array([o["schedule"]["action1"] for o in objs], dtype=np.float32)
    np.testing.assert_array_equal(hl.approach_actions([o["seed"] for o in objs]), first)
    assert d["table"] == base["table"] and d["mlp"] != base["mlp"]
    seeds = list(range(hl.ESTIMATOR_SEED, hl.ESTIMATOR_SEED + 6))
    assert d["training"]["estimator_seeds"] == [seeds[0], seeds[-1]]
    actions = hl.approach_actions(seeds)
    period, fpa = 1e-3, float(gym.make(hl.ENV).unwrapped.params.force_per_amp)
    x, y, used = hl.mlp_samples(seeds, actions, base["detector"]["threshold"], base["window"], period, fpa, chunk=4)
    assert d["training"]["estimator_samples"] == len(used) >= 3
    np.testing.assert_array_equal(y, hl.object_parameters([seeds[o] for o in used]))
    o = used[-1]
    env = gym.make(hl.ENV)
    obs, _ = env.reset(seed=seeds[o])
    trace, done = [obs], False
    while not done:
        obs, _, term, trunc, _ = env.step(actions[o])
        trace.append(obs)
        done = term or trunc
    trace = np.stack(trace)
    c = hl.detected_step(trace, base["detector"]["threshold"])
    np.testing.assert_allclose(x[-1], hl.window_features(trace, c, base["window"], period, fpa), rtol=0, atol=1e-12)


def test_bad_files_are_refused_naming_the_field(fitted, tmp_path):
    from eval.compare import load_policy
    from impedance_envs._cli import UsageError

    d = json.loads(fitted.read_text())
    for change, match in (({"kind": "other"}, "kind must be 'hold_lookup'"), ({"format": 9}, "format must be 1"),
                          ({"env": "impedance_envs/GripperPosition-v0"}, "env must be")):
        p = tmp_path / "bad.json"
        p.write_text(json.dumps({**d, **change}))
        with pytest.raises(ValueError, match=match):
            hl.load_fitted(p)
        with pytest.raises(UsageError, match="--policies"):
            load_policy(str(p), hl.ENV, {})
    p.write_text(json.dumps({k: v for k, v in d.items() if k != "mlp"}))
    with pytest.raises(ValueError, match="missing field 'mlp'"):
        hl.load_fitted(p)
    for second, match in (({"delay": 0, "window": 4, "mlp": d["mlp"]}, "second.delay must be an integer >= 1"),
                          ({"delay": 2, "window": 2.5, "mlp": d["mlp"]}, "second.window must be an integer"),
                          ({"delay": 1, "window": 99, "mlp": d["mlp"]}, "second.window .99. must be <="),
                          ({"delay": 10, "window": 4}, "missing field 'second.mlp'")):
        p.write_text(json.dumps({**d, "second": second}))
        with pytest.raises(ValueError, match=match):
            hl.load_fitted(p)
    with pytest.raises(ValueError, match="plays one env"):
        hl.HoldLookupPolicy(fitted).predict(np.zeros((2, 20), dtype=np.float32))


def test_robust_choice_takes_the_action_best_on_the_neighbours():
    """A hand-made table of three objects (rows: an object's neighbours and its cost with their hold actions):
    object 2's action has the least mean cost over the three; one whose row misses it from more than half of
    them is not a candidate; with no candidate the nearest wins; rule wide looks beyond the nearest."""
    nbr = np.array([[0, 1, 2], [1, 0, 2], [2, 1, 0]])
    cost = np.array([[3.0, 2.0, 1.0], [3.0, 3.0, 1.5], [1.0, 0.5, 4.0]])
    # mean over i of cost(i, j): j=0: (3 + 3 + 4)/3, j=1: (2 + 3 + 0.5)/3, j=2: (1 + 1.5 + 1)/3
    assert hl.robust_choice(np.array([0, 1, 2]), nbr, cost) == 2
    assert hl.robust_choice(np.array([1, 0]), nbr, cost) == 1  # j=1: (2 + 3)/2 against j=0: (3 + 3)/2
    sparse = np.array([[0, 9, 9], [1, 9, 9], [2, 9, 9]])  # each row holds its own action only: 1 of 3 < half
    assert hl.robust_choice(np.array([2, 0, 1]), sparse, cost) == 2
    never = np.where(np.arange(3) == 2, np.nan, cost)  # NaN (never held) is not counted: j=2 then has 1 of 3
    assert hl.robust_choice(np.array([0, 1, 2]), nbr, never) == 1  # j=1: (2 + 3 + 0.5)/3 against j=0: (3 + 3)/2
    # rule wide: object 2 is no neighbour of the estimate, but its action is in the rows of both and does best on
    # them, (1 + 1.5)/2; without a cost on every one of them it is no candidate
    assert hl.robust_choice(np.array([1, 0]), nbr, cost, wide=True) == 2
    gap = cost.copy()
    gap[1, 2] = np.nan
    assert hl.robust_choice(np.array([1, 0]), nbr, gap, wide=True) == 1


@pytest.fixture(scope="module")
def fitted_robust(tmp_path_factory):
    """The same 24 objects with the robust rule and a cost table of 4 neighbours each."""
    return _fit_24(tmp_path_factory, rule="robust", m=4)


def test_the_cost_table_is_the_single_env_episode_with_the_neighbours_hold(fitted_robust):
    """An entry of the cost table recomputed in a plain single env, step by step: the object's approach action
    until the policy's step on its own approach trace, its neighbour's hold action from then on."""
    from impedance_envs.registry import composite_score

    path, objs = fitted_robust
    d = json.loads(path.read_text())
    nbr, cost = np.asarray(d["table"]["neighbours"]), np.array(d["table"]["costs"], dtype=float)
    assert nbr.shape == (24, 4) and np.all(nbr[:, 0] == np.arange(24))
    i, r = next((i, r) for i in range(24) for r in (3, 2, 1) if np.isfinite(cost[i, r]) and nbr[i, r] != i)
    a1 = np.asarray(objs[i]["schedule"]["action1"], dtype=np.float32)
    a2 = np.asarray(objs[nbr[i, r]]["schedule"]["action2"], dtype=np.float32)
    env = gym.make(hl.ENV)
    obs, _ = env.reset(seed=objs[i]["seed"])
    trace, step, done = [obs], 0, False
    while not done:
        obs, _, term, trunc, info = env.step(a1)
        trace.append(obs)
        done = term or trunc
    start = hl.policy_step(np.stack(trace), d["detector"]["threshold"], d["window"])
    assert start is not None and start > hl.DETECT_FROM
    env.reset(seed=objs[i]["seed"])
    done = False
    while not done:
        _, _, term, trunc, info = env.step(a2 if step >= start else a1)
        step += 1
        done = term or trunc
    m = {k: float(v) for k, v in info["metrics"].items()}
    assert cost[i, r] == pytest.approx(composite_score(hl.ENV, m), abs=1e-12)


def test_the_robust_hold_is_the_choice_among_the_nearest_and_files_are_checked(fitted_robust, tmp_path):
    path, _ = fitted_robust
    policy = hl.HoldLookupPolicy(path)
    d = policy.d
    trace, actions, _ = _play(policy, 12_600_000)
    c = hl.detected_step(trace, d["detector"]["threshold"])
    start = c + 1 + d["window"]
    est = hl.mlp_predict(d["mlp"], hl.window_features(trace, c, d["window"], policy.period, policy.force_per_amp))[0]
    near = np.argsort(np.linalg.norm(np.asarray(d["table"]["keys"]) - est, axis=1), kind="stable")[:d["k"]]
    j = hl.robust_choice(near, np.asarray(d["table"]["neighbours"]), np.array(d["table"]["costs"], dtype=float))
    hold = np.asarray(d["table"]["holds"][j], dtype=np.float32)
    np.testing.assert_array_equal(actions[start:], np.tile(hold, (len(actions) - start, 1)))
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({**d, "rule": "median"}))
    with pytest.raises(ValueError, match="rule must be one of"):
        hl.load_fitted(p)
    p.write_text(json.dumps({**d, "table": {**d["table"], "costs": d["table"]["costs"][:3]}}))
    with pytest.raises(ValueError, match="table.costs must be"):
        hl.load_fitted(p)


def test_second_look_up_replays_the_fits_samples(tmp_path_factory):
    """``second_delay``: the hold changes once, ``delay`` steps after the switch, to the table's hold for the second
    MLP's estimate; the features the policy builds then from its own single-env episode equal the fit's sample of
    that object (made from batched episodes played the same way), and the first stage is the fit's without it."""
    base_path, _ = _fit_24(tmp_path_factory, k=1)  # k = 1: the nearest object, so a new estimate moves it
    path, _ = _fit_24(tmp_path_factory, k=1, second_delay=10, second_window=4)
    d, base = json.loads(path.read_text()), json.loads(base_path.read_text())
    assert d["second"]["delay"] == 10 and d["second"]["window"] == 4
    assert all(d[k] == base[k] for k in base if k != "training")
    policy = hl.HoldLookupPolicy(path)
    seeds = list(range(12_600_000, 12_600_006))  # new objects (a training object's nearest is itself, both times)
    x2, used = hl.second_samples(seeds, hl.approach_actions(seeds), base, 10, 4, policy.period, policy.force_per_amp)
    changed = 0
    for o, seed in enumerate(seeds):
        trace, actions, _ = _play(policy, seed)
        s, delay = policy.switch, 10
        if s is None:
            assert o not in used
            continue
        first_hold = hl.lookup_hold(policy.table, hl.mlp_predict(d["mlp"], policy.q1)[0], d["k"], "mean")
        q2 = hl.second_features(trace, s, policy.q1, delay, 4, policy.force_per_amp, policy.detected - 1)
        second_hold = hl.lookup_hold(policy.table, hl.mlp_predict(d["second"]["mlp"], q2)[0], d["k"], "mean")
        np.testing.assert_array_equal(actions[s:s + delay], np.tile(first_hold.astype(np.float32), (delay, 1)))
        np.testing.assert_array_equal(actions[s + delay:], np.tile(second_hold.astype(np.float32),
                                                                  (len(actions) - s - delay, 1)))
        np.testing.assert_array_equal(x2[used.index(o)], q2)
        changed += not np.array_equal(first_hold, second_hold)
    assert len(used) >= 4 and changed >= 1
