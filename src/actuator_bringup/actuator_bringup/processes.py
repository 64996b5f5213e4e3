# Copyright 2026 The actuator project authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Start and stop the experiment's node processes (no rclpy).

Each node runs as its own process (what `ros2 run` starts), in its own
session so a signal reaches only it (a Ctrl-C in the terminal goes to the
runner, which then stops the children in order), with stdout/stderr in a log
file; on Linux a child also gets SIGTERM if the runner dies.
Stopping escalates: SIGINT (the node shuts down cleanly), then SIGTERM,
then SIGKILL, each with a timeout, so a hung process can never hang the
runner; `stop_all` runs each stage for several processes at once.
"""

from __future__ import annotations

import ctypes
import signal
import subprocess
import sys
from pathlib import Path

from actuator_ros_utils.processes import escalate

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """In the child (Linux): get SIGTERM when the runner dies, even by SIGKILL."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM))
    except (OSError, AttributeError):
        pass


class ManagedProcess:
    """One child process with a name, a log file and an escalating stop()."""

    def __init__(self, name: str, argv: list, env: dict, log_path: Path):
        self.name = name
        self.argv = [str(a) for a in argv]
        self.log_path = Path(log_path)
        self._log = self.log_path.open('wb')
        self.proc = subprocess.Popen(
            self.argv, env=env, stdout=self._log, stderr=subprocess.STDOUT,
            start_new_session=True,
            preexec_fn=_die_with_parent if sys.platform.startswith('linux') else None)
        self.stopped_by = None

    @property
    def pid(self) -> int:
        return self.proc.pid

    def running(self) -> bool:
        return self.proc.poll() is None

    def stop(self, sigint_timeout_s: float = 5.0, sigterm_timeout_s: float = 3.0,
             sigkill_timeout_s: float = 3.0):
        """SIGINT, wait; SIGTERM, wait; SIGKILL. Returns the exit code (None if unknown)."""
        return stop_all([self], sigint_timeout_s, sigterm_timeout_s,
                        sigkill_timeout_s)[self.name][0]

    def close_log(self) -> None:
        if not self._log.closed:
            self._log.close()

    def log_tail(self, lines: int = 15) -> str:
        try:
            text = self.log_path.read_text(errors='replace').splitlines()
        except OSError:
            return ''
        return '\n'.join(text[-lines:])


def stop_all(processes: list, sigint_timeout_s: float = 5.0, sigterm_timeout_s: float = 3.0,
             sigkill_timeout_s: float = 3.0) -> dict:
    """Stop processes together: name -> (exit code, last signal sent).

    Each stage (SIGINT, SIGTERM, SIGKILL) goes to every process still running,
    then waits for them with the stage's timeout, so stopping n processes
    takes as long as the slowest, not the sum.
    """
    stages = ((signal.SIGINT, sigint_timeout_s), (signal.SIGTERM, sigterm_timeout_s),
              (signal.SIGKILL, sigkill_timeout_s))
    sent = escalate([p.proc for p in processes], stages)
    for proc in processes:
        proc.stopped_by = sent.get(proc.proc, proc.stopped_by)
    results = {}
    for proc in processes:
        proc.close_log()
        results[proc.name] = (proc.proc.poll(), proc.stopped_by)
    return results
