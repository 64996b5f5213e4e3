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

"""PeriodWatch and SampleTiming: the controller scheduled on the measured period.

dt_s from arrival times, one warning per excursion.
"""

import math

import numpy as np
import pytest

from actuator_model import TABLE1
from operator_controller import ControllerParameters, make_controller
from operator_controller.scheduling import PeriodWatch, SampleTiming

DEAD = TABLE1.replace(dead_zone_pa=2000.0)


@pytest.mark.parametrize('mode', ['operator', 'paper_loop', 'pi'])
def test_warns_once_per_excursion_and_reschedules(mode):
    ctrl = make_controller(ControllerParameters(mode=mode, actuator=DEAD))
    watch = PeriodWatch(ctrl, persist=1)
    low, high = watch.valid_period_range_s
    assert watch.update(None) is None and watch.update(math.nan) is None
    assert watch.update(0.1) is None and ctrl.period_s == 0.1
    message = watch.update(high * 1.5)
    assert 'outside' in message and 'warned once' in message
    assert ctrl.period_s == pytest.approx(high * 1.5)  # still scheduled on the measurement
    assert watch.update(high * 2.0) is None and watch.update(high * 1.2) is None
    assert watch.warnings == 1 and watch.outside
    assert 'back inside' in watch.update(high)
    assert watch.update(low * 0.5).startswith('measured sample period')
    assert watch.warnings == 2


def test_a_burst_of_queued_samples_is_no_excursion():
    """Ten angles queued while the node started, then handled back to back (seen over DDS)."""
    ctrl = make_controller(ControllerParameters(actuator=DEAD))
    timing = SampleTiming(ctrl)
    times = [k * 0.0003 for k in range(10)] + [0.1 + k / 30.0 for k in range(30)]
    messages = [timing.arrive(t)[1] for t in times]
    assert timing.watch.period_s == pytest.approx(1 / 30.0)  # the median recovered
    assert messages == [None] * len(times) and timing.watch.warnings == 0
    # A camera that really is too fast is warned about once, a window later.
    messages = [timing.arrive(2.0 + k * 0.001)[1] for k in range(40)]
    warned = [k for k, m in enumerate(messages) if m]
    assert len(warned) == 1 and 'outside' in messages[warned[0]] and timing.watch.outside


def test_sample_timing_gives_arrival_intervals_and_schedules_the_median():
    # sample_period_s 0.1 until measured
    ctrl = make_controller(ControllerParameters(actuator=DEAD))
    timing = SampleTiming(ctrl)
    period = 1.0 / 30.0
    times = [k * period for k in range(14)]
    times[5] += 0.004   # a late frame
    del times[11]       # a lost frame, once the period is known
    got = [timing.arrive(t) for t in times]
    dts = [dt for dt, _ in got]
    assert dts[0] is None
    np.testing.assert_allclose(dts[1:], np.diff(times), rtol=0, atol=1e-12)
    assert dts[11] == pytest.approx(2 * period, abs=1e-12)  # the lost frame's time counts
    assert ctrl.period_s == pytest.approx(period, abs=1e-12)  # the median, not the gap
    assert all(message is None for _, message in got)  # 30 Hz is inside the range
    assert timing.arrive(times[-1]) == (None, None)  # the clock did not advance
    values = timing.values(0.1)
    assert values['sample_period_in_force_s'] == pytest.approx(period, abs=1e-12)
    assert values['sample_period_valid'] is True and values['samples_lost'] == 1
    assert values['sample_period_source'] == 'measured'


def test_sample_timing_before_any_measurement_uses_sample_period_s():
    ctrl = make_controller(ControllerParameters(mode='pi', actuator=DEAD, sample_period_s=0.2))
    values = SampleTiming(ctrl).values(0.2)
    assert values['measured_sample_period_s'] == 'unknown'
    assert values['sample_period_in_force_s'] == 0.2 and values['sample_period_valid'] is False
    assert values['sample_period_source'] == 'sample_period_s'


class WideRange:
    """A controller verified from 4 to 250 Hz (the shipped laws: 8 to 100 Hz)."""

    valid_period_range_s = (0.004, 0.25)

    def set_sample_period(self, period_s):
        self.period_s = period_s
        return 0.004 <= period_s <= 0.25


def test_a_new_controller_is_scheduled_on_the_period_measured_so_far():
    timing = SampleTiming(WideRange())
    for k in range(8):
        timing.arrive(k * 0.2)  # 5 Hz: valid for WideRange, not for the PI
    assert timing.period_s is None  # a median of 8 intervals at least (module doc)
    timing.arrive(8 * 0.2)
    assert not timing.watch.outside
    pi = make_controller(ControllerParameters(mode='pi', actuator=DEAD))
    message = timing.watch.attach(pi)
    assert pi.period_s == pytest.approx(0.2) and 'outside' in message and timing.watch.outside
    back = timing.watch.attach(WideRange())
    assert 'back inside' in back and not timing.watch.outside
