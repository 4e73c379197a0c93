"""Training on the batched gripper env with the single env's wrappers, residual learning from the tuned
baseline, and the held-out learning curve: each equals what it claims to equal."""

from __future__ import annotations

import numpy as np
import torch as th
import pytest

import impedance_envs  # noqa: F401
from agents.wrappers import VecForceBandBonus, VecObservationHistory
from train.envs import make_vec_env

GRASP = "impedance_envs/GripperGrasp-v0"
SHORT = {"duration": 0.03}  # 30-step episodes: several auto-resets in a short test


def _rollout(venv, actions):
    venv.seed(11)
    obs = [venv.reset()]
    rewards, dones, infos = [], [], []
    for a in actions:
        o, r, d, i = venv.step(a)
        obs.append(o), rewards.append(r), dones.append(d), infos.append(i)
    return np.array(obs), np.array(rewards), np.array(dones), infos


@pytest.mark.parametrize("wrappers", [
    [{"force_band_bonus": {"band": 0.5, "weight": 2.0}}],
    [{"history": {"length": 3}}, {"composite_penalty": {"weight": 0.5}},
     {"force_band_bonus": {"band": 0.05, "weight": 0.5}}],
    [{"observation_subset": {"keep": ["target_force", "time", 0]}}, {"force_band_bonus": {"band": 0.5, "weight": 1.0}}],
    [{"metric_hinge": {"metric": "grip_force_error", "above": 1.0, "weight": 2.0, "cap": 3.0}},
     {"force_band_bonus": {"band": 0.5, "weight": 1.0}}],
])
def test_batched_wrappers_equal_the_single_env_wrappers(wrappers):
    """Batched env + VecEnv wrappers == DummyVecEnv of wrapped single envs, bit for bit: observations (with
    history), shaped rewards, dones, the bonus term and the stacked terminal observations."""
    rng = np.random.default_rng(0)
    n, steps = 3, 75
    actions = rng.uniform(-0.3, 0.3, size=(steps, n, 5)).astype(np.float32)
    batched = make_vec_env(GRASP, n, 11, SHORT, wrappers, "batched")
    single = make_vec_env(GRASP, n, 11, SHORT, wrappers, "dummy")
    inner = batched.venv
    kinds = set()
    while hasattr(inner, "venv"):
        kinds.add(type(inner))
        inner = inner.venv
    assert VecForceBandBonus in kinds and (VecObservationHistory in kinds) == (len(wrappers) == 3)
    ob, rb, db, ib = _rollout(batched, actions)
    os_, rs, ds, is_ = _rollout(single, actions)
    assert np.array_equal(ob, os_) and np.array_equal(db, ds)
    if "observation_subset" in wrappers[0]:  # target force (constant per episode), time, left finger position
        full, *_ = _rollout(make_vec_env(GRASP, n, 11, SHORT, None, "batched"), actions)
        assert ob.shape == (steps + 1, n, 3) and np.array_equal(ob, full[:, :, [18, 19, 0]])
        assert np.all(ob[0, :, 1] == 0.0) and np.all((ob[1:, :, 1] == 0.0) == db)  # time restarts at resets
    assert np.array_equal(rb, rs)
    bonus = np.array([[i["reward_band"] for i in step] for step in ib])
    assert np.array_equal(bonus, np.array([[i["reward_band"] for i in step] for step in is_]))
    weight = wrappers[-1]["force_band_bonus"]["weight"]
    assert set(np.unique(bonus)) <= {0.0, weight} and bonus.sum() > 0  # the bonus was paid, and only its weight
    assert db.sum() == 2 * n  # two episode ends per env (30-step episodes, 75 steps)
    for t, k in zip(*np.nonzero(db), strict=True):
        assert np.array_equal(ib[t][k]["terminal_observation"], is_[t][k]["terminal_observation"])
        if len(wrappers) == 3:  # -0.5 x the episode's composite score, on its last step only
            from eval.compare import composite_score

            expected = -0.5 * composite_score(GRASP, {m: float(v) for m, v in is_[t][k]["metrics"].items()})
            assert ib[t][k]["reward_composite"] == is_[t][k]["reward_composite"] == expected < -1.0
        if "metric_hinge" in wrappers[0]:  # -2 x min(max(grip force error - 1 N, 0), 3 N), on the last step only
            err = float(is_[t][k]["metrics"]["grip_force_error"])
            expected = -2.0 * min(max(err - 1.0, 0.0), 3.0)
            assert ib[t][k]["reward_hinge"] == is_[t][k]["reward_hinge"] == expected
    if "metric_hinge" in wrappers[0]:
        hinge = np.array([[i["reward_hinge"] for i in step] for step in ib])
        assert np.all(hinge[~db] == 0.0) and np.all(hinge[db] < 0.0)  # paid at episode ends, and it bit
        assert {m: float(v) for m, v in ib[t][k]["metrics"].items()} == {
            m: float(v) for m, v in is_[t][k]["metrics"].items()}


