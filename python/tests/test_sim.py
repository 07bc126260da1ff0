"""Missions, Monte-Carlo, the twin and controllers: the CLI's results from Python."""

import numpy as np
import pytest

import ugv


def test_simulate_gives_the_json_of_the_cli(cli):
    expected = cli("simulate", "--mission", "obstacle-free", "--controller", "smc", "--json",
                   json_out=True)
    run = ugv.simulate("obstacle-free", "smc")
    assert run.json() == expected
    assert run.success and run.termination == "goal"


def test_simulate_with_settings_and_a_model_plant_matches_the_cli(cli, tmp_path):
    settings = tmp_path / "pid.yaml"
    settings.write_text("version: 1\ncontroller: pid\ncontroller_settings: {speed_kp: 0.9}\n")
    expected = cli("simulate", "--mission", "obstacles", "--settings", settings, "--plant", "twin",
                   "--json", json_out=True)
    run = ugv.simulate("obstacles", settings=str(settings), plant="twin")
    assert run.json() == expected
    # The same gain as a dict.
    assert ugv.simulate("obstacles", "pid", settings={"speed_kp": 0.9},
                        plant="twin").json() == expected


def test_the_trace_is_numpy_columns_of_one_array():
    run = ugv.simulate("obstacle-free", "pid")
    trace = run.trace
    assert trace["t_s"].size == trace["x_m"].size > 10
    # Columns of one array the library filled: views, not one copy each.
    assert trace["x_m"].base is trace["y_m"].base and not trace["x_m"].flags.owndata
    assert trace["x_m"][-1] > trace["x_m"][0]


def test_a_bad_controller_or_setting_is_an_input_error():
    with pytest.raises(ugv.InputError, match="unknown controller 'nope'"):
        ugv.simulate("obstacle-free", "nope")
    with pytest.raises(ugv.InputError, match="speed_kp"):
        ugv.simulate("obstacle-free", "pid", settings={"speed_kp": -5.0})


def test_montecarlo_summarises_the_runs(cli):
    expected = cli("montecarlo", "--mission", "obstacle-free", "--controller", "smc", "--runs", 4,
                   "--seed", 3, "--json", json_out=True)
    s = ugv.montecarlo("obstacle-free", "smc", runs=4, seed=3)
    assert s["runs"] == 4 and len(s["per_run"]) == 4
    assert s["success_rate"] == expected["success_rate"]
    assert s["time_to_goal_s"]["mean"] == expected["time_to_goal_s"]["mean"]


def test_the_twin_drives_forward_at_equal_pwm():
    twin = ugv.Twin(seed=1)
    for _ in range(20):
        truth = twin.step(10000.0, 10000.0, 0.1)
    assert truth["x_m"] > 0.1 and abs(truth["y_m"]) < 0.05
    assert twin.sensors["encoder_left_rad_s"] > 0.0


def test_record_runs_the_protocol(tmp_path):
    experiments = ugv.record(seed=7, samples_per_experiment=50, out=str(tmp_path / "rec"))
    assert len(experiments) == 11 and experiments[0]["time_s"].shape == (50,)
    assert (tmp_path / "rec" / "dataset.yaml").exists()
    data = ugv.load_data(str(tmp_path / "rec" / "dataset.yaml"))
    assert len(data.estimation) == 8 and len(data.validation) == 3


def test_a_controller_steps_as_replay_controller_does():
    c = ugv.Controller("smc")
    out = c.step(x_m=0.0, y_m=0.0, psi_rad=0.0, v_m_s=0.0, omega_rad_s=0.0, v_ref_m_s=0.3,
                 psi_ref_rad=0.0)
    assert out["pwm_left_us"] > 0.0 and out["pwm_right_us"] > 0.0
    assert "smc" in ugv.controller_names()
    with pytest.raises(ugv.InputError, match="v_m_s"):
        c.step(0.0, 0.0, 0.0, 1e300, 0.0, 0.3, 0.0)


def test_an_identified_model_is_a_plant(tmp_path):
    model = ugv.Model.load("data/models/devastator_narx_thesis.json")
    plant = model.plant()
    plant.reset()
    for _ in range(30):
        left, right = plant.step(10000.0, 10000.0)
    assert left > 1.0 and right > 1.0
    run = ugv.simulate("obstacle-free", "smc", plant=model)
    assert run.success
