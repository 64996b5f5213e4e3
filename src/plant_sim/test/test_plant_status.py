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

"""PlantStatus: what /diagnostics says about frames, commands, lag and the command timeout."""

import math

import pytest

from plant_sim.plant_status import PlantStatus

REPORT = dict(lag_s=0.0, safety_cap_pa=60e3, setpoint_pa=8000.0, timed_out=False,
              command_age_s=0.05, timeout_s=0.5)


def frames(status, start_s, count, period_s, drop_every=0):
    for k in range(count):
        status.frame(start_s + k * period_s, bool(drop_every) and k % drop_every == 0)


def test_plant_status_rate_and_counts_per_window():
    status = PlantStatus(10.0)
    frames(status, 0.0, 11, 0.1, drop_every=5)  # frames 0, 5, 10 dropped
    level, message, values = status.report(1.0, **REPORT)
    assert level == 'OK' and 'frames/s' in message
    assert values['frames_published'] == 8 and values['frames_dropped'] == 3
    assert values['frame_rate_hz'] == pytest.approx(8.0)
    assert values['frame_interval_max_s'] == pytest.approx(0.2)
    frames(status, 1.1, 10, 0.1)
    assert status.report(2.0, **REPORT)[2]['frame_rate_hz'] == pytest.approx(10.0)


def test_plant_status_reports_the_longest_interval_between_applied_commands_per_window():
    status = PlantStatus(10.0)
    for t_s in (0.0, 0.1, 0.2, 0.7, 0.8):
        status.command(clamped=False, ignored=False, t_s=t_s)
    status.command(clamped=False, ignored=True, t_s=0.85)   # ignored: not a command applied
    assert status.report(1.0, **REPORT)[2]['command_interval_max_s'] == pytest.approx(0.5)
    status.command(clamped=False, ignored=False, t_s=1.1)   # spans the report: counts here
    status.command(clamped=False, ignored=False, t_s=1.2)
    assert status.report(2.0, **REPORT)[2]['command_interval_max_s'] == pytest.approx(0.3)
    assert status.report(3.0, **REPORT)[2]['command_interval_max_s'] == 0.0


def test_plant_status_warns_on_timeout_clamp_low_rate_and_lag():
    status = PlantStatus(10.0)
    frames(status, 0.0, 10, 0.1)
    status.command(clamped=True, ignored=False)
    status.command(clamped=False, ignored=True)  # an ignored NaN does not hide the clamp
    level, message, values = status.report(
        1.0, **dict(REPORT, timed_out=True, setpoint_pa=0.0, lag_s=0.5))
    assert level == 'WARN'
    for words in ('no command for 0.5 s', 'clamped', 'behind'):
        assert words in message
    assert values['last_command_clamped'] is True and values['command_timed_out'] is True
    counts = values['commands'], values['commands_clamped'], values['commands_ignored']
    assert counts == (1, 1, 1)
    status.command(clamped=False, ignored=False)
    frames(status, 1.0, 3, 0.4)  # 3 frames in 1.2 s at a set 10 Hz
    level, message, _ = status.report(2.2, **REPORT)
    assert level == 'WARN' and 'frames/s of 10' in message and 'clamped' not in message


def test_plant_status_frame_to_command_latency_counts_the_first_command_after_a_frame():
    status = PlantStatus(10.0)
    status.frame(1.0, False)
    status.command(False, False, 1.006)
    status.command(False, False, 1.05)  # a second command answers no new frame
    status.frame(1.1, True)  # a dropped frame is never answered
    status.frame(1.2, False)
    status.command(False, True, 1.203)  # ignored commands do not count
    status.command(False, False, 1.214)
    values = status.report(1.3, **REPORT)[2]
    assert values['frame_to_command_mean_s'] == pytest.approx(0.010)
    assert values['frame_to_command_max_s'] == pytest.approx(0.014)
    assert math.isnan(status.report(1.4, **REPORT)[2]['frame_to_command_mean_s'])


@pytest.mark.parametrize('rtf, latency_s, warned', [(1.0, 0.05, False), (2.0, 0.005, False),
                                                    (2.0, 0.02, True)])
def test_plant_status_warns_when_faster_than_real_time_stretches_the_latency(rtf, latency_s,
                                                                             warned):
    status = PlantStatus(10.0, real_time_factor=rtf)
    status.frame(1.0, False)
    status.command(False, False, 1.0 + latency_s)
    level, message, _ = status.report(1.1, **REPORT)
    assert (level == 'WARN' and 'lower real_time_factor' in message) is warned


def test_plant_status_before_any_frame_or_command():
    level, message, values = PlantStatus(10.0).report(0.0, **dict(REPORT, command_age_s=None))
    assert level == 'OK' and 'no command yet' in message
    assert values['frame_rate_hz'] == 0.0 and math.isnan(values['command_age_s'])
    assert values['compressed_frames'] == 0 and 'compressed_size_mean_b' not in values


def test_plant_status_compressed_frames_size_and_time():
    status = PlantStatus(10.0)
    status.compressed(30_000, 0.004)
    status.compressed(20_000, 0.002)
    values = status.report(1.0, **REPORT)[2]
    assert values['compressed_frames'] == 2
    assert values['compressed_size_mean_b'] == 25_000.0
    assert values['compressed_encode_mean_ms'] == pytest.approx(3.0)
