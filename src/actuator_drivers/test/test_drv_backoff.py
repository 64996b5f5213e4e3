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

"""Back-off schedule and replay pacing (pure)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from actuator_drivers.backoff import Backoff, BackoffParameters, RatePacer


def test_delays_double_up_to_the_ceiling_and_reset_on_success():
    backoff = Backoff(BackoffParameters(initial_s=0.5, factor=2.0, max_s=3.0))
    delays = [backoff.failed(now_s=0.0) for _ in range(6)]
    assert_allclose(delays, [0.5, 1.0, 2.0, 3.0, 3.0, 3.0], rtol=0, atol=1e-12)
    backoff.succeeded()
    assert backoff.failures == 0 and backoff.due(0.0)
    assert backoff.failed(10.0) == pytest.approx(0.5, abs=1e-12)


def test_due_only_after_the_delay():
    backoff = Backoff(BackoffParameters(initial_s=1.0, factor=2.0, max_s=10.0))
    assert backoff.due(0.0)
    backoff.failed(100.0)
    assert not backoff.due(100.999) and backoff.due(101.0)
    assert backoff.remaining_s(100.25) == pytest.approx(0.75, abs=1e-12)
    assert backoff.remaining_s(200.0) == 0.0


def test_a_very_long_outage_does_not_overflow():
    backoff = Backoff(BackoffParameters(initial_s=0.5, factor=10.0, max_s=60.0))
    assert backoff.delay_s(10_000) == 60.0


@pytest.mark.parametrize('kwargs, word', [
    ({'initial_s': 0.0}, 'initial_s'), ({'factor': 0.5}, 'factor'),
    ({'initial_s': 5.0, 'max_s': 1.0}, 'max_s'), ({'max_s': math.inf}, 'max_s'),
    ({'factor': True}, 'factor'), ({'initial_s': '1'}, 'initial_s'),
])
def test_bad_parameters_are_refused_with_the_name(kwargs, word):
    with pytest.raises(ValueError, match=word):
        BackoffParameters(**kwargs)


def test_numpy_numbers_are_parameters_like_any_real():
    params = BackoffParameters(initial_s=np.float32(0.5), factor=np.int64(2), max_s=np.float64(4))
    assert Backoff(params).delay_s(3) == 2.0


def test_pacer_keeps_the_rate_without_drift():
    pacer = RatePacer(10.0)
    assert pacer.wait_s(0.0) == 0.0
    taken = []
    now = 0.0
    for _ in range(50):
        now += pacer.wait_s(now)
        taken.append(now)
        pacer.mark(now)
        now += 0.013  # time spent publishing must not shift the next deadline
    assert_allclose(taken, [0.1 * k for k in range(50)], rtol=0, atol=1e-9)


def test_pacer_restarts_after_a_stall_instead_of_bursting():
    pacer = RatePacer(10.0)
    pacer.mark(0.0)
    pacer.mark(5.0)  # 5 s late: start again from here
    assert pacer.wait_s(5.0) == pytest.approx(0.1, abs=1e-12)


@pytest.mark.parametrize('rate', [0.0, -1.0, math.nan, math.inf])
def test_pacer_refuses_a_bad_rate(rate):
    with pytest.raises(ValueError, match='rate_hz'):
        RatePacer(rate)
