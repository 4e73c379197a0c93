"""agents/: wrappers change what they say and nothing else; a saved or shipped agent acts as the trained model;
the sweep stores its trials in the database and a rerun continues the study."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import impedance_envs  # noqa: F401
from agents.policies import load_agent
from agents.wrappers import ForceBandBonus, ObservationHistory, apply_wrappers
from train.train import parse_args, train

GRASP = "impedance_envs/GripperGrasp-v0"


def test_observation_history_stacks_newest_last():
    env = ObservationHistory(gym.make("Pendulum-v1"), length=3)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (9,) and np.array_equal(obs[:3], obs[6:])
    nxt, *_ = env.step(np.zeros(1, np.float32))
    assert np.array_equal(nxt[:6], obs[3:]) and env.observation_space.contains(nxt)


def test_force_band_bonus_adds_its_term_and_leaves_metrics_alone():
    plain = gym.make(GRASP)
    shaped = apply_wrappers(gym.make(GRASP), [{"force_band_bonus": {"band": 0.5, "weight": 2.0}}])
    assert isinstance(shaped, ForceBandBonus)
    for env in (plain, shaped):
        env.reset(seed=3)
    action = np.zeros(plain.action_space.shape, np.float32)
    bonus_total = 0.0
    while True:
        _, r0, te0, tr0, i0 = plain.step(action)
        _, r1, te1, tr1, i1 = shaped.step(action)
        assert i1["reward_band"] in (0.0, 2.0)
        assert r1 == pytest.approx(r0 + i1["reward_band"])
        bonus_total += i1["reward_band"]
        if te0 or tr0:
            assert te1 == te0 and tr1 == tr0
            break
    assert bonus_total > 0  # the analog baseline does spend time within 50 % of the target
    assert i0["metrics"] == i1["metrics"]


def test_rcc_contact_band_bonus_and_reward_term_weights():
    """On RccContact the band bonus counts the steps whose measured force is within 5 % of the target, and a zero
    weight on ``reward_success`` removes exactly the end-of-episode success penalty; metrics are untouched."""
    env_id = "impedance_envs/RccContact-v0"
    plain = gym.make(env_id)
    shaped = apply_wrappers(gym.make(env_id), [{"force_band_bonus": {"band": 0.05, "weight": 0.01}},
                                               {"reward_terms": {"weights": {"reward_success": 0.0}}}])
    action = np.array([-0.5, -0.6, 0.97], np.float32)
    for seed in (0, 2):  # seed 0 misses success under this constant H, seed 2 meets it
        plain.reset(seed=seed)
        shaped.reset(seed=seed)
        in_band = 0
        while True:
            _, r0, te, tr, i0 = plain.step(action)
            _, r1, _, _, i1 = shaped.step(action)
            ok = abs(i0["contact_force"] - plain.unwrapped.target_force) <= 0.05 * plain.unwrapped.target_force
            in_band += ok
            assert r1 == pytest.approx(r0 + 0.01 * ok - i0["reward_success"])
            if te or tr:
                break
        assert i0["metrics"] == i1["metrics"]
        assert (i0["reward_success"] == 0.0) == i0["metrics"]["success"]
        assert in_band > 0
    with pytest.raises(ValueError, match="weights"):
        apply_wrappers(gym.make(env_id), [{"reward_terms": {"weights": {"success": 0.0}}}])


def test_normal_force_penalty_charges_exactly_the_force_above_its_limit():
    """RccDeburr with a 0.9 N limit (below the ~1 N of the plain edge): the penalty is -weight * min((Fn - limit) /
    limit, 5) / n_steps on the sensor's normal force in every step, and nothing else changes."""
    env_id = "impedance_envs/RccDeburr-v0"
    plain = gym.make(env_id, frame_skip=25)
    shaped = apply_wrappers(gym.make(env_id, frame_skip=25), [{"normal_force_penalty": {"limit": 0.9, "weight": 2.0}}])
    for env in (plain, shaped):
        env.reset(seed=4)
    action = np.array([-0.3, -1.0, 0.95], np.float32)
    charged = 0
    while True:
        _, r0, te, tr, i0 = plain.step(action)
        _, r1, _, _, i1 = shaped.step(action)
        fn = float(plain.unwrapped.sim.force_reading[1])
        expected = -2.0 * min((fn - 0.9) / 0.9, 5.0) / plain.unwrapped.n_steps if fn > 0.9 else 0.0
        assert i1["reward_force_penalty"] == pytest.approx(expected, rel=1e-12, abs=0.0)
        assert r1 == pytest.approx(r0 + expected)
        charged += expected < 0
        if te or tr:
            break
    assert charged > 0 and i0["metrics"] == i1["metrics"]
    with pytest.raises(ValueError, match="limit"):
        apply_wrappers(gym.make(env_id), [{"normal_force_penalty": {"limit": 0.0}}])


