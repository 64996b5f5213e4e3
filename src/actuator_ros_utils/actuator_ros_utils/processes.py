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

"""Stopping child processes with an escalation of signals (no rclpy needed).

The one implementation of "ask, then insist, then kill": the experiment
runner's ManagedProcess/stop_all and the tests' support module both use it.
"""

import subprocess
import time


def escalate(processes, stages) -> dict:
    """Stop processes in stages: each stage's signal to every one still running, then a wait.

    `stages` is ((signal, timeout_s), ...), e.g. SIGINT, SIGTERM, SIGKILL; after each
    signal the wait lasts up to the stage's timeout for all of them. Stopping n processes
    takes as long as the slowest, not the sum.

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
