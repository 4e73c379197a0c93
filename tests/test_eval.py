"""eval.compare: deterministic on a fixed object set, and its summary numbers follow from its rows."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats

import impedance_envs  # noqa: F401
from eval.compare import Args, compare, find_vecnormalize
from train.train import parse_args, train

PENDULUM_OBJECTS = [{"x_init": 0.5, "y_init": 0.2}, {"x_init": 2.0, "y_init": 0.8}, {"x_init": 3.0, "y_init": 1.0}]


@pytest.fixture(scope="module")
def pendulum_agent(tmp_path_factory):
    run = tmp_path_factory.mktemp("run")
    argv = ["--env", "Pendulum-v1", "--algo", "ppo", "--run-dir", str(run), "--total-timesteps", "128",
            "--no-progress-bar", "--n-envs", "2", "--hp", "n_steps=64", "batch_size=64", "n_epochs=1",
            "policy_kwargs={net_arch: [8]}"]
    train(*parse_args(argv))
    return run / "final.zip"


def _recompute(values):
    x = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if x.size == 0:
        return None, None, None
    if x.size < 2:
        return float(x.mean()), float(x.mean()), float(x.mean())
    half = stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)
    return float(x.mean()), float(x.mean() - half), float(x.mean() + half)


def _check_report(results, path):
    on_disk = json.loads((path / "results.json").read_text())
    for label, pol in on_disk["policies"].items():
        for metric, summary in pol["summary"].items():
            mean, lo, hi = _recompute([r["metrics"].get(metric) for r in pol["rows"]])
            if mean is None:
                assert summary["mean"] is None and summary["n"] == 0, (label, metric)
                continue
            assert summary["mean"] == pytest.approx(mean, rel=1e-12, abs=1e-12), (label, metric)
            assert summary["ci95"] == pytest.approx([lo, hi], rel=1e-12, abs=1e-12), (label, metric)
    ref_rows = {(r["object"], r["episode"]): r for r in on_disk["policies"][on_disk["reference"]]["rows"]}
    for label, diffs in on_disk["paired_vs_reference"].items():
        for metric, summary in diffs.items():
            d = [r["metrics"][metric] - ref_rows[(r["object"], r["episode"])]["metrics"][metric]
                 for r in on_disk["policies"][label]["rows"]]
            d = [v for v in d if math.isfinite(v)]
            assert summary["n"] == len(d)
            if d:
                assert summary["mean"] == pytest.approx(_recompute(d)[0], abs=1e-12)
    assert (path / "metrics.png").exists() and (path / "time_response_0.png").exists()


def test_agent_comparison_is_deterministic_and_consistent(tmp_path, pendulum_agent):
    objects = tmp_path / "objects.json"
    objects.write_text(json.dumps(PENDULUM_OBJECTS))
    assert find_vecnormalize(pendulum_agent).name == "final_vecnormalize.pkl"
    runs = []
    for name in ("a", "b"):
        args = Args(env="Pendulum-v1", policies=[str(pendulum_agent), str(pendulum_agent.with_name("best.zip"))],
                    objects=str(objects), episodes=2, out=str(tmp_path / name))
        runs.append(compare(args))
        _check_report(runs[-1], tmp_path / name)
    a, b = (json.loads((tmp_path / n / "results.json").read_text()) for n in ("a", "b"))
    assert a["policies"] == b["policies"]
    rows = a["policies"][next(iter(a["policies"]))]["rows"]
    assert len(rows) == len(PENDULUM_OBJECTS) * 2
    # the fixed objects were really used: different initial angles give different returns
    assert rows[0]["metrics"]["return"] != rows[-1]["metrics"]["return"]


GRASP_OBJECTS = [
    {"ball": {"radius": 0.015, "mass": 0.2, "stiffness": 5e3, "damping": 1.0, "position": 0.005}, "target_force": 5.0},
    {"ball": {"radius": 0.01, "mass": 0.5, "stiffness": 1e5, "damping": 10.0, "position": -0.003},
     "target_force": 12.0},
]


def test_baselines_on_a_fixed_object_set_are_deterministic(tmp_path):
    env_id = "impedance_envs/GripperGrasp-v0"
    objects = tmp_path / "objects.json"
    objects.write_text(json.dumps(GRASP_OBJECTS))
    res = []
    for name in ("a", "b"):
        args = Args(env=env_id, policies=["analog", "naive"], objects=str(objects), out=str(tmp_path / name))
        res.append(compare(args))
        _check_report(res[-1], tmp_path / name)
    assert res[0]["policies"] == res[1]["policies"]
    rows = res[0]["policies"]["analog"]["rows"]
    assert [r["metrics"]["target_force"] for r in rows] == [5.0, 12.0]  # the given objects were used


def test_compare_reports_the_composite_by_term(tmp_path):
    """Each episode's ``composite[<term>]`` is the registry's term (min(|metric| / scale, cap)), the terms sum to
    the composite, and summary.md tabulates each term's paired difference from the reference."""
    env_id = "impedance_envs/GripperGrasp-v0"
    objects = tmp_path / "objects.json"
    objects.write_text(json.dumps(GRASP_OBJECTS))
    results = compare(Args(env=env_id, policies=["analog", "naive"], objects=str(objects), plot_objects=0,
                           out=str(tmp_path / "r")))
    pols = results["policies"]
    for label in pols:
        for r in pols[label]["rows"]:
            m = r["metrics"]
            terms = {k: v for k, v in m.items() if k.startswith("composite[")}
            assert len(terms) == 6 and sum(terms.values()) == pytest.approx(m["composite"], abs=1e-12)
            assert m["composite[centering_error]"] == min(abs(m["centering_error"]) / 0.01, 1.0)
            assert m["composite[1-success]"] == 1.0 - m["success"]
    d = [b["metrics"]["composite[first_impact_error]"] - a["metrics"]["composite[first_impact_error]"]
         for a, b in zip(pols["analog"]["rows"], pols["naive"]["rows"], strict=True)]
    assert d[0] != 0.0
    summary = (tmp_path / "r" / "summary.md").read_text()
    base = pols["analog"]["summary"]["composite[first_impact_error]"]["mean"]
    assert f"| composite[first_impact_error] | {base:.4g} | {np.mean(d):+.4g} |" in summary
    main_table = summary.split("The composite by term")[0]
    assert "| composite[first_impact_error] | " not in main_table


