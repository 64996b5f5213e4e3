"""Stopping child processes with an escalation of signals (no rclpy needed).

The one implementation of "ask, then insist, then kill": the experiment
runner's ManagedProcess/stop_all and the tests' support module both use it.
"""

import subprocess
import time


def escalate(processes, stages) -> dict:
    """Send each stage's signal to every process still running, then wait up to the stage's
    timeout for all of them; `stages` is ((signal, timeout_s), ...), e.g. SIGINT, SIGTERM,
    SIGKILL. Stopping n processes takes as long as the slowest, not the sum.

    Returns {process: name of the last signal sent} for the processes that got one.
    Safe on processes that already ended.
    """
    sent = {}
    for sig, timeout_s in stages:
        running = [p for p in processes if p.poll() is None]
        if not running:
            break
        for proc in running:
            try:
                proc.send_signal(sig)
                sent[proc] = sig.name
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + timeout_s
        for proc in running:
            try:
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    return sent