def test_seed_report_tables_per_seed_mean_and_verdict():
    """agents.seed_report: headroom (analog - policy) / (analog - oracle) per policy, the mean over the agents, and
    the paired differences and verdict copied from the report."""
    from agents.seed_report import report

    def pol(kind, comp, rms, settle, succ):
        return {"kind": kind, "summary": {"composite": {"mean": comp, "ci95": [comp, comp]},
                                          "success": {"mean": succ, "ci95": [succ, succ]},
                                          "rms_force_error": {"mean": rms, "ci95": [rms, rms]},
                                          "settle_time_capped": {"mean": settle, "ci95": [settle, settle]}}}

    d = {"mean": -0.1, "ci95": [-0.12, -0.08]}
    results = {"env": "impedance_envs/RccContact-v0", "reference": "tuned", "n_episodes": 4, "objects_source": "x",
               "metric_names": ["composite", "success", "rms_force_error", "settle_time_capped"],
               "policies": {"tuned": pol("baseline", 1.8, 0.2, 0.5, 0.2), "analog": pol("baseline", 2.0, 0.2, 0.5, 0.2),
                            "oracle": pol("oracle", 0.4, 0.1, 0.2, 1.0), "s0": pol("agent", 0.8, 0.1, 0.3, 0.8),
                            "s1": pol("agent", 1.2, 0.1, 0.3, 0.6)},
               "paired_vs_reference": {"s0": {"rms_force_error": d, "settle_time_capped": d, "composite": d}},
               "verdict_vs_reference": {"s0": {"beats_reference": True}}}
    text = report(results)
    assert "| s0 | 0.8 [0.8, 0.8] |" in text and "| 0.75 / 1.00 / 0.67 |" in text  # (2 - 0.8) / (2 - 0.4)
    assert "| **mean of the 2 seeds** | 1 | 0.7 | 0.1 | 0.3 | 0.62 / 1.00 / 0.67 |" in text
    assert "| s0 | -0.1 [-0.12, -0.08] | -0.1 [-0.12, -0.08] | -0.1 [-0.12, -0.08] | yes |" in text
    # a start point evaluated beside the seeds keeps its row and leaves the mean
    text = report(results, seeds=["s0"])
    assert "| s1 | 1.2 [1.2, 1.2] |" in text
    assert "| **mean of the 1 seeds** | 0.8 | 0.8 | 0.1 | 0.3 | 0.75 / 1.00 / 0.67 |" in text
    with pytest.raises(ValueError, match="seeds: .*'s9'"):
        report(results, seeds=["s0", "s9"])