def test_metric_hinge_names_the_bad_field():
    for kwargs, err, match in (({"metric": "grip_force_eror", "above": 1.0}, KeyError, "no 'grip_force_eror'"),
                               ({"metric": "grip_force_error", "above": 1.0, "weight": -1}, ValueError, "weight"),
                               ({"metric": "grip_force_error", "above": float("nan")}, ValueError, "above"),
                               ({"metric": "grip_force_error", "above": 0.0}, ValueError, "cap")):
        for kind in ("batched", "dummy"):
            venv = None
            with pytest.raises(err, match=match):
                venv = make_vec_env(GRASP, 2, 0, SHORT, [{"metric_hinge": kwargs}], kind)
                venv.reset()
                for _ in range(31):  # the metric is read at the episode's end
                    venv.step(np.zeros((2, 5), np.float32))
            if venv is not None:
                venv.close()


def test_observation_subset_names_the_bad_entry():
    for keep, match in ((["target_forc"], "unknown observation name 'target_forc'"), ([20], "index 20 outside"),
                        (["time", 19], "names an entry twice"), ("time", "non-empty list")):
        for kind in ("batched", "dummy"):
            with pytest.raises(ValueError, match=match):
                make_vec_env(GRASP, 2, 0, None, [{"observation_subset": {"keep": keep}}], kind)


def test_observation_subset_offset_centres_the_kept_entries():
    """``offset``: the kept entries minus the offset, batched == single bit for bit (terminal observations too),
    and the Box bounds moved with them; a wrong offset names the field."""
    rng = np.random.default_rng(1)
    actions = rng.uniform(-0.3, 0.3, size=(40, 2, 5)).astype(np.float32)
    keep, offset = ["target_force", "time"], [0.55, 0.5]
    wrappers = [{"observation_subset": {"keep": keep, "offset": offset}}]
    plain = _rollout(make_vec_env(GRASP, 2, 11, SHORT, [{"observation_subset": {"keep": keep}}], "batched"), actions)
    runs = [_rollout(make_vec_env(GRASP, 2, 11, SHORT, wrappers, kind), actions) for kind in ("batched", "dummy")]
    for (ob, _, db, ib), venv_kind in zip(runs, ("batched", "dummy"), strict=True):
        assert np.array_equal(ob, plain[0] - np.float32(offset)), venv_kind
        ends = list(zip(*np.nonzero(db), strict=True))
        assert len(ends) == 2
        for t, k in ends:
            assert np.array_equal(ib[t][k]["terminal_observation"],
                                  plain[3][t][k]["terminal_observation"] - np.float32(offset))
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][0][0, 0, 1] == np.float32(-0.5)  # time 0 - 0.5
    space = make_vec_env(GRASP, 2, 0, None, wrappers, "batched").observation_space
    assert space.shape == (2,) and np.all(np.isinf(space.low))  # unbounded entries stay unbounded
    for bad, match in (([0.5], "offset must be a list of 2 numbers"), (["x", 1.0], "offset must hold numbers"),
                       ([float("nan"), 0.0], "offset must be finite"), (0.5, "offset must be a list")):
        for kind in ("batched", "dummy"):
            with pytest.raises(ValueError, match=match):
                make_vec_env(GRASP, 2, 0, None, [{"observation_subset": {"keep": keep, "offset": bad}}], kind)


def test_force_band_bonus_refuses_what_it_cannot_measure():
    with pytest.raises(ValueError, match="band"):
        make_vec_env(GRASP, 2, 0, None, [{"force_band_bonus": {"band": 2.5}}], "batched")
    with pytest.raises(ValueError, match="weight must be > 0"):
        make_vec_env(GRASP, 2, 0, {"reward_weights": {"force": 0.0}}, [{"force_band_bonus": {}}], "batched")
    with pytest.raises(ValueError, match="first reward term is 'force'"):
        make_vec_env("impedance_envs/GripperPosition-v0", 2, 0, None, [{"force_band_bonus": {}}], "dummy")


@pytest.mark.parametrize("algo,extra", [
    ("ppo", ["n_steps=64", "batch_size=64"]), ("sac", ["learning_starts=10", "buffer_size=1000"]),
    ("ars", []), ("ars", ["policy_kwargs={with_bias: true, squash_output: true}"])])
def test_init_action_tuned_makes_the_first_policy_the_tuned_baseline(tmp_path, algo, extra):
    """``init_action: tuned``: the untrained model's deterministic action is the shipped tuned action on any
    observation (PPO and ARS's clipped linear output exactly in float32; SAC and ARS's squashed output through
    atanh/tanh, to 1e-6, with 0.996 inside the squash limit); ARS's search point is that policy."""
    import torch

    from impedance_envs.baselines.tuned import tuned_values
    from train.train import build_model, parse_args, resolve_config

    config = resolve_config(parse_args(["--env", GRASP, "--algo", algo, "--hp", "init_action=tuned", "n_envs=2",
                                        *extra])[0])
    assert config["hyperparams"]["init_action"] == "tuned"  # saved in config.yaml
    model = build_model(config, tmp_path)
    tuned = np.asarray(tuned_values(GRASP)["action"], dtype=np.float32)
    obs = np.random.default_rng(1).normal(size=(16, model.observation_space.shape[0])).astype(np.float32) * 3
    action, _ = model.predict(obs, deterministic=True)
    if algo == "ppo" or (algo == "ars" and not extra):
        assert np.array_equal(action, np.broadcast_to(tuned, action.shape))
    else:
        assert action == pytest.approx(np.broadcast_to(tuned, action.shape), abs=1e-6)
    if algo == "ars":  # ARS perturbs its weight vector, which must be the policy just set (not the zero policy)
        assert torch.equal(model.weights, torch.nn.utils.parameters_to_vector(model.policy.parameters()))
        assert model.n_eval_episodes == 2  # default: one episode per env, one batched pass per candidate


