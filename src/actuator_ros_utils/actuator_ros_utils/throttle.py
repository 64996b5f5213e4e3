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

"""Log throttling whose period may change at run time (no rclpy).

rclpy's `throttle_duration_sec` keeps one throttle per call site and raises
ValueError ("... logging severity/throttle ... cannot be changed") when the
same call site is called again with another duration; a node whose throttle
period is a run-time parameter (the estimator's `warn_period_s`) would die on
the next warning after the parameter changed. `Throttle` decides itself:
one message per key per period, the period read at each call, so a new period
applies from the next message on and nothing raises. The logger call itself
then has no throttle argument.
"""

import math
import time


class Throttle:
    """At most one `ready(key)` per key every `period_s` seconds (steady clock by default)."""

    def __init__(self, period_s: float, clock=time.monotonic):
        self.period_s = period_s
        self._clock = clock
        self._last_s = {}
        self.suppressed = 0

    @property
    def period_s(self) -> float:
        return self._period_s

    @period_s.setter
    def period_s(self, value: float) -> None:
        value = float(value)
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f'throttle period must be a finite number >= 0 s, got {value!r}')
        self._period_s = value

    def ready(self, key) -> bool:
        """Tell whether a message for `key` may go out now (then it counts as sent)."""
        now = self._clock()
        last = self._last_s.get(key)
        if last is not None and now - last < self._period_s:
            self.suppressed += 1
            return False
        self._last_s[key] = now
        return True


def log_throttled(log, throttle: Throttle, key, text: str) -> bool:
    """Call `log(text)` (e.g. logger.warning) if `throttle` lets `key` through; whether it did."""
    if throttle.ready(key):
        log(text)
        return True
    return False
