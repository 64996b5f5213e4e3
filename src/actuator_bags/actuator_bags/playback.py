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

"""Timing and QoS of bag playback (no rclpy).

Each message gets an absolute deadline on the monotonic clock,
`t0 + (stamp - bag_start - start_offset) / rate`, computed from its recorded
timestamp, so delays (a slow publish, a late wake-up) never accumulate the
way chained `sleep(dt)` calls would. The bag's time at a moment of playback
(what `--clock` publishes) is `bag_start + start_offset + elapsed * rate`.

The QoS a topic is played with follows rosbag2's player
(`Rosbag2QoS::adapt_offer_to_recorded_offers`): the recorded profile when
every recorded publisher offered the same one (history and lifespan aside),
with rosbag2's default history (keep last 10); otherwise, and when nothing
was recorded, rosbag2's default offer (reliable, volatile, keep last 10).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from rosbags.interfaces import QosDurability, QosLiveliness, QosReliability

#: rmw's default depth, rosbag2's default history for playback (keep last 10).
DEFAULT_DEPTH = 10
#: durations at or above this are "infinite" (rmw's 2^63-1 ns and the Foxy-era
#: Fast DDS / Connext infinities {0x7FFFFFFF s, ...} recorded by old bags).
_INFINITE_NS = 0x7FFFFFFF * 1_000_000_000


@dataclass(frozen=True)
class PlaybackTiming:
    """Where playback starts in the bag and how fast it runs."""

    bag_start_ns: int
    start_offset_s: float = 0.0
    rate: float = 1.0

    def __post_init__(self):
        if not self.rate > 0:
            raise ValueError(f'rate must be > 0, got {self.rate}')
        if self.start_offset_s < 0:
            raise ValueError(f'start offset must be >= 0 s, got {self.start_offset_s}')

    def due_s(self, stamp_ns: int):
        """Seconds after playback start at which the message is due; None if skipped."""
        since_start_s = (stamp_ns - self.bag_start_ns) * 1e-9 - self.start_offset_s
        if since_start_s < -1e-9:
            return None
        return max(0.0, since_start_s) / self.rate

    def bag_time_ns(self, elapsed_s: float) -> int:
        """Return the bag's time `elapsed_s` seconds (wall) after playback started."""
        return int(self.bag_start_ns + round((self.start_offset_s + elapsed_s * self.rate) * 1e9))


class DeadlineClock:
    """Waits for deadlines measured from `start()` on a monotonic clock.

    Sleeps until shortly before the deadline, then polls, so the wake-up error
    stays well under a millisecond on an idle machine.
    """

    def __init__(self, clock=time.monotonic, sleep=time.sleep, spin_margin_s: float = 0.002):
        self._clock = clock
        self._sleep = sleep
        self._margin_s = spin_margin_s
        self.t0 = None

    def start(self) -> None:
        self.t0 = self._clock()

    def elapsed_s(self) -> float:
        return self._clock() - self.t0

    def wait_until(self, due_s: float, should_stop=lambda: False) -> bool:
        """Block until t0 + due_s; False if should_stop() became true first."""
        deadline = self.t0 + due_s
        while True:
            if should_stop():
                return False
            remaining = deadline - self._clock()
            if remaining <= 0:
                return True
            self._sleep(min(remaining - self._margin_s, 0.1) if remaining > self._margin_s
                        else 0.0)


class ClockTicks:
    """Due times of `/clock` messages at `hz` from playback start (0, 1/hz, 2/hz, ...)."""

    def __init__(self, hz: float):
        if not hz > 0:
            raise ValueError(f'clock rate must be > 0 Hz, got {hz}')
        self.period_s = 1.0 / hz
        self._k = 0

    def reset(self) -> None:
        self._k = 0

    def due_before(self, due_s: float):
        """Tick times not later than `due_s` that have not been taken yet, in order."""
        while self._k * self.period_s <= due_s + 1e-12:
            yield self._k * self.period_s
            self._k += 1


@dataclass(frozen=True)
class OfferQos:
    """A publisher QoS as plain values: rmw enum ints, durations in ns (None = default)."""

    history: int = 1                       # keep last
    depth: int = DEFAULT_DEPTH
    reliability: int = QosReliability.RELIABLE.value
    durability: int = QosDurability.VOLATILE.value
    deadline_ns: int | None = None
    lifespan_ns: int | None = None
    liveliness: int = QosLiveliness.AUTOMATIC.value
    lease_ns: int | None = None
    avoid_ros_namespace_conventions: bool = False


def _ns(qos_time):
    ns = int(qos_time.sec) * 1_000_000_000 + int(qos_time.nsec)
    return None if ns <= 0 or ns >= _INFINITE_NS else ns


def _compatibility_key(qos) -> tuple:
    """Return what rosbag2 compares: all but history and lifespan."""
    return (qos.reliability, qos.durability, _ns(qos.deadline), qos.liveliness,
            _ns(qos.liveliness_lease_duration))


def playback_qos(offered) -> tuple:
    """Choose the QoS to publish a topic with, as rosbag2's player does (see the module doc).

    Return (OfferQos, warning or '') for a topic recorded with these offered profiles
    (rosbags Qos).
    """
    offered = list(offered)
    if not offered:
        return OfferQos(), ''
    if len({_compatibility_key(q) for q in offered}) > 1:
        return OfferQos(), ('its recorded publishers offered different QoS; playing with '
                            "rosbag2's default (reliable, volatile, keep last 10)")
    q = offered[0]
    reliability = q.reliability.value if q.reliability in (
        QosReliability.RELIABLE, QosReliability.BEST_EFFORT) else QosReliability.RELIABLE.value
    durability = q.durability.value if q.durability in (
        QosDurability.TRANSIENT_LOCAL, QosDurability.VOLATILE) else QosDurability.VOLATILE.value
    liveliness = q.liveliness.value if q.liveliness in (
        QosLiveliness.AUTOMATIC, QosLiveliness.MANUAL_BY_TOPIC) \
        else QosLiveliness.AUTOMATIC.value
    return OfferQos(1, DEFAULT_DEPTH, reliability, durability, _ns(q.deadline), _ns(q.lifespan),
                    liveliness, _ns(q.liveliness_lease_duration),
                    bool(q.avoid_ros_namespace_conventions)), ''