def test_compare_replays_the_oracle_and_reports_headroom(tmp_path):
    """``--policies tuned oracle oracle_constant --oracle <eval.oracle JSON>``: the oracle's schedules replayed by
    eval.compare (single env, SB3 predict path) score exactly what the batched search measured on the same
    objects, and the headroom captured is (analog - policy) / (analog - oracle) of the reported means."""
    from eval.compare import composite_score
    from eval.oracle import oracle

    env_id = "impedance_envs/GripperGrasp-v0"
    seeds = [5_000_000, 5_000_001]
    res = oracle(env_id, seeds, None, popsize=4, generations=2, generations_two_phase=2, seed=0,
                 switch_range=(0.02, 0.8))
    path = tmp_path / "oracle.json"
    path.write_text(json.dumps(res))
    args = Args(env=env_id, policies=["analog", "tuned", "oracle", "oracle_constant"], n_objects=2,
                seed=seeds[0], oracle=str(path), plot_objects=0, out=str(tmp_path / "report"))
    results = compare(args)
    pols = results["policies"]
    for k, entry in enumerate(res["objects"]):
        for label, kind in (("oracle", "two_phase"), ("oracle_constant", "constant")):
            m = pols[label]["rows"][k]["metrics"]
            assert m["composite"] == pytest.approx(entry[kind]["composite"], rel=1e-9, abs=1e-12)
            assert m["composite"] == pytest.approx(composite_score(env_id, m), abs=1e-12)
        # the oracle is searched from the tuned and analog actions: never worse than either on its object
        assert entry["two_phase"]["composite"] <= entry["constant"]["composite"]
        for label in ("analog", "tuned"):
            assert entry["constant"]["composite"] <= pols[label]["rows"][k]["metrics"]["composite"] + 1e-12
    mean = {label: pols[label]["summary"]["composite"]["mean"] for label in pols}
    expected = (mean["analog"] - mean["tuned"]) / (mean["analog"] - mean["oracle"])
    assert results["headroom_captured"]["tuned"]["composite"] == pytest.approx(expected, rel=1e-12)
    assert results["headroom_captured_ci95"]["tuned"]["composite"] == [None, None]  # 2 objects: too few to resample
    summary = (tmp_path / "report" / "summary.md").read_text()
    assert "Headroom captured" in summary and "| tuned |" in summary
    with pytest.raises(SystemExit, match="no schedule for seed"):
        compare(Args(env=env_id, policies=["analog", "oracle"], n_objects=1, seed=7, oracle=str(path),
                     plot_objects=0, out=str(tmp_path / "other")))


