"""``benchmarks.readme_tables`` renders the benchmarks' JSON into the README's tables (the numbers below are made
up for the rendering, not measurements)."""

from __future__ import annotations

import json

import pytest

from benchmarks import readme_tables as rt

MACHINE = {"cpu": "Test CPU", "cpu_count": 2, "platform": "Linux-test", "python": "3.11", "numba_threads": 2}
LOAD = {"start": [0.5, 0.6, 0.7], "end": [0.75, 0.6, 0.7]}


def _envs_json() -> dict:
    ip = {"env": "InvertedPendulum-v5", "single_steps_per_s": 27953.2}
    grasp = {"env": "impedance_envs/GripperGrasp-v0", "physics_step": "auto", "mean_substeps": 26.46,
             "single_steps_per_s": 68551.4, "vs_inverted_pendulum": 68551.4 / 27953.2,
             "batched": [{"n_envs": 64, "threads": 2, "env_steps_per_s": 113961.0},
                         {"n_envs": 64, "threads": 1, "env_steps_per_s": 71444.4},
                         {"n_envs": 256, "threads": 2, "env_steps_per_s": 150000.0}]}
    fixed = {**grasp, "physics_step": 2e-5, "mean_substeps": 50.0, "single_steps_per_s": 54960.0,
             "batched": [{"n_envs": 64, "threads": 2, "env_steps_per_s": 125743.0},
                         {"n_envs": 64, "threads": 1, "env_steps_per_s": 85777.0}]}
    return {"command": "python -m benchmarks.bench_gripper_envs --physics-step auto,2e-5", "machine": MACHINE,
            "load_average": LOAD, "results": [ip, grasp, fixed]}


def test_gripper_envs_table():
    assert rt.render("gripper_envs", _envs_json()).split("\n") == [
        "`python -m benchmarks.bench_gripper_envs --physics-step auto,2e-5`: Test CPU, 2 cores, Linux-test; "
        "load average 0.5 at the start, 0.75 at the end (1 min).",
        "",
        "| env | step (mean substeps) | single env steps/s | vs InvertedPendulum-v5 (27,953 in the same run) "
        "| 64 batched, env-steps/s (2 threads / 1) | 256 batched, env-steps/s (2 threads / 1) |",
        "| --- | --- | --- | --- | --- | --- |",
        "| GripperGrasp-v0 | auto (26.5) | 68,551 | 2.45x | 113,961 / 71,444 | 150,000 / - |",
        "| GripperGrasp-v0 | 20 us (50) | 54,960 | 1.97x | 125,743 / 85,777 | - / - |",
    ]


def test_gripper_envs_table_with_the_yardstick_beside_each_env():
    """Rows that carry the InvertedPendulum-v5 rate timed just before them are rated against it."""
    data = _envs_json()
    data["results"][1]["reference_steps_per_s"] = 30000.0
    data["results"][2]["reference_steps_per_s"] = 25000.0
    lines = rt.render("gripper_envs", data).split("\n")
    assert "| vs InvertedPendulum-v5 timed just before it (its steps/s) |" in lines[2]
    assert lines[4] == "| GripperGrasp-v0 | auto (26.5) | 68,551 | 2.29x (30,000) | 113,961 / 71,444 | 150,000 / - |"
    assert lines[5] == "| GripperGrasp-v0 | 20 us (50) | 54,960 | 2.20x (25,000) | 125,743 / 85,777 | - / - |"


