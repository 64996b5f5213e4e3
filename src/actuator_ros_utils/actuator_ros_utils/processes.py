"""Stopping processes that a runner or a test started (no rclpy needed)."""

import signal
import subprocess


def stop_process(process: subprocess.Popen, timeout_s: float = 10.0, interrupt: bool = False):
    """Stop `process`: SIGINT (if `interrupt`) or SIGTERM, then SIGKILL after `timeout_s`.

    Returns the exit code. Safe to call on a process that already ended.
    """
    if process.poll() is None:
        process.send_signal(signal.SIGINT if interrupt else signal.SIGTERM)
        try:
            process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=timeout_s)
    return process.returncode
