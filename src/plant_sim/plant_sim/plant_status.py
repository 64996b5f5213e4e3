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

"""What the plant node reports on /diagnostics, counted without rclpy.

The node feeds `PlantStatus` with each frame tick and each pressure
command; `report()` (about once a second, from actuator_ros_utils'
DiagnosticsPublisher) returns (level, message, {key: value}) for the last
window: the frame rate published, frames dropped, how far the simulation is
behind the clock it follows, the safety cap and whether the last command
was clamped, the command-timeout state and the longest interval between
two applied commands, and the time from a frame to the
first command after it (the loop's latency as the plant sees it). All times in the node's time
base (ROS time, or the plant's own simulation time with publish_clock).
"""

import math
from typing import Optional

#: Published frame rate below this fraction of the set rate -> WARN.
MIN_RATE_FRACTION = 0.8
#: Simulation behind its clock by more than this many frame periods -> WARN.
MAX_LAG_PERIODS = 2.0
#: Faster than real time: frame -> command latency above this fraction of the frame
#: period (in simulated time) -> WARN, the loop then differs from the real-time one.
MAX_LATENCY_FRACTION = 0.1


class PlantStatus:
    """Counters of one reporting window plus the totals since start."""

    def __init__(self, camera_rate_hz: float, real_time_factor: float = 1.0):
        self.camera_rate_hz = float(camera_rate_hz)
        self.real_time_factor = float(real_time_factor)
        self.frames_published = 0
        self.frames_dropped = 0
        self.commands = 0
        self.commands_clamped = 0
        self.commands_ignored = 0
        self.last_command_clamped = False
        self.compressed_frames = 0
        self._compressed_bytes = 0
        self._compressed_s = 0.0
        self._window_start_s: Optional[float] = None
        self._window_frames = 0
        self._last_frame_s: Optional[float] = None
        self._max_interval_s = 0.0
        self._last_command_s: Optional[float] = None
        self._max_command_interval_s = 0.0
        self._awaiting_s: Optional[float] = None  # a frame not yet answered by a command
        self._latencies_s = []

    def frame(self, t_s: float, dropped: bool) -> None:
        """Count a frame tick at t_s [s]: published, or dropped (drop_probability)."""
        if self._window_start_s is None:
            self._window_start_s = t_s
        if dropped:
            self.frames_dropped += 1
            return
        self.frames_published += 1
        self._window_frames += 1
        self._awaiting_s = t_s
        if self._last_frame_s is not None:
            self._max_interval_s = max(self._max_interval_s, t_s - self._last_frame_s)
        self._last_frame_s = t_s

    def compressed(self, size_b: int, encode_s: float) -> None:
        """Count a compressed frame that went out: its size [B] and encoding time [s]."""
        self.compressed_frames += 1
        self._compressed_bytes += size_b
        self._compressed_s += encode_s

    def command(self, clamped: bool, ignored: bool, t_s: Optional[float] = None) -> None:
        """Count a pressure command at t_s [s]: applied (clamped or not) or ignored (not finite).

        The first command after a frame gives the frame -> command latency:
        the whole loop (frame transport, estimate, control, command transport).
        """
        if ignored:
            self.commands_ignored += 1
            return
        if t_s is not None and self._awaiting_s is not None:
            self._latencies_s.append(t_s - self._awaiting_s)
            self._awaiting_s = None
        if t_s is not None:
            if self._last_command_s is not None:
                self._max_command_interval_s = max(self._max_command_interval_s,
                                                   t_s - self._last_command_s)
            self._last_command_s = t_s
        self.commands += 1
        self.commands_clamped += bool(clamped)
        self.last_command_clamped = bool(clamped)

    def report(self, now_s: float, *, lag_s: float, safety_cap_pa: float, setpoint_pa: float,
               timed_out: bool, command_age_s: Optional[float], timeout_s: float):
        """(level, message, values) for the window that ends at now_s, then a new window."""
        start = self._window_start_s
        elapsed = now_s - start if start is not None else 0.0
        rate = self._window_frames / elapsed if elapsed > 0 else 0.0
        values = {
            'frame_rate_hz': rate, 'frame_rate_set_hz': self.camera_rate_hz,
            'frames_published': self.frames_published, 'frames_dropped': self.frames_dropped,
            'frame_interval_max_s': self._max_interval_s,
            'simulation_lag_s': lag_s, 'safety_cap_pa': safety_cap_pa,
            'setpoint_pa': setpoint_pa, 'last_command_clamped': self.last_command_clamped,
            'commands': self.commands, 'commands_clamped': self.commands_clamped,
            'command_interval_max_s': self._max_command_interval_s,
            'commands_ignored': self.commands_ignored,
            'command_timeout_s': timeout_s, 'command_timed_out': timed_out,
            'command_age_s': math.nan if command_age_s is None else command_age_s,
            'compressed_frames': self.compressed_frames,
            'frame_to_command_mean_s': (sum(self._latencies_s) / len(self._latencies_s)
                                        if self._latencies_s else math.nan),
            'frame_to_command_max_s': max(self._latencies_s, default=math.nan),
        }
        if self.compressed_frames:
            values['compressed_size_mean_b'] = self._compressed_bytes / self.compressed_frames
            values['compressed_encode_mean_ms'] = 1e3 * self._compressed_s / self.compressed_frames
        problems = []
        if timed_out:
            problems.append(f'no command for {timeout_s:g} s: setpoint at {setpoint_pa:g} Pa')
        if self.last_command_clamped:
            problems.append('last command clamped')
        # At least two frame periods of the set rate before judging the rate.
        if elapsed * self.camera_rate_hz >= 2 and rate < MIN_RATE_FRACTION * self.camera_rate_hz:
            problems.append(f'{rate:.3g} frames/s of {self.camera_rate_hz:g}')
        if lag_s > MAX_LAG_PERIODS / self.camera_rate_hz:
            problems.append(f'simulation {lag_s:.3g} s behind its clock')
        latency = values['frame_to_command_mean_s']
        if self.real_time_factor > 1.0 and latency > MAX_LATENCY_FRACTION / self.camera_rate_hz:
            problems.append(f'frame -> command {latency:.3g} s of simulated time at '
                            f'{self.real_time_factor:g}x real time: lower real_time_factor')
        self._window_start_s = now_s if start is not None else None
        self._window_frames = 0
        self._max_interval_s = 0.0
        self._max_command_interval_s = 0.0
        self._latencies_s = []
        if problems:
            return 'WARN', '; '.join(problems), values
        waiting = ' (no command yet)' if command_age_s is None else ''
        return 'OK', f'{rate:.3g} frames/s, setpoint {setpoint_pa:g} Pa{waiting}', values