def test_headroom_interval_is_the_paired_bootstrap_over_the_objects():
    """eval.compare.headroom_intervals against a plain numpy bootstrap of the same statistic with 20,000 resamples
    (the percentile interval of 2,000 scipy resamples is within Monte-Carlo error of it, a few % of its width: 10 %
    allowed); the policy's composite is made to follow analog's and the oracle's per object (headroom ~0.6 on every
    object but for noise), so the interval of resampling the three together is several times narrower than
    resampling each on its own -- it fails if the objects are not kept together. A tie of analog and oracle has no
    interval."""
    from eval.compare import headroom, headroom_intervals, summarize

    rng = np.random.default_rng(1)
    n = 200
    analog, oracle = 5.0 + rng.standard_normal(n), 1.0 + 0.5 * rng.standard_normal(n)
    vals = {"analog": analog, "oracle": oracle, "policy": 0.4 * analog + 0.6 * oracle + 0.1 * rng.standard_normal(n)}

    def results(v):
        pols = {}
        for label, x in v.items():
            rows = [{"object": i, "episode": 0, "metrics": {"composite": float(c)}} for i, c in enumerate(x)]
            pols[label] = {"rows": rows, "summary": summarize(rows, ["composite"])}
        return {"env": "impedance_envs/GripperGrasp-v0", "policies": pols}

    r = results(vals)
    lo, hi = headroom_intervals(r)["policy"]["composite"]
    idx = np.random.default_rng(2).integers(0, n, (20000, n))
    a, o, p = (vals[k][idx].mean(axis=1) for k in ("analog", "oracle", "policy"))
    ref = np.percentile((a - p) / (a - o), [2.5, 97.5])
    assert (lo, hi) == pytest.approx(tuple(ref), abs=0.1 * (ref[1] - ref[0]))
    assert lo < headroom(r)["policy"]["composite"] < hi
    unpaired = [np.random.default_rng(3 + k).integers(0, n, (20000, n)) for k in range(3)]
    a, o, p = (vals[k][i].mean(axis=1) for k, i in zip(("analog", "oracle", "policy"), unpaired, strict=True))
    wide = np.percentile((a - p) / (a - o), [2.5, 97.5])
    assert (wide[1] - wide[0]) > 3.0 * (hi - lo)
    tie = results({"analog": analog, "oracle": analog, "policy": vals["policy"]})
    assert headroom_intervals(tie)["policy"]["composite"] == [None, None]


def test_oracle_searches_a_noisy_env_on_other_noise_realizations_of_each_object():
    """GripperPosition-v0 carries sensor noise: the oracle scores candidates on replicas of the object under
    other noise seeds (``search_composite`` their mean) and reports the chosen schedule on the object's own
    episode, which eval.tune's rollout of that schedule reproduces; noiseless envs search on the episode."""
    from eval.oracle import default_replicas, oracle, replica_options
    from eval.tune import evaluate

    env_id = "impedance_envs/GripperPosition-v0"
    assert default_replicas(env_id) == 16 and default_replicas("impedance_envs/GripperGrasp-v0") == 0
    assert replica_options(5, {"target": (-0.01, 0.01)}, 2) == [
        {"target": (-0.01, 0.01), "noise_seed": 320}, {"target": (-0.01, 0.01), "noise_seed": 321}]
    seeds = [5_000_000, 5_000_001]
    res = oracle(env_id, seeds, None, popsize=4, generations=1, generations_two_phase=1, seed=0,
                 switch_range=(0.02, 0.8), replicas=2)
    assert res["search"]["noise_replicas"] == 2
    for entry in res["objects"]:
        for kind in ("constant", "two_phase"):
            got = entry[kind]
            own = evaluate(env_id, [(got["schedule"], entry["seed"])])[0]
            assert got["composite"] == pytest.approx(own["composite"], abs=1e-12)
            reps = evaluate(env_id, [(got["schedule"], entry["seed"])] * 2,
                            options=replica_options(entry["seed"], None, 2))
            assert got["search_composite"] == pytest.approx(np.mean([m["composite"] for m in reps]), abs=1e-12)
            assert got["search_composite"] != got["composite"]  # other noise, another score
        assert entry["two_phase"]["search_composite"] <= entry["constant"]["search_composite"]
    with pytest.raises(ValueError, match="replicas"):
        oracle(env_id, seeds, None, popsize=4, generations=1, generations_two_phase=1, seed=0,
               switch_range=(0.02, 0.8), replicas=65)