def test_learning_curve_scores_every_kept_checkpoint(tmp_path):
    """agents.learning_curve: one held-out composite per kept checkpoint (the checkpoint's own policy and frozen
    statistics), the training return from TensorBoard, and baselines scored on the same objects."""
    from agents.learning_curve import checkpoint_agents, composite_of, curves
    from eval.compare import composite_score
    from eval.tune import analog_action, evaluate

    env_id = "impedance_envs/RccContact-v0"
    argv = ["--env", env_id, "--algo", "ppo", "--run-dir", str(tmp_path / "run"), "--total-timesteps", "600",
            "--no-progress-bar", "--n-envs", "1", "--vectorization", "dummy", "--checkpoint-freq", "300",
            "--keep-checkpoints", "5", "--hp", "n_steps=300", "batch_size=100", "n_epochs=1",
            "policy_kwargs={net_arch: [8]}"]
    train(*parse_args(argv))
    result = curves([tmp_path / "run"], 7_000_000, 2, ["analog"])
    run = result["runs"][str(tmp_path / "run")]
    assert [s for s, _ in run["heldout"]] == [300, 600] and run["train_steps"] and len(run["train_return"])
    _, agents = checkpoint_agents(tmp_path / "run")
    env = agents[-1][1].make_env()
    seeds = [7_000_000, 7_000_001]
    assert run["heldout"][-1][1] == pytest.approx(composite_of(agents[-1][1], env, env_id, seeds))
    # the baseline line through eval.tune's independent rollout loop
    rows = [({"kind": "constant", "action": list(map(float, analog_action(env_id)))}, s) for s in seeds]
    expected = np.mean([composite_score(env_id, m) for m in evaluate(env_id, rows)])
    assert result["baselines"]["analog"] == pytest.approx(expected)


@pytest.mark.parametrize("where", ["run", "shipped"])
def test_loaded_agent_acts_as_the_trained_model(tmp_path, where):
    """The loaded agent (run dir, or shipped with agents.ship) gives the in-memory model's deterministic
    actions on the same observations, through the trained VecNormalize statistics, which stay frozen."""
    from agents import ship

    argv = ["--env", "Pendulum-v1", "--algo", "ppo", "--run-dir", str(tmp_path / "run"), "--total-timesteps", "128",
            "--no-progress-bar", "--hp", "n_steps=64", "batch_size=64", "n_epochs=1", "n_envs=2", "normalize=true",
            "policy_kwargs={net_arch: [8]}", "wrappers=[{history: {length: 2}}]"]
    model = train(*parse_args(argv))
    trained_norm = model.get_vec_normalize_env()
    if where == "shipped":
        ship.main([str(tmp_path / "run"), "--model", "final", "--zoo", str(tmp_path / "zoo")])
        path = tmp_path / "zoo" / "Pendulum-v1" / "model.zip"
    else:
        path = tmp_path / "run" / "final.zip"
    agent = load_agent(path)
    for name in ("mean", "var"):
        assert np.array_equal(getattr(agent.vecnorm.obs_rms, name), getattr(trained_norm.obs_rms, name))
    assert agent.vecnorm.obs_rms.count == trained_norm.obs_rms.count

    env = agent.make_env()
    assert env.observation_space.shape == (6,)  # the run's history wrapper came with it
    obs, _ = env.reset(seed=0)
    observations = []
    for _ in range(40):
        observations.append(obs)
        action, _ = agent.predict(obs)
        obs, _, term, trunc, _ = env.step(action)
        if term or trunc:
            obs, _ = env.reset()
    observations = np.array(observations, dtype=np.float32)
    loaded, _ = agent.predict(observations, deterministic=True)
    expected, _ = model.predict(trained_norm.normalize_obs(observations), deterministic=True)
    np.testing.assert_array_equal(loaded, expected)
    # one at a time too (against the model one at a time: a batch of 40 and of 1 round differently in BLAS)
    one_by_one = np.array([agent.predict(o)[0] for o in observations])
    expected_one = np.array([model.predict(trained_norm.normalize_obs(o), deterministic=True)[0]
                             for o in observations])
    np.testing.assert_array_equal(one_by_one, expected_one)
    # the statistics matter (a loader that dropped them would act differently) and did not move
    raw, _ = model.predict(observations, deterministic=True)
    assert not np.array_equal(raw, expected)
    assert np.array_equal(agent.vecnorm.obs_rms.mean, trained_norm.obs_rms.mean)


