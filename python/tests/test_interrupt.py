"""Ctrl-C stops a long call promptly with KeyboardInterrupt."""

import signal
import subprocess
import sys
import time

import pytest

from conftest import MOTOR

LONG_CALLS = {
    "montecarlo": 'ugv.montecarlo("obstacles", "smc", runs=100000, threads=1)',
    "identify": (f'ugv.identify(ugv.load_data("{MOTOR}", ["uEst"], ["yEst"], 1.0), "ss", '
                 'epochs=100000, threads=1)'),
}

SCRIPT = """
import sys, time, ugv
print("ready", flush=True)
try:
    {call}
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(0)
sys.exit(1)
"""


@pytest.mark.parametrize("call", sorted(LONG_CALLS))
def test_ctrl_c_interrupts_a_long_call(call):
    p = subprocess.Popen([sys.executable, "-c", SCRIPT.format(call=LONG_CALLS[call])],
                         stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=30)
    stopped_s = time.monotonic() - sent
    assert p.returncode == 0 and "interrupted" in out, out
    # Promptly: the library stops at its next check (a mission run, an epoch).
    assert stopped_s < 5.0