def test_lockstep_cma_searches_each_object_independently_of_the_others():
    """An object's search in eval.oracle.lockstep_cma does not depend on the objects searched beside it: the first
    object alone and with two more ends at the same point and score (cma's ``seed`` option seeded numpy's global
    generator, from which every object's CMA-ES drew in turn); two objects' searches draw different samples."""
    from eval.oracle import lockstep_cma

    env_id = "impedance_envs/GripperGrasp-v0"

    def const(x):
        return {"kind": "constant", "action": [float(v) for v in np.clip(x, -1, 1)]}

    seeds = [5_000_000, 5_000_001, 5_000_002]
    alone = lockstep_cma(seeds[:1], [np.zeros(5)], const, env_id, popsize=4, generations=2, seed=0, sigma0=0.3)
    together = lockstep_cma(seeds, [np.zeros(5)] * 3, const, env_id, popsize=4, generations=2, seed=0, sigma0=0.3)
    np.testing.assert_array_equal(alone[0][0], together[0][0])
    assert alone[0][1] == together[0][1]
    assert not np.array_equal(together[0][0], together[1][0])


def test_lockstep_cma_takes_one_decoder_per_object():
    """eval.oracle.lockstep_cma with a list of decoders decodes each object's candidates with its own: two
    objects whose decoders pin different first phases end at schedules with those first phases, each scored as
    eval.tune's rollout scores it; a list of the wrong length is refused."""
    from eval.oracle import lockstep_cma
    from eval.tune import evaluate

    env_id = "impedance_envs/GripperGrasp-v0"
    seeds = [5_000_000, 5_000_001]
    firsts = [[0.2, 0.0, 0.0, 0.0, 0.0], [0.0, -0.3, 0.1, 0.0, 0.0]]

    def decoder(o):
        def decode(x):
            return {"kind": "two_phase", "action1": firsts[o], "action2": [float(v) for v in np.clip(x, -1, 1)],
                    "switch_time": 0.05}
        return decode

    decoders = [decoder(0), decoder(1)]
    best = lockstep_cma(seeds, [np.zeros(5)] * 2, decoders, env_id, popsize=4, generations=1, seed=0, sigma0=0.3)
    for o, (x, score, metrics) in enumerate(best):
        sched = decoders[o](x)
        assert sched["action1"] == firsts[o]
        assert evaluate(env_id, [(sched, seeds[o])])[0]["composite"] == pytest.approx(score, abs=1e-12)
        assert metrics["composite"] == score
    with pytest.raises(ValueError, match="2 decoders for 3 objects"):
        lockstep_cma(seeds + [5_000_002], [np.zeros(5)] * 3, decoders, env_id, popsize=4, generations=1, seed=0,
                     sigma0=0.3)


