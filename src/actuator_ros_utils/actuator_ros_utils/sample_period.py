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

"""Robust running estimate of a sample period from sample times (no rclpy).

The controller takes its sample period from the angle samples it receives,
and the estimator counts frames lost from gaps in the image stamps: both use
this estimate. The median of the last `window` intervals ignores a single
late or lost sample; an interval longer than `gap_factor` times the estimate
is a gap, and round(interval / period) - 1 samples are counted as lost in it.
"""

import math
import statistics
from collections import deque


class SamplePeriodEstimator:
    """Feed sample times with `add(t_s)`; read `period_s`, `rate_hz`, `gaps`, `lost`."""

    def __init__(self, window: int = 16, gap_factor: float = 1.5, min_samples: int = 3):
        if int(window) < 1:
            raise ValueError(f'window must be >= 1 interval, got {window!r}')
        if not gap_factor > 1.0:
            raise ValueError(f'gap_factor must be > 1, got {gap_factor!r}')
        if int(min_samples) < 2:
            raise ValueError(f'min_samples must be >= 2, got {min_samples!r}')
        self._intervals = deque(maxlen=int(window))
        self._gap_factor = float(gap_factor)
        self._min_intervals = int(min_samples) - 1
        self.reset()

    def reset(self) -> None:
        self._intervals.clear()
        self._last_s = None
        self.samples = 0
        self.gaps = 0
        self.lost = 0
        self.out_of_order = 0

    @property
    def period_s(self):
        """Median of the recent intervals [s], or None until min_samples were seen."""
        if len(self._intervals) < self._min_intervals:
            return None
        return statistics.median(self._intervals)

    @property
    def rate_hz(self):
        period = self.period_s
        return None if not period else 1.0 / period

    def add(self, t_s: float):
        """One sample at time t_s [s]; returns the period estimate (or None).

        A time that is not finite, or not after the previous one, is counted
        in `out_of_order` and otherwise ignored (a repeated or reordered stamp
        must not make the period zero or negative).
        """
        t_s = float(t_s)
        if not math.isfinite(t_s):
            self.out_of_order += 1
            return self.period_s
        if self._last_s is not None and t_s <= self._last_s:
            self.out_of_order += 1
            return self.period_s
        self.samples += 1
        if self._last_s is not None:
            interval = t_s - self._last_s
            period = self.period_s
            if period and interval > self._gap_factor * period:
                self.gaps += 1
                self.lost += max(0, int(round(interval / period)) - 1)
            self._intervals.append(interval)
        self._last_s = t_s
        return self.period_s