def test_init_action_refuses_an_ars_policy_without_bias(tmp_path):
    from train.train import build_model, parse_args, resolve_config

    config = resolve_config(parse_args(["--env", GRASP, "--algo", "ars", "--hp", "init_action=tuned", "n_envs=2",
                                        "policy_kwargs={with_bias: false}"])[0])
    with pytest.raises(ValueError, match="with_bias: true"):
        build_model(config, tmp_path)


@pytest.mark.parametrize("common", [True, False])
def test_ars_common_objects_score_both_candidates_of_a_direction_on_the_same_objects(tmp_path, common):
    """With zero parameter noise every candidate is the same policy: with ``common_objects`` the +d and -d
    candidates of a direction then return exactly the same (same objects), and different directions meet
    different objects; without it (sb3_contrib's behaviour) every candidate meets new objects."""
    from train.train import build_model, parse_args, resolve_config

    config = resolve_config(parse_args(["--env", GRASP, "--algo", "ars", "--hp", "init_action=tuned", "n_envs=2",
                                        "n_delta=3", f"common_objects={str(common).lower()}",
                                        "env_kwargs={duration: 0.05}"])[0])
    model = build_model(config, tmp_path)
    _, callback = model._setup_learn(600, None)  # what learn() sets up before its first update
    returns = model.evaluate_candidates(model.weights.repeat(6, 1), callback, None).numpy()
    plus, minus = returns[:3], returns[3:]
    assert np.all(np.isfinite(returns)) and len(set(returns.tolist())) >= (3 if common else 6)
    assert np.array_equal(plus, minus) == common
    assert model.num_timesteps == 6 * 2 * 50  # 6 candidates x 2 envs x 50-step episodes


@pytest.mark.parametrize("common", [True, False])
def test_cmaes_common_objects_score_every_candidate_of_a_generation_on_the_same_objects(tmp_path, common):
    """Every candidate the same policy: with ``common_objects`` all of a generation's candidates return exactly
    the same (same objects); without, each meets new objects."""
    from train.train import build_model, parse_args, resolve_config

    config = resolve_config(parse_args(["--env", GRASP, "--algo", "cmaes", "--hp", "init_action=tuned", "n_envs=2",
                                        "popsize=4", f"common_objects={str(common).lower()}",
                                        "env_kwargs={duration: 0.05}"])[0])
    model = build_model(config, tmp_path)
    _, callback = model._setup_learn(400, None)
    model.pop_size = 4
    returns = model.evaluate_candidates(model.weights.repeat(4, 1), callback, None).numpy()
    assert np.all(np.isfinite(returns)) and (len(set(returns.tolist())) == 1) == common
    assert model.num_timesteps == 4 * 2 * 50
    if common:  # the next generation meets new objects, unless fixed_objects
        again = model.evaluate_candidates(model.weights.repeat(4, 1), callback, None).numpy()
        assert again[0] != returns[0]
        model.fixed_objects = True
        first = model.evaluate_candidates(model.weights.repeat(4, 1), callback, None).numpy()
        second = model.evaluate_candidates(model.weights.repeat(4, 1), callback, None).numpy()
        assert np.array_equal(first, second) and first[0] != again[0]


def test_cmaes_fixed_objects_as_reset_seeds_plays_each_envs_chosen_object(tmp_path):
    """``fixed_objects`` as a list of reset seeds: env i plays the object of seed s_i in every generation, so a
    candidate's score is the sum of single-env episodes reset with those seeds (one 50-step episode each)."""
    import gymnasium as gym

    from impedance_envs.baselines.tuned import TunedFixedBaseline
    from train.train import build_model, parse_args, resolve_config

    seeds = [7, 1_000_003]
    config = resolve_config(parse_args(["--env", GRASP, "--algo", "cmaes", "--hp", "init_action=tuned", "n_envs=2",
                                        "popsize=4", f"fixed_objects={seeds}", "env_kwargs={duration: 0.05}"])[0])
    model = build_model(config, tmp_path)
    _, callback = model._setup_learn(400, None)
    model.pop_size = 2
    first, second = (model.evaluate_candidates(model.weights.repeat(2, 1), callback, None).numpy() for _ in "12")
    expected = 0.0
    for s in seeds:  # the same objects one at a time, tuned's constant action
        env = gym.make(GRASP, duration=0.05)
        obs, _ = env.reset(seed=s)
        action, done = TunedFixedBaseline(env).predict(obs)[0], False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(action)
            expected += float(np.float32(reward))
            done = terminated or truncated
        env.close()
    assert np.array_equal(first, second) and first[0] == first[1]
    assert first[0] == pytest.approx(expected, rel=1e-6, abs=1e-6)
    assert model.num_timesteps == 2 * 2 * 2 * 50


