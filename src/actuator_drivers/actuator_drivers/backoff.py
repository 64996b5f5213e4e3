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

"""Retry with exponential back-off, and pacing of a fixed frame rate (pure, no rclpy).

A driver whose device is missing or unplugged must neither crash nor spin on
the failing call: it retries after 0.5 s, 1 s, 2 s ... up to a ceiling, and
goes back to the short delay as soon as the device works again. Times are
passed in (seconds of a monotonic clock) so that the schedule is testable.
"""

import math
from dataclasses import dataclass

from actuator_ros_utils.param_spec import is_finite_real


@dataclass(frozen=True)
class BackoffParameters:
    """initial_s: first delay; factor: growth per failure; max_s: ceiling [s]."""

    initial_s: float = 0.5
    factor: float = 2.0
    max_s: float = 10.0

    def __post_init__(self):
        for name in ('initial_s', 'factor', 'max_s'):
            value = getattr(self, name)
            if not is_finite_real(value):
                raise ValueError(f'{name} must be a finite number, got {value!r}')
        if self.initial_s <= 0.0:
            raise ValueError(f'initial_s must be > 0 s, got {self.initial_s!r}')
        if self.factor < 1.0:
            raise ValueError(f'factor must be >= 1, got {self.factor!r}')
        if self.max_s < self.initial_s:
            raise ValueError(f'max_s ({self.max_s!r} s) must be >= initial_s '
                             f'({self.initial_s!r} s)')


class Backoff:
    """When to try again after consecutive failures.

    `failed(now_s)` records a failure and returns the delay until the next
    attempt (initial_s * factor**(n-1), capped at max_s); `due(now_s)` says
    whether that attempt may be made; `succeeded()` resets the schedule.
    """

    def __init__(self, params: BackoffParameters = BackoffParameters()):
        self.params = params
        self.failures = 0
        self._next_attempt_s = -math.inf

    def delay_s(self, failures: int) -> float:
        """Delay after the `failures`-th consecutive failure (1-based) [s]."""
        if failures <= 0:
            return 0.0
        p = self.params
        # Compare in log space: factor ** failures overflows long before a lab gives up.
        growth = (failures - 1) * math.log(p.factor)
        if growth < math.log(p.max_s / p.initial_s):
            return min(p.max_s, p.initial_s * p.factor ** (failures - 1))
        return p.max_s

    def failed(self, now_s: float) -> float:
        self.failures += 1
        delay = self.delay_s(self.failures)
        self._next_attempt_s = now_s + delay
        return delay

    def due(self, now_s: float) -> bool:
        return now_s >= self._next_attempt_s

    def remaining_s(self, now_s: float) -> float:
        return max(0.0, self._next_attempt_s - now_s)

    def succeeded(self) -> None:
        self.failures = 0
        self._next_attempt_s = -math.inf


class RatePacer:
    """Deadlines of a fixed rate that do not drift, and that skip ahead after a stall.

    `wait_s(now_s)` is how long to sleep before the next frame; call
    `mark(now_s)` when a frame is taken. Deadlines advance by exactly one
    period (no drift from the time spent publishing); if the caller fell
    more than one period behind, the schedule restarts from now instead of
    bursting frames to catch up.
    """

    def __init__(self, rate_hz: float):
        if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f'rate_hz must be a finite number > 0, got {rate_hz!r}')
        self.period_s = 1.0 / rate_hz
        self._deadline_s = None

    def wait_s(self, now_s: float) -> float:
        if self._deadline_s is None:
            return 0.0
        return max(0.0, self._deadline_s - now_s)

    def mark(self, now_s: float) -> None:
        if self._deadline_s is None or now_s - self._deadline_s > self.period_s:
            self._deadline_s = now_s + self.period_s
        else:
            self._deadline_s += self.period_s

    def reset(self) -> None:
        self._deadline_s = None
