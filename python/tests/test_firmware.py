"""The firmware client drives a real ugv-firmware on the twin over MAVLink/UDP."""

import socket
import subprocess
import time

import pytest

import ugv
from conftest import BIN_DIR


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def firmware(tmp_path):
    fw_port, gcs_port = free_udp_port(), free_udp_port()
    (tmp_path / "storage").mkdir()
    process = subprocess.Popen(
        [str(BIN_DIR / "ugv-firmware"), "--udp-local", f"127.0.0.1:{fw_port}", "--udp-remote",
         f"127.0.0.1:{gcs_port}", "--storage", str(tmp_path / "storage"), "--shell-port", "0",
         "--no-terminal"],
        stdout=subprocess.DEVNULL, stderr=open(tmp_path / "firmware.err", "w"))
    yield f"127.0.0.1:{gcs_port}", f"127.0.0.1:{fw_port}"
    process.terminate()
    assert process.wait(timeout=10) == 0, (tmp_path / "firmware.err").read_text()


def test_the_client_arms_drives_and_disarms_the_firmware(firmware):
    local, remote = firmware
    with ugv.FirmwareClient(local, remote) as fw:
        assert fw.wait_for_link(10.0)
        started = fw.start(mode="auto")  # calibrates the magnetometer first (empty storage)
        assert started["calibrated_here"]
        assert fw.telemetry()["armed"] and fw.telemetry()["mode"] == "SYS_RUN_AUTO"
        start = fw.telemetry()["truth"]
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            fw.send_pwm(9000.0, 9000.0)
            time.sleep(0.1)
        t = fw.telemetry()
        assert t["wheels_rad_s"][0] > 1.0 and t["wheels_rad_s"][1] > 1.0
        assert t["truth"]["x_m"] != start["x_m"] or t["truth"]["y_m"] != start["y_m"]
        stopped = fw.stop()
        assert stopped["ok"] and not fw.telemetry()["armed"]


def test_no_firmware_is_a_clear_error():
    fw = ugv.FirmwareClient(f"127.0.0.1:{free_udp_port()}", f"127.0.0.1:{free_udp_port()}")
    with pytest.raises(RuntimeError, match="no-link"):
        fw.start(link_wait_s=0.5)


def test_a_bad_address_is_an_input_error():
    with pytest.raises(ugv.InputError, match="local"):
        ugv.FirmwareClient("localhost:99999", "127.0.0.1:14556")