def test_shipping_over_an_earlier_agent_leaves_none_of_its_files(tmp_path):
    """A run without normalization shipped where a normalized agent was: the earlier statistics are removed
    (load_agent would apply them to the new model), the new model loads without any."""
    from agents import ship

    for name, norm in (("normed", "true"), ("plain", "false")):
        train(*parse_args(["--env", "Pendulum-v1", "--algo", "ppo", "--run-dir", str(tmp_path / name),
                           "--total-timesteps", "64", "--no-progress-bar", "--hp", "n_steps=64", "batch_size=64",
                           "n_epochs=1", f"normalize={norm}", "policy_kwargs={net_arch: [8]}"]))
        ship.main([str(tmp_path / name), "--model", "final", "--zoo", str(tmp_path / "zoo")])
        shipped = tmp_path / "zoo" / "Pendulum-v1"
        assert (shipped / "model_vecnormalize.pkl").exists() == (norm == "true")
    assert load_agent(shipped / "model.zip").vecnorm is None


def _trial_hp(study_params: dict, space: dict) -> dict:
    """The hyperparameter values a search trial's params stand for (categoricals are stored as indices)."""
    return {k: space[k]["choices"][v] if "choices" in space[k] else v for k, v in study_params.items()}


def test_sweep_stores_trials_in_the_database_and_a_rerun_continues_the_study(tmp_path):
    """Needs the ``sweep`` extra (optuna), which .ci/run installs."""
    optuna = pytest.importorskip("optuna", reason='train.sweep needs optuna: pip install -e ".[sweep]"')
    import yaml

    from train.sweep import SEARCH_SPACE, main, score

    storage = f"sqlite:///{tmp_path / 'sweep.db'}"
    common = ["--env", "Pendulum-v1", "--algo", "ppo", "--total-timesteps", "64", "--storage", storage,
              "--eval-episodes", "1", "--eval-seed", "7", "--train-args",
              "--n-envs", "1", "--hp", "n_steps=64", "batch_size=64", "n_epochs=1", "policy_kwargs={net_arch: [8]}"]
    space = yaml.safe_load(SEARCH_SPACE.read_text())["ppo"]
    search = ["--study", "search", "--sweep-dir", str(tmp_path / "trials")]
    main([*search, "--n-trials", "2", *common])
    study = optuna.load_study(study_name="search", storage=storage)  # read back from the database file
    trials = study.get_trials(states=[optuna.trial.TrialState.COMPLETE])
    assert [t.number for t in trials] == [0, 1] and set(trials[0].params) == set(space)
    for t in trials:
        run_dir = tmp_path / "trials" / f"trial_{t.number:04d}"
        assert t.user_attrs["run_dir"] == str(run_dir)
        # the trial trained with the hyperparameters it reports (the suggestion overrides --train-args)
        hp = yaml.safe_load((run_dir / "config.yaml").read_text())["hyperparams"]
        for key, value in _trial_hp(t.params, space).items():
            assert hp[key] == pytest.approx(value) if isinstance(value, float) else hp[key] == value, key
        # its value is the score of its final model (deterministic policy, frozen statistics, same seed)
        assert t.value == score(run_dir, 1, 7)
    assert trials[0].params != trials[1].params
    best = max(trials, key=lambda t: t.value)
    assert study.best_trial.number == best.number and study.best_params == best.params

    # the same command again (another worker, or after a crash) continues the study: trial 2, its own dir
    main([*search, "--n-trials", "1", *common])
    study = optuna.load_study(study_name="search", storage=storage)
    assert [t.number for t in study.get_trials(states=[optuna.trial.TrialState.COMPLETE])] == [0, 1, 2]
    assert (tmp_path / "trials" / "trial_0002" / "final.zip").exists()

    # --seeds: a grid over seeds with the YAML's hyperparameters
    main(["--study", "seeds", "--sweep-dir", str(tmp_path / "seeds"), "--seeds", "0", "1", *common])
    seeds = optuna.load_study(study_name="seeds", storage=storage).trials
    assert sorted(t.params["seed"] for t in seeds) == [0, 1]
    for t in seeds:
        config = yaml.safe_load((Path(t.user_attrs["run_dir"]) / "config.yaml").read_text())
        assert config["args"]["seed"] == t.params["seed"]


