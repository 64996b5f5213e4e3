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

"""Sample-period scheduling for the node: the measured period in, one warning per excursion out.

The controller takes its sample period from the angle samples it receives:
`SampleTiming.arrive(t_s)` is called with the arrival time of
every accepted angle. It returns dt_s, the time since the previous accepted
angle, for `controller.update(angle, reference, dt_s)` (the common
protocol; the shipped laws use the scheduled period), and feeds
actuator_ros_utils.sample_period.SamplePeriodEstimator
(median of the last 16 intervals, the first estimate from 8: robust to a
late or lost sample, and to the burst of queued samples that a process busy
starting up handles back to back).
`PeriodWatch` schedules the controller on that estimate
(controller.set_sample_period) and says when the period has left the range
the controller's law was verified for, once per excursion, and when it came
back. Arrival times are not capture times: a node busy starting up (or a
loaded machine) handles the angles queued meanwhile back to back, up to the
subscription's depth of 10, and the median of the window then shows a far
too short period for as many estimates (2.8 ms at a 30 Hz camera, seen over
DDS). Only an estimate outside the range for `persist` consecutive samples
(a window, 16) is an excursion. Pure logic, no rclpy, no logging: the node
logs what they return.
"""

import math
from typing import Optional

from actuator_ros_utils.sample_period import SamplePeriodEstimator


def _range_text(period_range_s) -> str:
    low, high = period_range_s
    return f'[{low * 1e3:g}, {high * 1e3:g}] ms'


class PeriodWatch:
    """Schedules a controller on the measured period and reports leaving/re-entering its range."""

    def __init__(self, controller, persist: int = 16):
        self.controller = controller
        self.persist = int(persist)
        self.outside = False
        self.warnings = 0
        self.period_s = None
        self._outside_run = 0  # consecutive estimates outside the range

    @property
    def valid_period_range_s(self):
        return self.controller.valid_period_range_s

    def update(self, period_s) -> Optional[str]:
        """Measured period [s] (None until the estimator has enough samples) -> message or None.

        The controller is rescheduled on every finite positive period (outside
        the range too: the measured period is still the best one to integrate
        over). The message is a warning when the period has been outside the
        range for `persist` consecutive estimates (`outside` is then True), an
        info line when it is back inside after that, None otherwise.
        """
        if period_s is None:
            return None
        period = float(period_s)
        if not (math.isfinite(period) and period > 0.0):
            return None
        self.period_s = period
        inside = self.controller.set_sample_period(period)
        self._outside_run = 0 if inside else self._outside_run + 1
        if self._outside_run >= self.persist and not self.outside:
            self.outside = True
            self.warnings += 1
            return (f'measured sample period {period * 1e3:.2f} ms ({1.0 / period:.1f} Hz) is '
                    f'outside {_range_text(self.valid_period_range_s)}, the range this controller '
                    'was verified for: control performance is not guaranteed (warned once)')
        if inside and self.outside:
            self.outside = False
            return (f'measured sample period {period * 1e3:.2f} ms is back inside '
                    f'{_range_text(self.valid_period_range_s)}')
        return None

    def attach(self, controller) -> Optional[str]:
        """Attach a new controller (a parameter update): schedule it on the period measured so far.

        Returns what update() would say for it: its range may differ, and the
        period measured so far is judged at once against it.
        """
        self.controller = controller
        self._outside_run = max(self.persist - 1, 0)
        return self.update(self.period_s)


class SampleTiming:
    """Arrival times of accepted angles -> dt_s for update(), the period estimate, the schedule."""

    def __init__(self, controller, window: int = 16, min_samples: int = 9):
        # A short first median (2 intervals) was 1.6 ms at a 100 Hz camera: the angles
        # queued while the node started were handled back to back (one false warning).
        self.estimator = SamplePeriodEstimator(window, min_samples=min_samples)
        self.watch = PeriodWatch(controller)
        self._last_s = None

    def arrive(self, t_s: float):
        """One accepted angle at t_s [s] -> (dt_s or None, message or None).

        dt_s is None for the first sample and when the clock did not advance
        (two samples handled within one tick of a simulated clock): the
        controller then uses the period it is scheduled on. The message is
        PeriodWatch's (warning when `watch.outside`, else info).
        """
        t = float(t_s)
        dt_s = None
        if self._last_s is not None and math.isfinite(t) and t > self._last_s:
            dt_s = t - self._last_s
        if math.isfinite(t) and (self._last_s is None or t > self._last_s):
            self._last_s = t
        return dt_s, self.watch.update(self.estimator.add(t))

    @property
    def period_s(self):
        """The measured period [s] or None."""
        return self.estimator.period_s

    def values(self, configured_s: float) -> dict:
        """/diagnostics: the period assumed, measured, in force, and whether it is valid."""
        controller, measured = self.watch.controller, self.estimator.period_s
        low, high = controller.valid_period_range_s
        in_force = controller.period_s
        return {'sample_period_s': configured_s,
                'measured_sample_period_s': measured if measured is not None else 'unknown',
                'sample_period_in_force_s': in_force,
                'sample_period_source': 'measured' if measured is not None else 'sample_period_s',
                'valid_period_range_s': f'[{low:g}, {high:g}]',
                'sample_period_valid': low <= in_force <= high,
                'sample_gaps': self.estimator.gaps, 'samples_lost': self.estimator.lost}
