"""Fixtures of the Python module's tests: the CLI of the same build, bundled data."""

import json
import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("UGV_SOURCE_DIR",
                                         pathlib.Path(__file__).resolve().parents[2]))
BIN_DIR = pathlib.Path(os.environ.get("UGV_BIN_DIR", SOURCE_DIR / "build" / "bin"))
TANKS = SOURCE_DIR / "data" / "benchmarks" / "cascaded_tanks" / "dataBenchmark.csv"
MOTOR = SOURCE_DIR / "data" / "benchmarks" / "dc_motor_generator" / "generator_d500.csv"


def run_cli(*args, json_out=False):
    """Runs build/bin/ugv with `args` (from the source tree); its stdout, parsed with json_out."""
    done = subprocess.run([str(BIN_DIR / "ugv"), *map(str, args)], cwd=SOURCE_DIR,
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout) if json_out else done.stdout


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture(autouse=True)
def in_source_tree(monkeypatch):
    """Relative paths (config/, data/) resolve as for the CLI run from the tree."""
    monkeypatch.chdir(SOURCE_DIR)