def test_cma_search_with_seed_zero_repeats():
    """cma seeds its generator from the clock for seed 0; eval.tune and eval.oracle (object 0 of seed 0) pass
    a fixed value instead, so the same command finds the same action. Seeds > 0 pass through unchanged."""
    from eval.tune import CMA_SEED_FOR_ZERO, cma_search, cma_seed

    def objective(xs):
        return [float(np.sum((np.asarray(x) - 0.3) ** 2)) for x in xs]

    runs = [cma_search(objective, np.zeros(3), 0.5, 6, 4, seed) for seed in (0, 0, 7, 7)]
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[2][0], runs[3][0])
    assert not np.array_equal(runs[0][0], runs[2][0]) and runs[0][2] == 1 + 6 * 4
    assert cma_seed(0) == CMA_SEED_FOR_ZERO and cma_seed(7) == 7
    with pytest.raises(ValueError, match="seed must be an integer >= 0, got -1"):
        cma_seed(-1)


def test_sweep_searches_the_cmaes_space(tmp_path):
    """train.sweep takes every train.train algorithm; a CMA-ES trial trains with the sigma0 and popsize it
    reports, and its value is its final model's score."""
    optuna = pytest.importorskip("optuna", reason='train.sweep needs optuna: pip install -e ".[sweep]"')
    import yaml

    from train.sweep import SEARCH_SPACE, main, score

    storage = f"sqlite:///{tmp_path / 'sweep.db'}"
    main(["--env", "Pendulum-v1", "--algo", "cmaes", "--total-timesteps", "2400", "--storage", storage,
          "--eval-episodes", "1", "--eval-seed", "7", "--study", "cma", "--sweep-dir", str(tmp_path / "trials"),
          "--n-trials", "2", "--train-args", "--n-envs", "1"])
    space = yaml.safe_load(SEARCH_SPACE.read_text())["cmaes"]
    trials = optuna.load_study(study_name="cma", storage=storage).get_trials(
        states=[optuna.trial.TrialState.COMPLETE])
    assert len(trials) == 2 and all(set(t.params) == {"sigma0", "popsize"} for t in trials)
    for t in trials:
        run_dir = Path(t.user_attrs["run_dir"])
        hp = yaml.safe_load((run_dir / "config.yaml").read_text())["hyperparams"]
        want = _trial_hp(t.params, space)
        assert hp["popsize"] == want["popsize"] and hp["sigma0"] == pytest.approx(want["sigma0"])
        assert 5e-3 <= hp["sigma0"] <= 0.2 and t.value == score(run_dir, 1, 7)
    # a second worker with its own --sampler-seed starts elsewhere (with seed 0 it repeated trial 0's parameters)
    main(["--env", "Pendulum-v1", "--algo", "cmaes", "--total-timesteps", "2400", "--storage", storage,
          "--eval-episodes", "1", "--eval-seed", "7", "--study", "cma-worker1", "--sampler-seed", "1",
          "--sweep-dir", str(tmp_path / "trials1"), "--n-trials", "1", "--train-args", "--n-envs", "1"])
    other = optuna.load_study(study_name="cma-worker1", storage=storage).trials[0]
    first = min(trials, key=lambda t: t.number)
    assert other.params != first.params