def test_init_parameters_start_the_search_at_the_given_policy(tmp_path):
    """``init_parameters``: the CMA-ES search point and the policy are the given vector (a linear policy
    without bias on one observation: action = W x o); a wrong length, another algorithm or both starts at once
    are refused, naming the key."""
    from train.train import build_model, parse_args, resolve_config

    w = [0.1, -0.2, 0.3, -0.4, 0.5]
    hp = ["n_envs=2", "init_action=null", "policy_kwargs={with_bias: false}", "env_kwargs={duration: 0.05}",
          "wrappers=[{observation_subset: {keep: [8]}}]"]
    config = resolve_config(parse_args(["--env", GRASP, "--algo", "cmaes", "--hp", *hp, f"init_parameters={w}"])[0])
    model = build_model(config, tmp_path / "ok")
    assert np.allclose(model.weights.numpy(), w) and model.weights.dtype == th.float32
    obs = np.array([[0.5], [-1.0]], np.float32)
    action, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(action, np.clip(obs * np.array(w, np.float32), -1, 1), rtol=1e-6)
    for algo, extra, match in (("cmaes", [f"init_parameters={w[:4]}"], "expected a list of 5 finite numbers"),
                               ("cmaes", [f"init_parameters={w}", "init_action=tuned"], "both set a start"),
                               ("ppo", ["init_parameters=[0.0]"], "only for ars and cmaes")):
        args = ["--env", GRASP, "--algo", algo, "--hp", *(hp if algo == "cmaes" else hp[:1]), *extra]
        with pytest.raises(ValueError, match=match):
            build_model(resolve_config(parse_args(args)[0]), tmp_path / algo)


def test_cmaes_elitist_keeps_the_best_candidate_scored_on_the_fixed_objects(tmp_path):
    """``elitist``: after each generation the policy is the best candidate scored so far (its return is the
    best of every generation's returns); without it, the distribution mean."""
    from train.train import build_model, parse_args, resolve_config

    hp = ["init_action=tuned", "n_envs=2", "popsize=4", "sigma0=0.3", "fixed_objects=true",
          "env_kwargs={duration: 0.05}"]
    for elitist in (True, False):
        config = resolve_config(parse_args(["--env", GRASP, "--algo", "cmaes", "--seed", "3", "--hp", *hp,
                                            f"elitist={str(elitist).lower()}"])[0])
        model = build_model(config, tmp_path / str(elitist))
        model.learn(3 * 4 * 2 * 50)  # three generations
        assert model._n_updates == 3 and np.isfinite(model.best_return)
        weights = model.weights.double().numpy()
        if elitist:
            assert np.array_equal(weights, model.best_x.astype(np.float32).astype(float))
            # the kept candidate scores its recorded return again (the objects are fixed)
            _, callback = model._setup_learn(100, None, reset_num_timesteps=False)
            model.pop_size = 1
            again = model.evaluate_candidates(model.weights[None], callback, None).numpy()
            assert again[0] == pytest.approx(model.best_return, rel=1e-5)
        else:
            assert np.allclose(weights, model.es.mean, atol=1e-6) and not np.allclose(weights, model.best_x)


def test_cmaes_elitist_scores_the_start_point_so_it_never_ends_worse_than_it(tmp_path):
    """A first generation drawn far from the tuned start (sigma0 3: gains at the ends of their ranges) is worse
    than the start on the fixed objects; elitist keeps the start, whose return it measured with that
    generation (one extra candidate: 5 x 2 whole 500-step episodes)."""
    from train.train import build_model, parse_args, resolve_config

    config = resolve_config(parse_args(["--env", GRASP, "--algo", "cmaes", "--seed", "3", "--hp", "init_action=tuned",
                                        "n_envs=2", "popsize=4", "sigma0=3.0", "fixed_objects=true",
                                        "elitist=true"])[0])
    model = build_model(config, tmp_path)
    start = model.weights.clone()
    model.learn(4 * 2 * 500)
    assert model._n_updates == 1 and model.num_timesteps == 5 * 2 * 500
    assert th.equal(model.weights, start)
    _, callback = model._setup_learn(100, None, reset_num_timesteps=False)
    model.pop_size = 1
    again = model.evaluate_candidates(start[None], callback, None).numpy()
    assert again[0] == pytest.approx(model.best_return, rel=1e-6)