def test_contact_switched_schedule_switches_when_the_supervisor_finds_the_object():
    """eval.tune's ``contact`` schedule in the batched rollout == a single env stepped by hand that switches to
    action2 on the step after its supervisor's ``CS.HAS_WIDTH`` is set (metrics equal to float rounding); with
    action1 == action2 it is the constant schedule exactly; the switch happens (an object is found) and
    matters (the metrics differ from either constant); the RCC envs, without a supervisor, refuse it."""
    import gymnasium as gym

    from eval.tune import evaluate
    from impedance_envs.gripper.layout import CS

    env_id, seeds = "impedance_envs/GripperGrasp-v0", [3, 4]
    a1, a2 = [0.2, -0.1, 0.0, 0.1, 0.0], [-0.3, 0.2, 0.1, -0.2, 0.1]
    rows = [({"kind": "contact", "action1": a1, "action2": a2}, s) for s in seeds]
    got = evaluate(env_id, rows + [({"kind": "contact", "action1": a1, "action2": a1}, 3),
                                   ({"kind": "constant", "action": a1}, 3), ({"kind": "constant", "action": a2}, 3)])
    assert got[2] == got[3]
    env = gym.make(env_id)
    for seed, m in zip(seeds, got, strict=False):
        env.reset(seed=seed)
        found_at, k, done = None, 0, False
        while not done:
            action = np.asarray(a2 if found_at is not None else a1, dtype=np.float32)
            *_, term, trunc, info = env.step(action)
            done = term or trunc
            k += 1
            if found_at is None and env.unwrapped.core.SS[0, CS.HAS_WIDTH] > 0:
                found_at = k
        assert found_at is not None and 5 < found_at < k - 5  # switched, mid-episode
        for key, v in info["metrics"].items():
            assert m[key] == pytest.approx(float(v), rel=1e-9, abs=1e-12), key
    assert got[0]["composite"] not in (got[3]["composite"], got[4]["composite"])
    with pytest.raises(ValueError, match="schedule kind 'contact' needs a gripper env"):
        evaluate("impedance_envs/RccContact-v0", [({"kind": "contact", "action1": [0.0], "action2": [0.0]}, 0)])
    with pytest.raises(ValueError, match="schedule kind must be one of"):
        evaluate(env_id, [({"kind": "ramp", "action": a1}, 0)])


def test_phases_schedule_switches_at_each_time():
    """eval.tune's ``phases`` schedule in the batched rollout == a single env stepped by hand with action j from
    the first step starting at or after switch time j (metrics equal to float rounding, alongside a two-phase row
    in the same batch); with one switch it is the two-phase schedule exactly; the second switch matters; a
    schedule with the wrong number of actions or decreasing times is refused."""
    import gymnasium as gym

    from eval.tune import evaluate, schedule_action

    env_id, seed, period = "impedance_envs/GripperGrasp-v0", 3, 1e-3
    a = [[0.2, -0.1, 0.0, 0.1, 0.0], [-0.3, 0.2, 0.1, -0.2, 0.1], [0.1, 0.4, -0.2, 0.0, -0.1]]
    three = {"kind": "phases", "actions": a, "switch_times": [0.1205, 0.25]}
    two = {"kind": "two_phase", "action1": a[0], "action2": a[1], "switch_time": 0.1205}
    got = evaluate(env_id, [(three, seed), (two, seed), ({**three, "actions": a[:2], "switch_times": [0.1205]},
                                                          seed)])
    assert got[1] == got[2]
    assert got[0]["composite"] != got[1]["composite"]
    assert [schedule_action(three, k, period).tolist() for k in (120, 121, 249, 250)] == [
        np.float32(a[i]).tolist() for i in (0, 1, 1, 2)]
    env = gym.make(env_id)
    env.reset(seed=seed)
    k, done = 0, False
    while not done:
        *_, term, trunc, info = env.step(np.asarray(a[0 if k < 121 else 1 if k < 250 else 2], dtype=np.float32))
        done, k = term or trunc, k + 1
    for key, v in info["metrics"].items():
        assert got[0][key] == pytest.approx(float(v), rel=1e-9, abs=1e-12), key
    with pytest.raises(ValueError, match="one more action than switch_times"):
        evaluate(env_id, [({**three, "switch_times": [0.1]}, seed)])
    with pytest.raises(ValueError, match="non-decreasing times"):
        evaluate(env_id, [({**three, "switch_times": [0.2, 0.1]}, seed)])


