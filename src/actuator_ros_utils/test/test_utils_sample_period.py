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

"""Running estimate of the sample period: robust to late, lost and repeated samples."""

import numpy as np
import pytest

from actuator_ros_utils.sample_period import SamplePeriodEstimator


@pytest.mark.parametrize('period_s', [0.01, 1 / 30, 0.1])
def test_period_of_a_jittery_camera(period_s):
    rng = np.random.default_rng(1)
    times = np.arange(200) * period_s + rng.uniform(-0.1, 0.1, 200) * period_s
    est = SamplePeriodEstimator()
    for t in times:
        est.add(t)
    assert est.period_s == pytest.approx(period_s, rel=0.05)
    assert est.rate_hz == pytest.approx(1 / period_s, rel=0.05)
    assert est.gaps == 0 and est.lost == 0 and est.samples == 200


def test_none_until_enough_samples_then_follows_a_rate_change():
    est = SamplePeriodEstimator(window=8)
    assert est.add(0.0) is None and est.add(0.1) is None
    assert est.add(0.2) == pytest.approx(0.1)
    t = 0.2
    for _ in range(8):
        t += 1 / 30
        est.add(t)
    assert est.period_s == pytest.approx(1 / 30)


def test_lost_samples_are_counted_from_gaps_and_do_not_move_the_median():
    est = SamplePeriodEstimator()
    times = [k * 0.1 for k in range(20)]
    del times[10:13]                       # three frames lost
    del times[5]                           # one more
    for t in times:
        est.add(t)
    assert est.gaps == 2 and est.lost == 4
    assert est.period_s == pytest.approx(0.1)


def test_repeated_reordered_and_non_finite_times_are_ignored():
    est = SamplePeriodEstimator()
    for t in (0.0, 0.1, 0.2, 0.2, 0.15, float('nan'), 0.3):
        est.add(t)
    assert est.out_of_order == 3 and est.samples == 4
    assert est.period_s == pytest.approx(0.1)
    est.reset()
    assert est.period_s is None and est.samples == 0


@pytest.mark.parametrize('kwargs', [dict(window=0), dict(gap_factor=1.0), dict(min_samples=1)])
def test_bad_settings_are_refused(kwargs):
    with pytest.raises(ValueError):
        SamplePeriodEstimator(**kwargs)