def test_cmaes_fresh_noise_meets_the_fixed_objects_under_new_noise_each_generation(tmp_path):
    """``fresh_noise`` on the noisy GripperPosition-v0: a generation's candidates share one noise realization
    (the same policy returns exactly the same), the next generation meets the same objects under other noise
    (returns differ, by less than between objects: 1e-3 of the return here), and the elitist kept candidate is
    re-scored each generation (one extra candidate's episodes every generation, not only the first)."""
    from train.train import build_model, parse_args, resolve_config

    hp = ["init_action=tuned", "n_envs=3", "popsize=4", "fixed_objects=true", "elitist=true", "fresh_noise=true",
          "env_kwargs={duration: 0.03}"]
    config = resolve_config(parse_args(["--env", "impedance_envs/GripperPosition-v0", "--algo", "cmaes", "--seed",
                                        "3", "--hp", *hp])[0])
    model = build_model(config, tmp_path)
    _, callback = model._setup_learn(100, None)
    model.pop_size = 4
    first, second = (model.evaluate_candidates(model.weights.repeat(4, 1), callback, None).numpy() for _ in "12")
    assert len(set(first.tolist())) == 1 and len(set(second.tolist())) == 1
    assert first[0] != second[0] and abs(first[0] - second[0]) < 1e-3 * abs(first[0])
    model = build_model(config, tmp_path / "learn")
    model.learn(3 * 5 * 3 * 30)  # three generations of 4 candidates + the kept one, 3 envs x 30 steps
    assert model._n_updates == 3 and model.num_timesteps == 3 * 5 * 3 * 30
    assert np.array_equal(model.weights.double().numpy(), model.best_x.astype(np.float32).astype(float))


def test_init_action_refuses_another_action_parametrization(capsys):
    from train.train import main

    with pytest.raises(SystemExit) as exc:
        main(["--env", GRASP, "--algo", "ppo", "--run-dir", "/nonexistent/never", "--hp", "init_action=tuned",
              "env_kwargs={action_mode: absolute}"])
    assert exc.value.code == 2 and "action_mode='absolute'" in capsys.readouterr().err


def test_learning_curve_starts_at_the_tuned_baseline_score(tmp_path):
    """The first curve row (step 0, before any update) of an ``init_action: tuned`` run scores the tuned
    baseline's mean composite on the same objects, as eval.tune's batched rollout measures it."""
    from eval.tune import evaluate
    from impedance_envs.baselines.tuned import tuned_values
    from train.curve import read_curve
    from train.train import parse_args, train

    argv = ["--env", GRASP, "--algo", "ppo", "--run-dir", str(tmp_path / "run"), "--total-timesteps", "256",
            "--no-progress-bar", "--curve-freq", "256", "--curve-objects", "3", "--curve-seed", "2000000",
            "--hp", "n_envs=2", "n_steps=128", "batch_size=128", "n_epochs=1", "init_action=tuned"]
    train(*parse_args(argv))
    curve = read_curve(tmp_path / "run" / "curve.csv")
    assert curve["step"].tolist() == [0, 256]
    tuned = tuned_values(GRASP)["action"]
    ref = evaluate(GRASP, [({"kind": "constant", "action": tuned}, 2_000_000 + k) for k in range(3)])
    assert curve["composite"][0] == pytest.approx(np.mean([m["composite"] for m in ref]), rel=1e-12)
    assert np.isfinite(curve["composite"][1])


def test_sweep_scores_trials_by_the_held_out_composite(tmp_path):
    """``train.sweep --score composite --space <file>``: the trial's value is minus the mean composite of its
    final model on the held-out objects (frozen statistics), the same number ``HeldoutScorer`` gives."""
    optuna = pytest.importorskip("optuna", reason='train.sweep needs optuna: pip install -e ".[sweep]"')
    import pickle

    from stable_baselines3 import PPO

    from train.curve import HeldoutScorer
    from train.sweep import main

    space = tmp_path / "space.yml"
    space.write_text("ppo:\n  learning_rate: {low: 1.0e-4, high: 1.0e-3, log: true}\n")
    storage = f"sqlite:///{tmp_path / 'sweep.db'}"
    main(["--env", GRASP, "--algo", "ppo", "--total-timesteps", "128", "--storage", storage, "--study", "c",
          "--sweep-dir", str(tmp_path / "trials"), "--n-trials", "1", "--score", "composite", "--space", str(space),
          "--eval-episodes", "2", "--eval-seed", "2000000", "--train-args", "--n-envs", "2", "--hp", "n_steps=64",
          "batch_size=64", "n_epochs=1", "init_action=tuned"])
    (trial,) = optuna.load_study(study_name="c", storage=storage).trials
    assert set(trial.params) == {"learning_rate"}
    run = tmp_path / "trials" / "trial_0000"
    vecnorm = pickle.loads((run / "final_vecnormalize.pkl").read_bytes())
    scorer = HeldoutScorer(GRASP, None, None, 2, 2_000_000)
    expected = scorer.score(PPO.load(run / "final.zip", device="cpu"), vecnorm)["composite"]
    assert trial.value == -expected and 0 < expected < 30


