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

"""Simulation time of a plant that publishes /clock itself (no rclpy).

With `publish_clock` the plant is the graph's clock: it does not follow any
clock, it defines one. `SimulationPacer` counts simulated time in integer
nanoseconds, in fixed steps of 1/clock_rate_hz; the node calls `tick()` from
a wall-clock (steady) timer every step / real_time_factor seconds, advances
the physics to the returned time and publishes it on /clock. Frames are due
at k * frame_period (k = 1, 2, ...), exactly, whatever the clock step:
before advancing the physics to a time, the node asks `due_frame(time)`.

A tick that comes late (a loaded machine) still advances one step: the
simulation then runs slower than real_time_factor instead of jumping ahead,
so every node on simulation time sees the same, uninterrupted time line.
`lag_s(wall_elapsed_s)` says how far it fell behind.

Between two ticks simulated time flows on with the wall clock
(`now_ns(wall_s)`, at most one step beyond the last tick): a command that
arrives 6 ms after a frame acts 6 ms x real_time_factor after it in
simulated time, as it would act 6 ms after it in real time. Message
latencies therefore scale with real_time_factor (docs/plant_sim.md).
"""

from typing import Optional

_NS = 1_000_000_000


def _period_ns(rate_hz: float, name: str) -> int:
    rate_hz = float(rate_hz)
    if not rate_hz > 0.0 or rate_hz == float('inf'):
        raise ValueError(f'{name} must be a finite number > 0, got {rate_hz!r}')
    return max(int(round(_NS / rate_hz)), 1)


class SimulationPacer:
    """Fixed-step simulated time with a frame schedule (integer nanoseconds from 0)."""

    def __init__(self, clock_rate_hz: float, camera_rate_hz: float,
                 real_time_factor: float = 1.0):
        self._step_ns = _period_ns(clock_rate_hz, 'clock_rate_hz')
        if not 0.0 < float(real_time_factor) < float('inf'):
            raise ValueError(f'real_time_factor must be a finite number > 0, '
                             f'got {real_time_factor!r}')
        self.real_time_factor = float(real_time_factor)
        self._now_ns = 0
        self._tick_wall_s = None
        self._frame_ns = _period_ns(camera_rate_hz, 'camera_rate_hz')
        self._next_frame_ns = self._frame_ns

    @property
    def time_ns(self) -> int:
        return self._now_ns

    @property
    def time_s(self) -> float:
        return self._now_ns / _NS

    @property
    def step_s(self) -> float:
        """Simulated time per tick [s]."""
        return self._step_ns / _NS

    @property
    def wall_period_s(self) -> float:
        """Wall-clock period of the timer that calls tick() [s]."""
        return self.step_s / self.real_time_factor

    def set_camera_rate(self, camera_rate_hz: float) -> None:
        """Set a new frame rate from now on: frames continue at last frame + k new periods."""
        period = _period_ns(camera_rate_hz, 'camera_rate_hz')
        last = self._next_frame_ns - self._frame_ns
        self._frame_ns = period
        # The first of last + k * period still in the future (k >= 1).
        self._next_frame_ns = last + period * max((self._now_ns - last) // period + 1, 1)

    def now_ns(self, wall_s: float) -> int:
        """Return the simulated time at wall-clock time wall_s [s] (monotonic).

        That is the last tick plus the wall time since, times real_time_factor, at most one
        step beyond it.
        """
        if self._tick_wall_s is None:
            return self._now_ns
        since_ns = round((wall_s - self._tick_wall_s) * self.real_time_factor * _NS)
        return self._now_ns + min(max(since_ns, 0), self._step_ns)

    def tick(self, wall_s: Optional[float] = None) -> int:
        """Advance one step, at wall-clock time wall_s [s] (monotonic); the new time [ns]."""
        self._tick_wall_s = wall_s
        self._now_ns += self._step_ns
        return self._now_ns

    def due_frame(self, upto_ns: int) -> Optional[int]:
        """Take the frame time [ns] due at or before upto_ns, once (then the next is due), or None.

        The node asks before advancing the physics to upto_ns, so the frame
        shows the plant exactly at its time. If several are due (frames
        faster than the clock), the latest.
        """
        if self._next_frame_ns > upto_ns:
            return None
        behind = (upto_ns - self._next_frame_ns) // self._frame_ns
        frame = self._next_frame_ns + behind * self._frame_ns
        self._next_frame_ns = frame + self._frame_ns
        return frame

    def lag_s(self, wall_elapsed_s: float) -> float:
        """How far simulated time is behind real_time_factor x wall_elapsed_s (>= 0) [s]."""
        return max(wall_elapsed_s * self.real_time_factor - self.time_s, 0.0)


class ClockFollower:
    """Without publish_clock: the simulation follows a clock it does not own (ROS time).

    `advance_s(now_s, sim_time_s)` says how far to advance the simulator
    (its time counts from the node's start_s; None or 0, as a node on
    use_sim_time reads before the first /clock: from the first time it
    sees). After a stall (a suspended process, a paused /clock) it catches up
    at most max_catch_up_s and skips the rest, so one late tick does not run
    minutes of physics at once.
    """

    def __init__(self, start_s: Optional[float], max_catch_up_s: float = 5.0):
        self._start_s = float(start_s) if start_s else None
        self.max_catch_up_s = float(max_catch_up_s)
        self.skipped_s = 0.0  # total simulated time skipped after stalls

    def lag_s(self, now_s: float, sim_time_s: float) -> float:
        """How far the simulation is behind the clock it follows (>= 0) [s]."""
        if self._start_s is None:
            return 0.0
        return max(now_s - self._start_s - sim_time_s, 0.0)

    def advance_s(self, now_s: float, sim_time_s: float) -> float:
        """Seconds to advance the simulator to now_s; skips (and counts) beyond the bound."""
        if self._start_s is None:
            if not now_s > 0.0:
                return 0.0  # no clock yet
            self._start_s = now_s - sim_time_s
        lag = now_s - self._start_s - sim_time_s
        if lag > self.max_catch_up_s:
            skipped = lag - self.max_catch_up_s
            self.skipped_s += skipped
            self._start_s += skipped
            lag = self.max_catch_up_s
        return max(lag, 0.0)
