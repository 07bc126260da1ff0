"""Ctrl-C stops a long call promptly with KeyboardInterrupt."""

import os
import signal
import subprocess
import sys
import time

SCRIPT = """
import sys, time, ugv
print("ready", flush=True)
start = time.monotonic()
try:
    ugv.montecarlo("obstacles", "smc", runs=100000, threads=1)
except KeyboardInterrupt:
    print("interrupted after %.2f s" % (time.monotonic() - start), flush=True)
    sys.exit(0)
sys.exit(1)
"""


def test_ctrl_c_interrupts_a_montecarlo_campaign():
    p = subprocess.Popen([sys.executable, "-c", SCRIPT], stdout=subprocess.PIPE, text=True,
                         env=dict(os.environ))
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=30)
    # Within 5 s of the signal (a run in progress finishes first; a run is ~0.1 s).
    assert p.returncode == 0, out
    assert "interrupted" in out and time.monotonic() - sent < 5.0