def test_observation_peak_is_the_running_peak_of_the_summed_entries():
    """``observation_peak``: the env's entries, then per group max over the episode so far of |sum of the group|
    (computed here from the plain observations), restarting at every reset (auto-resets and the finished
    episode's terminal observation too); batched == single bit for bit; bad groups name the field."""
    rng = np.random.default_rng(2)
    actions = rng.uniform(-1.0, 1.0, size=(70, 2, 5)).astype(np.float32)
    sums = [["vest1", "aest1"], [6]]  # entries 2 + 4, 6 (Grasp closes symmetrically: vest1 + vest2 = 0)
    wrappers = [{"observation_peak": {"sums": sums, "scale": [0.5, 1.0]}}]
    plain = _rollout(make_vec_env(GRASP, 2, 11, SHORT, None, "batched"), actions)
    runs = [_rollout(make_vec_env(GRASP, 2, 11, SHORT, wrappers, kind), actions) for kind in ("batched", "dummy")]
    po, _, pd, pi = plain
    expected = np.zeros(po.shape[:2] + (2,), np.float32)
    for k in range(2):
        peak = None
        for t in range(len(po)):
            cur = np.abs(np.array([po[t, k, 2] + po[t, k, 4], po[t, k, 6]], np.float32)) / np.float32([0.5, 1.0])
            if t > 0 and pd[t - 1, k]:  # the terminal observation closes the old episode, then a new one starts
                last = pi[t - 1][k]["terminal_observation"]
                term = np.maximum(peak, np.abs(np.array([last[2] + last[4], last[6]], np.float32))
                                  / np.float32([0.5, 1.0]))
                for _, _, _, ib in runs:
                    assert np.array_equal(ib[t - 1][k]["terminal_observation"], np.concatenate([last, term]))
                peak = None
            peak = cur if peak is None else np.maximum(peak, cur)
            expected[t, k] = peak
    for ob, _, db, _ in runs:
        assert np.array_equal(ob[..., :20], po) and np.array_equal(ob[..., 20:], expected) and np.array_equal(db, pd)
    assert pd.sum() == 4 and pd[29, 0] and np.all(np.diff(expected[:30, 0, 0]) >= 0)  # 30-step episodes
    assert expected[29, 0, 0] > expected[0, 0, 0] and expected[30, 0, 0] < expected[29, 0, 0]  # restarted at reset
    space = make_vec_env(GRASP, 2, 0, None, wrappers, "batched").observation_space
    assert space.shape == (22,) and np.all(space.low[20:] == 0) and np.all(np.isinf(space.high[20:]))
    for bad, match in (([], "sums must be a non-empty list"), ([[]], "sums must be"), ([["vest3"]], "observation_peak: "
                       "unknown observation name 'vest3'"), ([[2, 2]], "observation_peak: .* names an entry twice"),
                       ([[25]], "observation_peak: index 25 outside")):
        for kind in ("batched", "dummy"):
            with pytest.raises(ValueError, match=match):
                make_vec_env(GRASP, 2, 0, None, [{"observation_peak": {"sums": bad}}], kind)
    for bad, match in (([1.0], "scale must be a list of 2 numbers"), (["x", 1.0], "scale must hold numbers"),
                       ([0.0, 1.0], "scale must be finite and > 0"), ([1.0, float("inf")], "finite and > 0")):
        for kind in ("batched", "dummy"):
            with pytest.raises(ValueError, match=match):
                make_vec_env(GRASP, 2, 0, None, [{"observation_peak": {"sums": sums, "scale": bad}}], kind)


def test_observation_peak_divides_by_an_entry_and_caps():
    """``observation_peak`` with ``over``, ``above`` and ``clip``: per group min(max(P - above, 0), clip), P the
    max over the episode so far of |sum| / scale / |over entry|, computed here from the plain observations;
    batched == single bit for bit; the floor and the cap both bite in this rollout (so the test can fail) and the
    cap is the space's bound; bad over/above/clip and a zero divisor name the field."""
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1.0, 1.0, size=(70, 2, 5)).astype(np.float32)
    peak_cfg = {"sums": [["ia1", "vest1"], [7]], "scale": [0.5, 1.0], "over": ["target_force", None],
                "above": [0.5, 0.0], "clip": [2.0, None]}
    wrappers = [{"observation_peak": peak_cfg}]
    po, _, pd, pi = _rollout(make_vec_env(GRASP, 2, 11, SHORT, None, "batched"), actions)
    runs = [_rollout(make_vec_env(GRASP, 2, 11, SHORT, wrappers, kind), actions) for kind in ("batched", "dummy")]
    scale = np.float32([0.5, 1.0])

    def ratio(o):
        return np.abs(np.array([o[6] + o[2], o[7]], np.float32)) / scale / np.array([abs(o[18]), 1], np.float32)

    expected = np.zeros(po.shape[:2] + (2,), np.float32)
    for k in range(2):
        peak = None
        for t in range(len(po)):
            if t > 0 and pd[t - 1, k]:
                peak = None
            cur = ratio(po[t, k])
            peak = cur if peak is None else np.maximum(peak, cur)
            expected[t, k] = [min(max(peak[0] - np.float32(0.5), 0), np.float32(2.0)), peak[1]]
    for ob, _, db, _ in runs:
        assert np.array_equal(ob[..., :20], po) and np.array_equal(ob[..., 20:], expected) and np.array_equal(db, pd)
    assert np.any(expected[..., 0] == 2.0) and np.any((expected[..., 0] > 0) & (expected[..., 0] < 2.0))
    assert np.any(expected[..., 0] == 0.0)  # the floor: the peak below 0.5
    space = make_vec_env(GRASP, 2, 0, None, wrappers, "batched").observation_space
    assert space.high[20] == 2.0 and np.isinf(space.high[21]) and np.all(space.low[20:] == 0)
    for bad, match in (({"over": ["target_force"]}, "over must be a list of 2 entries"),
                       ({"over": ["force", None]}, "observation_peak: over: unknown observation name 'force'"),
                       ({"clip": [2.0]}, "clip must be a list of 2 numbers or nulls"),
                       ({"clip": ["x", None]}, "clip must hold numbers or nulls"),
                       ({"clip": [0.0, None]}, "clip must be finite and > 0"),
                       ({"above": [0.5]}, "above must be a list of 2 numbers"),
                       ({"above": [float("nan"), 0.0]}, "above must be finite"),
                       ({"over": ["time", None]}, r"group 0's divisor, observation entry 19 \(over\), is 0")):
        for kind in ("batched", "dummy"):
            with pytest.raises(ValueError, match=match):
                make_vec_env(GRASP, 2, 0, None, [{"observation_peak": {**peak_cfg, **bad}}], kind).reset()


