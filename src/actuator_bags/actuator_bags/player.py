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

"""Bag playback over rclpy: the `Player` and `play(options)` behind `play`.

The player opens the bag read-only (bag_reader.Bag), creates one publisher
per topic whose type is installed (message_types: only interface packages
the ament index lists), with the QoS rosbag2 would offer
(playback.playback_qos), and publishes the serialized messages as recorded
(no decode), each at its deadline (playback.PlaybackTiming/DeadlineClock).
A topic whose type is not installed is skipped with one warning line naming
topic and type. Counts read that differ from metadata.yaml are reported.
`--clock` publishes rosgraph_msgs/Clock on /clock from the bag's time.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

from rclpy.time_source import CLOCK_TOPIC

from actuator_bags.bag_format import BagError
from actuator_bags.bag_reader import Bag
from actuator_bags.cli import init_rclpy
from actuator_bags.message_types import UnknownType, message_class
from actuator_bags.playback import ClockTicks, DeadlineClock, PlaybackTiming, playback_qos

#: how long the player waits at the end for reliable subscribers by default [ms].
DEFAULT_ACK_TIMEOUT_MS = 2000
#: a wait for the next message longer than this [s] is announced with one line.
LONG_WAIT_S = 10.0
#: the most a `starting_time` before the first message is honoured (bag time) [ns].
MAX_LEAD_NS = 3600 * 10**9


@dataclass(frozen=True)
class PlayOptions:
    """What `play` was asked to do (see play.build_parser for the flags)."""

    bag: str
    rate: float = 1.0
    loop: bool = False
    topics: tuple = ()
    start_offset_s: float = 0.0
    clock_hz: float = 0.0
    delay_s: float = 0.0
    wait_for_all_acked_ms: int | None = None   # None: DEFAULT_ACK_TIMEOUT_MS, 0: forever
    wait_for_subscribers_s: float = 0.0


@dataclass
class PlayResult:
    published: dict = field(default_factory=dict)    # topic -> messages published
    skipped: dict = field(default_factory=dict)      # topic -> why it was not played
    warnings: list = field(default_factory=list)
    error: str | None = None
    error_code: int = 1
    clock_messages: int = 0
    started_s: float | None = None      # time.monotonic() when the first pass started

    @property
    def total(self) -> int:
        return sum(self.published.values())


def _qos_profile(offer):
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)
    extra = {}
    for key, ns in (('deadline', offer.deadline_ns), ('lifespan', offer.lifespan_ns),
                    ('liveliness_lease_duration', offer.lease_ns)):
        if ns is not None:
            extra[key] = Duration(nanoseconds=ns)
    return QoSProfile(history=HistoryPolicy(offer.history), depth=offer.depth,
                      reliability=ReliabilityPolicy(offer.reliability),
                      durability=DurabilityPolicy(offer.durability),
                      liveliness=LivelinessPolicy(offer.liveliness),
                      avoid_ros_namespace_conventions=offer.avoid_ros_namespace_conventions,
                      **extra)


class Player:
    """Publishers for a bag on `node`; `run()` plays it. BagError if nothing can be played."""

    def __init__(self, node, options: PlayOptions):
        self.node = node
        self.options = options
        self.result = PlayResult()
        self.bag = Bag(options.bag)
        try:
            self._create_publishers()
        except BagError:
            self.bag.close()
            raise

    def _create_publishers(self) -> None:
        topics = self.bag.topics
        unknown = sorted(set(self.options.topics) - set(topics))
        if unknown:
            raise BagError(f'topic(s) not in the bag: {", ".join(unknown)}; it has: '
                           f'{", ".join(sorted(topics))}')
        wanted = set(self.options.topics) if self.options.topics else set(topics)
        if self.options.clock_hz > 0:
            wanted.discard(CLOCK_TOPIC)    # --clock replaces a recorded /clock, as rosbag2
        self.publishers = {}
        for name in sorted(wanted):
            topic = topics[name]
            if topic.serialization_format != 'cdr':
                self.result.skipped[name] = (f"serialization format "
                                             f"'{topic.serialization_format}' is not cdr")
                continue
            try:
                cls = message_class(topic.msgtype)
            except UnknownType as exc:
                self.result.skipped[name] = f'type {exc}'
                continue
            offer, note = playback_qos(topic.offered_qos)
            try:
                self.publishers[name] = self.node.create_publisher(cls, name,
                                                                   _qos_profile(offer))
            except Exception as exc:  # noqa: BLE001 - rclpy's refusal of a name, one line
                why = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
                self.result.skipped[name] = f'not a valid ROS topic name ({why})'
                continue
            if note:
                self.result.warnings.append(f'{name}: {note}')
        for name, why in self.result.skipped.items():
            self.result.warnings.insert(0, f'skipping topic {name} ({topics[name].msgtype}): '
                                           f'{why}')
        if not self.publishers:
            raise BagError(f'nothing to play in {self.bag.path}: ' + (
                '; '.join(f'{n}: {w}' for n, w in self.result.skipped.items())
                or 'no topic selected'))
        self.clock_pub = None
        if self.options.clock_hz > 0:
            from rclpy.qos import QoSProfile, ReliabilityPolicy
            from rosgraph_msgs.msg import Clock
            self._Clock = Clock
            # rclcpp::ClockQoS: keep last 1, best effort (what every time source takes)
            self.clock_pub = self.node.create_publisher(
                Clock, CLOCK_TOPIC, QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))

    def close(self) -> None:
        self.bag.close()

    def wait_for_subscribers(self, timeout_s: float, should_stop=lambda: False) -> bool:
        """Block until every publisher has a matched subscription (or the timeout)."""
        clock = DeadlineClock()
        clock.start()
        while not all(p.get_subscription_count() > 0 for p in self.publishers.values()):
            if clock.elapsed_s() >= timeout_s or should_stop():
                return False
            clock.wait_until(clock.elapsed_s() + 0.01)
        return True

    def _publish_clock(self, timing, elapsed_s) -> None:
        ns = timing.bag_time_ns(elapsed_s)
        msg = self._Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
        self.clock_pub.publish(msg)
        self.result.clock_messages += 1

    def run(self, should_stop=lambda: False) -> PlayResult:
        """Play (in a loop if asked) until the end, should_stop() or a damaged file."""
        opts = self.options
        first_pass = True
        while True:
            clock = DeadlineClock()
            clock.start()
            if opts.delay_s > 0 and not clock.wait_until(opts.delay_s, should_stop):
                break
            try:
                finished = self._play_once(should_stop, count_check=first_pass)
            except BagError as exc:
                self.result.error, self.result.error_code = str(exc), exc.exit_code
                break
            first_pass = False
            if not (opts.loop and finished) or should_stop():
                break
        return self.result

    def _start_ns(self, first_ns: int) -> int:
        """Return the bag time playback starts from.

        That is `starting_time` if it lies before the first message by at most the bag's
        duration (and MAX_LEAD_NS), else the first message (also when a wrong
        `starting_time` lies after it); a `starting_time` ignored is one line (0, or years
        before the first message, would mean waiting silently).
        """
        meta = self.bag.metadata
        lead = first_ns - meta.start_ns
        if lead <= 0 or not meta.message_count:
            return first_ns
        if lead <= min(meta.duration_ns, MAX_LEAD_NS):
            return meta.start_ns
        self._say(f'starting_time in metadata.yaml ({meta.start_ns} ns) lies {lead * 1e-9:.0f} '
                  's before the first message; playing from the first message')
        return first_ns

    def _say(self, line: str) -> None:
        if line not in self.result.warnings:
            self.result.warnings.append(line)
            if self.notify is not None:
                self.notify(line)
                self.said.add(line)

    notify = None              # callable(line): a warning to show at once (play() sets it)
    said = frozenset()         # the warnings notify() showed already

    def _play_once(self, should_stop, count_check: bool) -> bool:
        messages = self.bag.messages(self.publishers)
        first = next(messages, None)
        if first is None:
            return True
        meta = self.bag.metadata
        end_ns = meta.start_ns + meta.duration_ns
        timing = PlaybackTiming(self._start_ns(first.timestamp_ns), self.options.start_offset_s,
                                self.options.rate)
        shift_ns, previous_ns = 0, first.timestamp_ns
        ticks = ClockTicks(self.options.clock_hz) if self.clock_pub else None
        read = {}
        clock = DeadlineClock()
        clock.start()
        if self.result.started_s is None:
            self.result.started_s = clock.t0
        msg = first
        while msg is not None:
            read[msg.topic] = read.get(msg.topic, 0) + 1
            gap_ns = msg.timestamp_ns - previous_ns
            if gap_ns > 10**9 and msg.timestamp_ns > end_ns + 10**9:
                # a stamp after the end metadata.yaml gives: a lie, not a pause to wait out
                self._say(f'{msg.topic}: a message at {msg.timestamp_ns} ns lies '
                          f'{(msg.timestamp_ns - end_ns) * 1e-9:.0f} s after the end '
                          'metadata.yaml gives; played without waiting')
                shift_ns += gap_ns
            previous_ns = msg.timestamp_ns
            due_s = timing.due_s(msg.timestamp_ns - shift_ns)
            if due_s is not None and due_s - clock.elapsed_s() > LONG_WAIT_S:
                self._say(f'waiting {due_s - clock.elapsed_s():.0f} s for the next message '
                          f'({msg.topic} at {msg.timestamp_ns} ns), as the bag says')
            if due_s is not None:
                for tick_s in (ticks.due_before(due_s) if ticks else ()):
                    if not clock.wait_until(tick_s, should_stop):
                        return False
                    self._publish_clock(timing, tick_s)
                if not clock.wait_until(due_s, should_stop):
                    return False
                self.publishers[msg.topic].publish(msg.data)
                self.result.published[msg.topic] = self.result.published.get(msg.topic, 0) + 1
            msg = next(messages, None)
        if count_check:
            self.result.warnings += self.bag.count_mismatches(read, self.publishers)
        return True

    def wait_for_acks(self, timeout_ms: int | None) -> None:
        """Let reliable subscribers take the last messages (0: wait as long as it takes)."""
        from rclpy.duration import Duration
        timeout_ms = DEFAULT_ACK_TIMEOUT_MS if timeout_ms is None else timeout_ms
        for pub in self.publishers.values():
            if timeout_ms == 0:
                while not pub.wait_for_all_acked(Duration(seconds=1.0)):
                    pass
            else:
                pub.wait_for_all_acked(Duration(nanoseconds=int(timeout_ms * 1e6)))


def play(options: PlayOptions, args=None, out=sys.stdout, err=sys.stderr) -> int:
    """Play a bag as the `play` executable does; returns the exit code."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    init_rclpy('play', args)
    node = rclpy.create_node('player')
    player = None
    code = 0

    def stopped():
        return not rclpy.ok()
    try:
        player = Player(node, options)
        player.notify = lambda line: print(f'play: WARNING {line}', file=err, flush=True)
        player.said = set()
        for line in player.result.warnings:
            print(f'play: WARNING {line}', file=err, flush=True)
        del player.result.warnings[:]
        if options.wait_for_subscribers_s > 0 and not player.wait_for_subscribers(
                options.wait_for_subscribers_s, stopped):
            print(f'play: WARNING not every topic had a subscriber after '
                  f'{options.wait_for_subscribers_s:g} s; playing anyway', file=err, flush=True)
        result = player.run(stopped)
        for line in result.warnings:
            if line not in player.said:
                print(f'play: WARNING {line}', file=err, flush=True)
        if rclpy.ok():
            player.wait_for_acks(options.wait_for_all_acked_ms)
        per_topic = ', '.join(f'{t}: {n}' for t, n in sorted(result.published.items()))
        print(f'play: published {result.total} messages ({per_topic or "none"}) from '
              f'{Path(options.bag)}', file=out, flush=True)
        if result.error:
            print(f'play: ERROR {result.error}', file=err, flush=True)
            code = result.error_code
    except BagError as exc:
        print(f'play: ERROR {exc}', file=err, flush=True)
        code = exc.exit_code
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if player is not None:
            player.close()
        node.destroy_node()
        rclpy.try_shutdown()
    return code
