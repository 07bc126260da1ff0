"""identify() from arrays gives the model file `ugv identify` writes; model files go both ways."""

import json

import numpy as np
import pandas as pd
import pytest

import ugv
from conftest import MOTOR, TANKS

# Fast structures: what is tested is equality with the command line, not the fit.
CASES = {
    "cascaded-tanks": (TANKS, 4.0, {"model": "arx", "na": 2, "nb": 2}),
    "dc-motor": (MOTOR, 1.0, {"model": "narx", "nonlinearity": "polynomial", "degree": 2,
                              "na": 2, "nb": 2}),
}


def cli_flags(options):
    flags = []
    for key, value in options.items():
        flags += [f"--{key.replace('_', '-')}", str(value)]
    return flags


def arrays_data(path, ts):
    frame = pd.read_csv(path)
    col = lambda name: frame[[name]].to_numpy(dtype=np.float64)  # noqa: E731
    return ugv.data_from_arrays(col("uEst"), col("yEst"), ts, val_u=col("uVal"),
                                val_y=col("yVal"), inputs=["uEst"], outputs=["yEst"])


@pytest.mark.parametrize("case", sorted(CASES))
def test_identify_from_arrays_writes_the_cli_model_file(case, cli, tmp_path):
    path, ts, options = CASES[case]
    cli_file = tmp_path / "cli.json"
    cli("identify", "--data", path, "--inputs", "uEst", "--outputs", "yEst", "--ts", ts,
        "--val-data", path, "--val-inputs", "uVal", "--val-outputs", "yVal",
        *cli_flags(options), "--out", cli_file)
    provenance = json.loads(cli_file.read_text())["provenance"]
    options = dict(options)
    family = options.pop("model")
    result = ugv.identify(arrays_data(path, ts), family, command=provenance["command"],
                          data_path=provenance["data"], **options)
    py_file = tmp_path / "py.json"
    result.save(str(py_file))
    assert py_file.read_bytes() == cli_file.read_bytes()
    assert result.family == family
    assert result.validation is not None and result.choice is None


def test_load_data_reads_the_cli_files_alike(tmp_path):
    from_files = ugv.load_data(str(TANKS), ["uEst"], ["yEst"], 4.0, val_path=str(TANKS),
                               val_inputs=["uVal"], val_outputs=["yVal"])
    from_arrays = arrays_data(TANKS, 4.0)
    for part in ("estimation", "validation"):
        a = getattr(from_files, part).experiments[0]
        b = getattr(from_arrays, part).experiments[0]
        np.testing.assert_array_equal(a.u, b.u)
        np.testing.assert_array_equal(a.y, b.y)


def test_a_model_file_goes_both_ways(cli, tmp_path):
    cli_file = tmp_path / "cli.json"
    cli("identify", "--data", TANKS, "--inputs", "uEst", "--outputs", "yEst", "--ts", 4,
        "--model", "arx", "--out", cli_file)
    model = ugv.Model.load(str(cli_file))
    saved = tmp_path / "py.json"
    model.save(str(saved))
    assert saved.read_bytes() == cli_file.read_bytes()
    # The command line reads what Python wrote and scores it as Python does.
    report = cli("validate", "--model", saved, "--data", TANKS, "--inputs", "uEst",
                 "--outputs", "yEst", "--ts", 4, "--json", json_out=True)
    data = ugv.load_data(str(TANKS), ["uEst"], ["yEst"], 4.0)
    assert model.structure == "arx" and model.inputs == ["uEst"]
    assert report["estimation"] == model.evaluate(data.estimation)


def test_simulate_and_predict_run_the_model_on_arrays(tmp_path):
    data = arrays_data(TANKS, 4.0)
    result = ugv.identify(data, "arx", na=2, nb=2)
    val = data.validation.experiments[0]
    free = result.model.simulate(val.u, val.y)
    one_step = result.model.predict(val.u, val.y)
    assert free.shape == one_step.shape == (1024, 1)
    rmse = lambda e: float(np.sqrt(np.mean(e ** 2)))  # noqa: E731
    # One-step predictions beat the free run, which beats predicting zero (tolerance: none).
    assert rmse(one_step - val.y) < rmse(free - val.y) < rmse(val.y)


def test_identify_options_are_those_of_the_cli():
    names = {o["name"] for o in ugv.identify_options()}
    assert {"na", "nb", "units", "nonlinearity", "max-iterations", "structure"} <= names


def test_a_bad_option_is_an_input_error_naming_it():
    data = arrays_data(TANKS, 4.0)
    with pytest.raises(ugv.InputError, match="degree"):
        ugv.identify(data, "narx", nonlinearity="polynomial", degree=7)
    with pytest.raises(ugv.InputError, match="frobnicate"):
        ugv.identify(data, frobnicate=1)


def test_the_automatic_choice_gives_the_cli_model_and_its_table(cli, tmp_path):
    cli_file = tmp_path / "cli.json"
    report = cli("identify", "--data", MOTOR, "--inputs", "uEst", "--outputs", "yEst", "--ts", 1,
                 "--val-data", MOTOR, "--val-inputs", "uVal", "--val-outputs", "yVal",
                 "--out", cli_file, "--json", json_out=True)
    provenance = json.loads(cli_file.read_text())["provenance"]
    result = ugv.identify(arrays_data(MOTOR, 1.0), command=provenance["command"],
                          data_path=provenance["data"])
    py_file = tmp_path / "py.json"
    result.save(str(py_file))
    assert py_file.read_bytes() == cli_file.read_bytes()
    families = [c["family"] for c in result.choice["candidates"]]
    assert families == [c["family"] for c in report["model"]["auto"]["candidates"]]
    assert sum(c["chosen"] for c in result.choice["candidates"]) == 1


def test_a_data_frame_gives_experiments_and_roles(tmp_path):
    frame = pd.read_csv(TANKS)
    n = len(frame)
    long = pd.DataFrame({
        "u": np.concatenate([frame["uEst"], frame["uVal"]]),
        "y": np.concatenate([frame["yEst"], frame["yVal"]]),
        "run": ["est"] * n + ["val"] * n,
        "role": ["estimation"] * n + ["validation"] * n,
    })
    data = ugv.data_from_frame(long, ["u"], ["y"], 4.0, experiment="run", role="role")
    assert [e.name for e in data.estimation.experiments] == ["est"]
    assert [e.name for e in data.validation.experiments] == ["val"]
    np.testing.assert_array_equal(data.validation.experiments[0].y[:, 0], frame["yVal"])
    result = ugv.identify(data, "arx", na=2, nb=2)
    assert result.validation["outputs"][0]["name"] == "y"
    with pytest.raises(ugv.InputError, match="role"):
        ugv.data_from_frame(long.assign(role="test"), ["u"], ["y"], 4.0, experiment="run",
                            role="role")