def test_action_offset_plays_residuals_around_the_tuned_action():
    """``action_offset: {action: tuned}``: a zero residual plays the shipped tuned action exactly (the rollout
    equals the plain env's under the tuned action, bit for bit), a residual r plays tuned + r (checked against the
    plain env, so an offset that is not added fails), batched == single; the action space is the env's box less
    the offset (so its low end reaches the box's -1); a wrong action names the field."""
    from impedance_envs.baselines.tuned import tuned_values

    tuned = np.asarray(tuned_values(GRASP)["action"])
    rng = np.random.default_rng(4)
    resid = rng.uniform(-0.5, 0.5, size=(40, 2, 5)).astype(np.float32)
    resid[:10] = 0.0
    wrappers = [{"action_offset": {"action": "tuned"}}]
    played = (resid.astype(np.float64) + tuned).astype(np.float32)
    po, pr, pd, _ = _rollout(make_vec_env(GRASP, 2, 11, SHORT, None, "batched"), played)
    for kind in ("batched", "dummy"):
        venv = make_vec_env(GRASP, 2, 11, SHORT, wrappers, kind)
        assert np.allclose(venv.action_space.low, -1.0 - tuned, atol=1e-6)
        assert np.allclose(venv.action_space.high, 1.0 - tuned, atol=1e-6)
        ob, rb, db, _ = _rollout(venv, resid)
        assert np.array_equal(ob, po) and np.array_equal(rb, pr) and np.array_equal(db, pd)
    zero = _rollout(make_vec_env(GRASP, 2, 11, SHORT, None, "batched"), np.zeros_like(resid))[0]
    assert not np.array_equal(zero, po)  # the offset changes the rollout
    for bad, match in (("x", "action must be 'tuned' or a list"), ([0.0] * 4, "action must be a list of 5 numbers"),
                       ([2.0, 0, 0, 0, 0], "lies outside the action space")):
        for kind in ("batched", "dummy"):
            with pytest.raises(ValueError, match=match):
                make_vec_env(GRASP, 2, 0, None, [{"action_offset": {"action": bad}}], kind)
        with pytest.raises(ValueError, match="action_offset: init_action: tuned: the tuned action of .* action_mode"):
            make_vec_env(GRASP, 2, 0, {"action_mode": "absolute"}, wrappers, kind)


def test_a_run_saves_its_tuned_offset_pinned(monkeypatch):
    """train.train resolves ``action_offset: {action: tuned}`` when the run is configured and saves the numbers:
    an env built from the saved config plays the offset of the tuned file at training time even after the file
    changes (a re-tuned constant does not change a trained agent); where env_kwargs change what an action means,
    the refusal names the wrappers."""
    import impedance_envs.baselines.tuned as tuned_mod
    from impedance_envs._cli import UsageError
    from train.train import parse_args, resolve_config

    tuned = [float(v) for v in tuned_mod.tuned_values(GRASP)["action"]]
    hp = ["wrappers=[{action_offset: {action: tuned}}, {composite_penalty: {weight: 1.0}}]"]
    config = resolve_config(parse_args(["--env", GRASP, "--algo", "cmaes", "--hp", *hp])[0])
    assert config["hyperparams"]["wrappers"] == [{"action_offset": {"action": tuned}},
                                                 {"composite_penalty": {"weight": 1.0}}]
    assert "wrappers[0].action_offset.action: tuned" in config["pinned"][0]
    plain = resolve_config(parse_args(["--env", GRASP, "--algo", "cmaes", "--hp", "wrappers=[action_offset]"])[0])
    assert plain["hyperparams"]["wrappers"] == [{"action_offset": {"action": tuned}}]  # the plain name's default
    real = tuned_mod.tuned_values
    monkeypatch.setattr(tuned_mod, "tuned_values", lambda env_id: {**real(env_id), "action": [0.0] * 5})

    def offset(env):  # the action_offset wrapper's offset, wherever the vectorization put it
        while not hasattr(env, "offset"):
            env = env.envs[0] if hasattr(env, "envs") else getattr(env, "venv", None) or env.env
        return env.offset

    for kind in ("batched", "dummy"):
        venv = make_vec_env(GRASP, 2, 0, None, config["hyperparams"]["wrappers"], kind)
        assert np.array_equal(offset(venv), np.asarray(tuned))
        moved = make_vec_env(GRASP, 2, 0, None, [{"action_offset": {"action": "tuned"}}], kind)
        assert np.array_equal(offset(moved), np.zeros(5))  # unpinned: the file as it is now
    with pytest.raises(UsageError, match="wrappers .*action_offset: init_action: tuned: .*action_mode"):
        resolve_config(parse_args(["--env", GRASP, "--algo", "cmaes", "--hp", *hp,
                                   "env_kwargs={action_mode: absolute}"])[0])


