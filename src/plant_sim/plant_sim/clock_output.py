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

"""/clock from the plant's own simulation time (publish_clock), paced by the wall clock.

Glue between plant_sim.sim_clock.SimulationPacer and rclpy, split from
plant_node.py. The timer runs on the steady clock, so the plant never waits
on /clock itself (it is the one publishing it); everything else it stamps
comes from the pacer.
"""

import time

from builtin_interfaces.msg import Time
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg

from actuator_ros_utils import topics
from actuator_ros_utils.qos import CLOCK_PUB_QOS

from .sim_clock import SimulationPacer


class ClockOutput:
    """Holds the pacer, the /clock publisher and the wall-clock timer that calls `on_tick`."""

    def __init__(self, node, settings, on_tick):
        self.pacer = SimulationPacer(settings.clock_rate_hz, settings.camera_rate_hz,
                                     settings.real_time_factor)
        self._pub = node.create_publisher(ClockMsg, topics.CLOCK, CLOCK_PUB_QOS)
        self._wall_start = time.monotonic()
        node.create_timer(self.pacer.wall_period_s, on_tick,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def tick(self) -> int:
        """One clock step: the new simulation time [ns] (publish it after the physics)."""
        return self.pacer.tick(time.monotonic())

    def now_ns(self) -> int:
        """Return the simulation time now [ns], between ticks too (SimulationPacer.now_ns)."""
        return self.pacer.now_ns(time.monotonic())

    def publish(self, now_ns: int) -> None:
        sec, nanosec = divmod(int(now_ns), 1_000_000_000)
        self._pub.publish(ClockMsg(clock=Time(sec=sec, nanosec=nanosec)))

    def lag_s(self) -> float:
        """How far simulation time is behind real_time_factor x wall time since start [s]."""
        return self.pacer.lag_s(time.monotonic() - self._wall_start)
