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

"""Fall to the safe value when commands stop: the contract of `actuator/pressure_cmd` (no rclpy).

Whoever applies a pressure (the simulated plant, a regulator driver) holds
one CommandTimeout. Each accepted command calls `command(now_s)`; a timer
calls `check(now_s)`. When no command has arrived for `timeout_s`, `check`
returns 'timeout' exactly once: the caller then applies its safe value
(0 Pa) and says so once. The first command after that makes `command`
return 'resumed', so the caller can say that once too. Before the first
command nothing times out: the caller starts in its safe state anyway.
"""

import math

#: Longest timeout any node of the contract may be given [s]: the controller's watchdog,
#: the plant's and the regulator driver's command timeouts. Ten times the shipped 0.5 s: a
#: loop whose commands or angles stop leaves the actuator pressurised (at most at its
#: pressure limit) for no longer than this, whatever a parameter file or `ros2 param set`
#: says.
MAX_TIMEOUT_S = 5.0
#: The reason, for the parameters' descriptions.
MAX_TIMEOUT_REASON = (f'at most {MAX_TIMEOUT_S:g} s, so that the actuator is never held '
                      'pressurised longer than that once commands or angles stop '
                      '(docs/safety.md)')


class CommandTimeout:
    """State machine: waiting (no command yet) -> active -> timed out -> active ..."""

    def __init__(self, timeout_s: float):
        self.timeout_s = timeout_s
        self._last_s = None
        self._timed_out = False

    @property
    def timeout_s(self) -> float:
        return self._timeout_s

    @timeout_s.setter
    def timeout_s(self, value: float) -> None:
        value = float(value)
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f'command timeout must be a finite number > 0 s, got {value!r}')
        self._timeout_s = value

    @property
    def timed_out(self) -> bool:
        """True from the 'timeout' of `check` until the next command."""
        return self._timed_out

    @property
    def active(self) -> bool:
        """A command arrived and has not timed out."""
        return self._last_s is not None and not self._timed_out

    def command(self, now_s: float):
        """Record a command at `now_s` [s]; 'resumed' if it ends a timeout, else None."""
        self._last_s = float(now_s)
        if self._timed_out:
            self._timed_out = False
            return 'resumed'
        return None

    def age_s(self, now_s: float):
        """Seconds since the last command, or None before the first one."""
        return None if self._last_s is None else float(now_s) - self._last_s

    def check(self, now_s: float):
        """'timeout' once when the last command is older than timeout_s, else None."""
        if self._last_s is None or self._timed_out:
            return None
        if float(now_s) - self._last_s >= self._timeout_s:
            self._timed_out = True
            return 'timeout'
        return None

    def reset(self) -> None:
        """Back to waiting for a first command."""
        self._last_s = None
        self._timed_out = False