def test_rcc_core_and_training_tables():
    rcc = {"command": "python -m benchmarks.bench_rcc", "machine": MACHINE, "load_average": LOAD, "results": [
        {"env": "InvertedPendulum-v5", "steps_per_s": 42346.0, "vs_inverted_pendulum": 1.0},
        {"env": "impedance_envs/RccContact-v0 (frame_skip=1)", "steps_per_s": 59217.0,
         "vs_inverted_pendulum": 59217.0 / 42346.0}]}
    assert rt.rcc(rcc).split("\n")[2:] == ["| InvertedPendulum-v5 | 42,346 | 1.00x |",
                                           "| RccContact-v0 (frame_skip=1) | 59,217 | 1.40x |"]
    rcc["results"][1].update(reference_steps_per_s=30000.0, vs_inverted_pendulum=59217.0 / 30000.0)
    beside = rt.rcc(rcc).split("\n")
    assert beside[0] == "| env | steps/s | vs InvertedPendulum-v5 timed just before it (its steps/s) |"
    assert beside[2:] == ["| InvertedPendulum-v5 | 42,346 | 1.00x |",
                          "| RccContact-v0 (frame_skip=1) | 59,217 | 1.97x (30,000) |"]
    core = {"results": [
        {"case": "Fig. 5a (a = 0)", "solver": "compiled RK4, h = 5 us", "default_step": True, "wall_s": 8.4e-3,
         "sim_per_wall": 29.76, "peak_error": 3e-6, "vs_scipy_matched": 52.6, "vs_scipy_matched_rtol": "1e-07",
         "vs_compiled_lsoda_matched": 20.2, "vs_compiled_lsoda_matched_rtol": "1e-06"},
        {"case": "Fig. 5a (a = 0)", "solver": "compiled RK4, h = 20 us", "default_step": False, "wall_s": 2.8e-3,
         "sim_per_wall": 89.3, "peak_error": 1.7e-3},
        {"case": "Fig. 5a (a = 0)", "solver": "plain scipy LSODA, rtol 1e-07", "wall_s": 0.442,
         "sim_per_wall": 0.57, "peak_error": 1e-6},
        {"case": "Fig. 5a (a = 0)", "solver": "LSODA on the compiled functions, rtol 1e-06", "wall_s": 0.17,
         "sim_per_wall": 1.47, "peak_error": 2e-6}]}
    assert rt.gripper_core(core).split("\n")[2:] == [
        "| a = 0, RK4 5 us (default) | 8.4 ms | 30 | 0.0003 % | 53x (rtol 1e-07: 0.44 s) | 20x (rtol 1e-06: 0.17 s) |",
        "| a = 0, RK4 20 us | 2.8 ms | 89 | 0.17 % | - | - |"]
    ppo = {"algo": "ppo", "hyperparams": {"n_steps": 32, "batch_size": 2048, "n_epochs": 5}, "wall_s": 10.0,
           "profile_s": {"env": 2.7, "policy": 1.0, "buffer": 0.1, "update": 5.5, "other": 0.7}}
    runs = [{**ppo, "n_envs": n, "torch_threads": t, "env_steps_per_s": 1000.0 * n * t} for n in (16, 256)
            for t in (1, 2)]
    assert rt.training({"results": runs}).split("\n") == [
        "| algo | n_envs 16 / 256, torch threads 1 [env-steps/s] | same, 2 threads | where the time goes at 256 envs "
        "(2 threads) |",
        "| --- | --- | --- | --- |",
        "| PPO (rollout 8192, minibatch 2048, 5 epochs) | 16,000 / 256,000 | 32,000 / 512,000 | env 27 %, "
        "policy 10 %, buffer 1 %, update 55 %, rest 7 % |"]


def test_readme_blocks_are_replaced_in_place(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("intro\n- Speed:\n\n  <!-- readme_tables:gripper_envs -->\n  | old |\n"
                      "  <!-- /readme_tables:gripper_envs -->\n\n  after\n")
    data = tmp_path / "envs.json"
    data.write_text(json.dumps(_envs_json()))
    missing = str(tmp_path / "none.json")  # every other table's JSON absent: those blocks are left alone
    rt.main(["--readme", str(readme), "--envs", str(data), "--rcc", missing, "--core", missing, "--training", missing])
    text = readme.read_text()
    assert "| old |" not in text and text.startswith("intro\n- Speed:\n\n  <!-- readme_tables:gripper_envs -->\n  `")
    assert "\n  | GripperGrasp-v0 | auto (26.5) | 68,551 |" in text
    assert text.endswith("|\n  <!-- /readme_tables:gripper_envs -->\n\n  after\n")
    with pytest.raises(ValueError, match="readme_tables:rcc"):
        rt.replace_block(text, "rcc", "x")


def test_bench_rcc_writes_the_json_and_plot_it_renders_from(tmp_path):
    from benchmarks.bench_rcc import main

    path = tmp_path / "rcc.json"
    main(["--steps", "20", "--json", str(path)])
    data = json.loads(path.read_text())
    assert data["command"].startswith("python -m benchmarks.bench_rcc --steps 20")
    assert data["machine"]["cpu_count"] >= 1 and len(data["load_average"]["start"]) == 3
    assert [r["env"] for r in data["results"]][:3] == ["InvertedPendulum-v5", "impedance_envs/RccContact-v0",
                                                       "impedance_envs/RccDeburr-v0"]
    assert path.with_suffix(".png").stat().st_size > 1000
    assert rt.render("rcc", data).split("\n")[5].startswith("| RccContact-v0 | ")
    assert all(r["vs_inverted_pendulum"] == r["steps_per_s"] / r["reference_steps_per_s"] for r in data["results"][1:])
