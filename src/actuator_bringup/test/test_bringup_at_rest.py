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

"""When the loop is at rest before the first step: the rule, and the runner that waits for it."""

import math
import types

import pytest

from actuator_bringup import experiment
from actuator_bringup.at_rest import (REST_MAX_S, REST_TOLERANCE_PA, REST_WINDOW_S,
                                      RestMonitor)

PERIOD_S = 0.1


def falling(rest_pa=2059.0, start_pa=2469.0, tau_s=0.4):
    """Return a command falling to rest as a fresh controller's does [Pa] of t [s]."""
    return lambda t: rest_pa + (start_pa - rest_pa) * math.exp(-t / tau_s)


def test_the_window_must_be_covered_and_still():
    monitor = RestMonitor()
    command = falling()
    at_rest_from = None
    for k in range(60):
        t = k * PERIOD_S
        monitor.add(t, command(t))
        if at_rest_from is None and monitor.at_rest(t):
            at_rest_from = t
    # At rest once a window's fall is at most the tolerance: 2059 + 410 e^{-t/0.4} falls by
    # 410 e^{-t/0.4} (1 - e^{-0.5/0.4}) over the window from t, i.e. <= 20 Pa from t = 1.07 s.
    want = -0.4 * math.log(REST_TOLERANCE_PA / (410.0 * (1.0 - math.exp(-REST_WINDOW_S / 0.4))))
    assert want == pytest.approx(1.07, abs=0.01)
    assert at_rest_from == pytest.approx(want + REST_WINDOW_S, abs=PERIOD_S + 1e-9)
    # A stream that stopped is no rest, nor is a window not yet covered.
    assert not monitor.at_rest(59 * PERIOD_S + 2 * REST_WINDOW_S)
    fresh = RestMonitor()
    for k in range(4):
        fresh.add(k * PERIOD_S, 2000.0)
    assert fresh.span_pa(3 * PERIOD_S) == math.inf
    fresh.add(0.5, 2000.0)
    assert fresh.span_pa(0.5) == 0.0 and fresh.at_rest(0.5)
    fresh.add(0.6, math.nan)
    assert not fresh.at_rest(0.6)
    with pytest.raises(ValueError):
        RestMonitor(window_s=0.0)


class RestDriver:
    """The runner's node as _rest_before_step reads it, on a clock of its own."""

    def __init__(self, command, running=lambda t: True):
        self.ticks, self.command, self.running = 0, command, running     # 10 ms ticks
        self.rest = RestMonitor()

    @property
    def now_s(self):
        return self.ticks * 0.01

    def spin_for(self, seconds):
        for _ in range(max(1, round(seconds / 0.01))):
            self.ticks += 1
            if self.ticks % 10 == 0:                      # a command every PERIOD_S
                self.rest.add(self.now_s, self.command(self.now_s))

    def loop_running(self, _node):
        return self.running(self.now_s)

    def commands_at_rest(self):
        return self.rest.at_rest(self.now_s)

    def commands_span_pa(self):
        return self.rest.span_pa(self.now_s)


@pytest.fixture
def fake_clock(monkeypatch):
    def install(driver):
        monkeypatch.setattr(experiment, 'time', types.SimpleNamespace(
            monotonic=lambda: driver.now_s))
    return install


def test_the_runner_holds_reference_0_until_the_loop_is_at_rest(fake_clock):
    driver = RestDriver(falling())
    fake_clock(driver)
    logged = []
    graph = types.SimpleNamespace(controlling=('controller',))
    experiment._rest_before_step(driver, [], graph, {}, logged.append)
    assert driver.now_s == pytest.approx(1.6, abs=0.06)     # the first sample at rest, above
    assert driver.commands_at_rest() and not logged
    # A loop already at rest: PRE_STEP_S, no more.
    steady = RestDriver(lambda t: 2059.0)
    fake_clock(steady)
    steady.spin_for(1.0)
    start = steady.now_s
    experiment._rest_before_step(steady, [], graph, {}, logged.append)
    assert steady.now_s - start == pytest.approx(experiment.PRE_STEP_S, abs=0.06)


def test_a_loop_that_never_comes_to_rest_gets_its_step_after_rest_max_s(fake_clock):
    noisy = RestDriver(lambda t: 2059.0 + 50.0 * (-1) ** round(t / PERIOD_S))
    fake_clock(noisy)
    logged = []
    experiment._rest_before_step(noisy, [], types.SimpleNamespace(controlling=()), {},
                                 logged.append)
    assert noisy.now_s == pytest.approx(REST_MAX_S, abs=0.06)
    assert len(logged) == 1 and 'still moved by 100 Pa' in logged[0], logged


def test_a_break_in_the_loop_starts_the_rest_again(fake_clock, monkeypatch):
    # The loop stops reporting running between 0.3 and 0.35 s: readiness is waited for again
    # (here at once) and the rest starts over from there.
    driver = RestDriver(lambda t: 2059.0, running=lambda t: not 0.3 <= t < 0.35)
    fake_clock(driver)
    waited = []
    monkeypatch.setattr(experiment, '_wait_until_ready',
                        lambda *args: waited.append(driver.now_s))
    experiment._rest_before_step(driver, [], types.SimpleNamespace(controlling=('c',)), {},
                                 lambda _line: None)
    assert len(waited) == 1 and driver.now_s >= waited[0] + experiment.PRE_STEP_S - 1e-9