def test_guard_margins_fail_a_guard_only_beyond_the_margin():
    """GripperPosition's guards carry non-inferiority margins (2 ms, 1 um): a guard worse with its whole interval
    inside the margin passes, one whose interval lies beyond it fails, an unmarked guard fails on any significant
    worsening; the primary never gets a margin; a margin on a non-guard or a negative one is refused by name."""
    from eval.compare import GUARD_MARGINS, verdicts
    from impedance_envs.registry import EnvRecord

    pos, grasp = "impedance_envs/GripperPosition-v0", "impedance_envs/GripperGrasp-v0"
    assert GUARD_MARGINS[pos] == {"settle_time_capped": 2e-3, "final_position_error": 1e-6}
    assert grasp not in GUARD_MARGINS

    def d(mean, lo, hi):
        return {"mean": mean, "ci95": [lo, hi]}

    # the recorded seed-1 differences of agents/zoo/GripperPosition-v0/report_cmaes (seconds, metres)
    seed1 = {"chatter": d(-4.63, -7.20, -2.07), "settle_time_capped": d(2.0e-3, 1.47e-3, 2.56e-3),
             "final_position_error": d(2.9e-7, 1.83e-7, 3.97e-7)}
    v = verdicts(pos, {"s1": seed1})["s1"]
    assert v["beats_reference"] and v["checks"]["settle_time_capped"]["significantly_worse"]
    assert v["checks"]["final_position_error"]["margin"] == 1e-6
    beyond = dict(seed1, final_position_error=d(1.5e-6, 1.1e-6, 1.9e-6))
    assert not verdicts(pos, {"x": beyond})["x"]["beats_reference"]
    no_primary = dict(seed1, chatter=d(-1.0, -2.0, 1e-9))  # the primary's interval touches 0: no margin helps
    assert not verdicts(pos, {"x": no_primary})["x"]["beats_reference"]
    grasp_worse = {"first_impact_error": d(-0.2, -0.3, -0.1), "settle_time_capped": d(1e-4, 1e-5, 2e-4),
                   "grip_force_error": d(0.0, -0.1, 0.1)}
    assert not verdicts(grasp, {"x": grasp_worse})["x"]["beats_reference"]  # no margin: 0.1 ms worse fails
    crit = {"primary": [("a", -1)], "guards": [("b", -1)]}
    with pytest.raises(ValueError, match=r"guard_margins\['a'\]: not a guard"):
        EnvRecord("x/X-v0", "m:C", 10, criteria=crit, guard_margins={"a": 1.0})
    with pytest.raises(ValueError, match=r"guard_margins\['b'\] must be a finite number >= 0"):
        EnvRecord("x/X-v0", "m:C", 10, criteria=crit, guard_margins={"b": -1.0})


def test_an_agents_return_is_of_the_task_reward_not_its_training_reward(tmp_path):
    """An agent trained with its own reward weights and a reward-shaping wrapper (composite_penalty) is scored
    in the report by the env's own reward, as the baselines are: its ``return`` equals the return of its actions
    replayed in the env with the default weights, and differs from its training return."""
    import gymnasium as gym

    from agents.policies import load_agent
    from agents.wrappers import apply_wrappers

    env_id, kw = "impedance_envs/GripperPosition-v0", {"duration": 0.02}
    keep = [{"observation_subset": {"keep": ["target1", "target2"]}}]
    argv = ["--env", env_id, "--algo", "cmaes", "--run-dir", str(tmp_path / "run"), "--total-timesteps", "240",
            "--n-envs", "2", "--no-progress-bar", "--hp", "popsize=2", "sigma0=0.1",
            "env_kwargs={duration: 0.02, reward_weights: {position: 0.0, chatter: 0.0, composite: 0.0}}",
            "wrappers=[{observation_subset: {keep: [target1, target2]}}, {composite_penalty: {weight: 2.0}}]"]
    train(*parse_args(argv))  # (weight 2: the env's own return is minus the composite, the training one twice it)
    res = compare(Args(env=env_id, policies=["analog", str(tmp_path / "run" / "final.zip")], n_objects=2, seed=11,
                       env_kwargs=json.dumps(kw), plot_objects=0, out=str(tmp_path / "cmp")))
    rows = res["policies"]["run/final"]["rows"]
    agent = load_agent(tmp_path / "run" / "final.zip")
    for row in rows:
        returns = []
        for wrappers in (keep, agent.wrappers):  # the task's reward; the agent's training reward
            env = apply_wrappers(gym.make(env_id, **(kw if wrappers is keep else agent.env_kwargs)), wrappers)
            obs, _ = env.reset(seed=row["seed"])
            total, done = 0.0, False
            while not done:
                obs, r, term, trunc, _ = env.step(agent.predict(obs, deterministic=True)[0])
                total, done = total + float(r), term or trunc
            returns.append(total)
        assert row["metrics"]["return"] == pytest.approx(returns[0], rel=1e-12)
        assert abs(returns[0] - returns[1]) > 1e-3