@pytest.mark.parametrize("case", ["position", "grasp"])
def test_observation_settled_latches_once_the_measured_positions_agree(case):
    """``observation_settled``: the env's entries, then 0 until every |measured - reference| <= tolerance on
    ``hold`` consecutive observations since the reset (computed here from the plain observations), then 1 for the
    rest of the episode; it restarts at every reset (auto-resets and the finished episode's terminal observation
    too); batched == single bit for bit. The position case (the tuned move, measured positions against the
    targets) sets the latch in some episodes and not in others; the grasp case (random actions, two estimates
    that cross often) has runs of agreement shorter than ``hold`` that leave it 0, so the count can fail. Bad
    fields are named."""
    from impedance_envs.baselines.tuned import tuned_values

    if case == "position":
        env_id, kwargs, n_obs = "impedance_envs/GripperPosition-v0", {"duration": 0.15}, 21  # settles at ~0.1 s
        actions = np.broadcast_to(np.asarray(tuned_values(env_id)["action"], np.float32), (330, 2, 5)).copy()
        cfg, pairs = {"pairs": [["pos1", "target1"], ["pos2", "target2"]], "tolerance": 0.01, "hold": 4}, [(0, 18),
                                                                                                             (1, 19)]
    else:
        env_id, kwargs, n_obs = GRASP, SHORT, 20
        actions = np.random.default_rng(5).uniform(-1.0, 1.0, size=(70, 2, 5)).astype(np.float32)
        cfg, pairs = {"pairs": [["vest1", "aest1"]], "tolerance": 0.3, "hold": 5}, [(2, 4)]
    tol, hold = cfg["tolerance"], cfg["hold"]
    po, _, pd, pi = _rollout(make_vec_env(env_id, 2, 11, kwargs, None, "batched"), actions)
    runs = [_rollout(make_vec_env(env_id, 2, 11, kwargs, [{"observation_settled": cfg}], kind), actions)
            for kind in ("batched", "dummy")]

    def within(o):
        return all(abs(float(o[m]) - float(o[r])) <= tol for m, r in pairs)

    expected = np.zeros(po.shape[:2] + (1,), np.float32)
    short_runs = 0
    for k in range(2):
        count, latched = 0, False
        for t in range(len(po)):
            if t > 0 and pd[t - 1, k]:
                last = pi[t - 1][k]["terminal_observation"]
                c = count + 1 if within(last) else 0
                term = float(latched or c >= hold)
                for _, _, _, ib in runs:
                    assert np.array_equal(ib[t - 1][k]["terminal_observation"], np.append(last, np.float32(term)))
                count, latched = 0, False
            was = count
            count = count + 1 if within(po[t, k]) else 0
            short_runs += int(0 < was < hold and count == 0 and not latched)
            latched = latched or count >= hold
            expected[t, k] = float(latched)
    for ob, _, db, _ in runs:
        assert np.array_equal(ob[..., :n_obs], po) and np.array_equal(ob[..., n_obs:], expected)
        assert np.array_equal(db, pd)
    assert pd.sum() >= 4
    if case == "position":
        assert expected.any() and not expected.all()
    else:
        assert short_runs > 0
    space = make_vec_env(env_id, 2, 0, None, [{"observation_settled": cfg}], "batched").observation_space
    assert space.shape == (n_obs + 1,) and space.low[n_obs] == 0 and space.high[n_obs] == 1
    for bad, match in (({"pairs": []}, "pairs must be a non-empty list"),
                       ({"pairs": [["pos1"]]}, "pairs must be a non-empty list of \\[measured, reference\\]"),
                       ({"pairs": [["pos3", "target_force"]]}, "observation_settled: unknown observation name 'pos3'"),
                       ({"pairs": [["pos1", "pos1"]]}, "compares an entry with itself"),
                       ({"tolerance": 0.0}, "tolerance must be finite and > 0"),
                       ({"hold": 0}, "hold must be an integer >= 1"), ({"hold": 2.5}, "hold must be an integer")):
        for kind in ("batched", "dummy"):
            with pytest.raises(ValueError, match=match):
                make_vec_env(env_id, 2, 0, None, [{"observation_settled": {**cfg, **bad}}], kind)
