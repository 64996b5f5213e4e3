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

"""The camera's capture loop (pure): back-off, pacing, skips, loss and end of a replay."""

import numpy as np
import pytest

from actuator_drivers.backoff import BackoffParameters
from actuator_drivers.camera_driver import CameraDriver
from actuator_drivers.frame_source import Capture, EndOfStream, SourceError

BACKOFF = BackoffParameters(initial_s=0.5, factor=2.0, max_s=4.0)


class ScriptedSource:
    """A frame source whose open() and read() outcomes are scripted."""

    description = 'scripted'

    def __init__(self, opens=(), reads=(), live=False):
        self.opens, self.reads, self.paced_by_source = list(opens), list(reads), live
        self.closed = 0

    def open(self):
        outcome = self.opens.pop(0) if self.opens else 'ok'
        if outcome != 'ok':
            raise SourceError(outcome)

    def read(self, stamp):
        outcome = self.reads.pop(0) if self.reads else 'frame'
        if outcome == 'lost':
            raise SourceError('gone')
        if outcome == 'end':
            raise EndOfStream('done')
        if outcome == 'bad':
            return Capture(None, stamp(), 'bad bytes')
        return Capture(np.zeros((4, 6, 3), np.uint8), stamp())

    def close(self):
        self.closed += 1


def driver_for(source, rate_hz=10.0, **kwargs):
    return CameraDriver(source, rate_hz, stamp=lambda: 'stamp', backoff=BACKOFF, **kwargs)


def test_missing_source_is_retried_with_growing_delays_never_in_a_tight_loop():
    driver = driver_for(ScriptedSource(opens=['unplugged', 'unplugged', 'ok']))
    first = driver.poll(0.0)
    assert first.kind == 'open_failed' and first.message == 'unplugged'
    assert first.retry_in_s == 0.5 and driver.wait_s(0.0) == pytest.approx(0.5)
    assert driver.poll(0.4) is None  # not due: nothing is tried
    assert driver.poll(0.5).retry_in_s == 1.0
    assert driver.poll(1.2) is None
    assert driver.poll(1.5).kind == 'opened'
    assert driver.counters.failed_opens == 2 and driver.counters.opens == 1


def test_replay_is_paced_at_the_rate():
    driver = driver_for(ScriptedSource(), rate_hz=10.0)
    assert driver.poll(0.0).kind == 'opened'
    assert driver.poll(0.0).kind == 'frame'
    assert driver.poll(0.05) is None and driver.wait_s(0.05) == pytest.approx(0.05)
    times = [0.0]
    now = 0.05
    while len(times) < 5:
        now += driver.wait_s(now)  # sleep as the node's capture thread does
        event = driver.poll(now)
        assert event.kind == 'frame' and event.stamp == 'stamp'
        times.append(now)
    np.testing.assert_allclose(times, [0.0, 0.1, 0.2, 0.3, 0.4], atol=1e-9)


def test_live_source_paces_itself():
    driver = driver_for(ScriptedSource(live=True), rate_hz=1.0)
    driver.poll(0.0)
    assert [driver.poll(0.0).kind for _ in range(3)] == ['frame'] * 3
    assert driver.wait_s(0.0) == 0.0


def test_bad_frames_are_skipped_and_counted():
    driver = driver_for(ScriptedSource(reads=['bad', 'frame', 'bad'], live=True))
    driver.poll(0.0)
    kinds = [driver.poll(0.0).kind for _ in range(3)]
    assert kinds == ['skipped', 'frame', 'skipped']
    assert driver.counters.skipped == 2 and driver.counters.frames == 1
    assert driver.counters.last_problem == 'bad bytes'


def test_lost_device_is_closed_and_reopened_after_back_off():
    source = ScriptedSource(opens=['ok', 'still gone', 'ok'], reads=['frame', 'lost'], live=True)
    driver = driver_for(source)
    driver.poll(0.0)
    assert driver.poll(0.0).kind == 'frame'
    lost = driver.poll(1.0)
    assert lost.kind == 'lost' and lost.retry_in_s == 0.5 and source.closed == 1
    assert not driver.is_open and driver.counters.state == 'source lost'
    assert driver.poll(1.5).kind == 'open_failed'
    assert driver.poll(2.5).kind == 'opened'
    assert driver.poll(2.5).kind == 'frame'


def test_end_of_replay_stops_the_loop():
    driver = driver_for(ScriptedSource(reads=['end'], live=True))
    driver.poll(0.0)
    assert driver.poll(0.0).kind == 'ended'
    assert driver.ended and driver.wait_s(0.0) == float('inf') and driver.poll(9.0) is None


def test_frames_are_resized_to_the_requested_size():
    driver = driver_for(ScriptedSource(live=True), width_px=12, height_px=8)
    driver.poll(0.0)
    assert driver.poll(0.0).image.shape == (8, 12, 3)
