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

"""Recording over rclpy: the `Recorder` and `record(options)` behind `record`.

Discovers topics with get_topic_names_and_types() every polling interval,
subscribes to the selected ones (recording.TopicSelection) once a publisher
is seen, with `raw=True` (messages stay serialized) and QoS adapted to the
publishers (recording.subscription_qos; reliable topics keep-all, so no
sample a publisher handed over is ever replaced before it is written), and
writes each message with its receive time on the node's clock (from /clock
with --use-sim-time; messages before the first /clock are not written, as
rosbag2 does) into bag_writer.SplitBagWriter. SIGINT and SIGTERM stop the
recording, take what is still queued, close the bag and write metadata.yaml.
"""

from __future__ import annotations

import signal
import sys
import time

from actuator_bags.bag_format import BagError, TopicInfo, qos_from_values
from actuator_bags.cli import init_rclpy
from actuator_bags.message_types import UnknownType, message_class
from actuator_bags.recording import Decimator, RecordOptions, TopicSelection, subscription_qos


def offered_qos(endpoint_qos):
    """Convert the rclpy QoSProfile of a discovered publisher into rosbags Qos for metadata."""
    return qos_from_values(
        int(endpoint_qos.history), endpoint_qos.depth, int(endpoint_qos.reliability),
        int(endpoint_qos.durability), endpoint_qos.deadline.nanoseconds,
        endpoint_qos.lifespan.nanoseconds, int(endpoint_qos.liveliness),
        endpoint_qos.liveliness_lease_duration.nanoseconds,
        endpoint_qos.avoid_ros_namespace_conventions)


class Recorder:
    """Subscribes to the selected topics as they appear and writes what arrives."""

    def __init__(self, node, writer, options: RecordOptions):
        self.node = node
        self.writer = writer
        self.options = options
        self.selection = TopicSelection(options, node.resolve_topic_name)
        self.decimator = Decimator()
        self.subscriptions = {}
        self.skipped = set()
        self.written = {}
        self.received = 0
        self.before_clock = 0
        self.clock_seen = False
        self.error = None
        self._discover()
        # on the steady clock: with --use-sim-time the node's clock stands still until
        # /clock runs, and discovery and flushing must not wait for it
        from rclpy.clock import Clock, ClockType
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        node.create_timer(options.polling_interval_ms * 1e-3, self._discover, clock=steady)
        if options.flush_period_s > 0:
            node.create_timer(options.flush_period_s, self._flush, clock=steady)

    def _discover(self) -> None:
        if self.error:
            return
        for name, types in self.node.get_topic_names_and_types():
            if name in self.subscriptions or name in self.skipped:
                continue
            msgtype = types[0]
            if not self.selection.wanted(name, msgtype):
                if name in self.selection.names:
                    self.skipped.add(name)
                    self.node.get_logger().info(f'Not recording {name}: type {msgtype} is '
                                                'excluded')
                continue
            publishers = self.node.get_publishers_info_by_topic(name)
            if publishers:          # else a subscriber made it visible: wait for a publisher
                self._subscribe(name, msgtype, publishers)

    def _subscribe(self, name, msgtype, publishers) -> None:
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        reliable, transient = subscription_qos(
            (int(p.qos_profile.reliability), int(p.qos_profile.durability)) for p in publishers)
        # Reliable: keep-all, so a sample is acknowledged only once it is queued for this
        # recorder and never replaced by a newer one; best effort: keep-last N.
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_ALL if reliable else HistoryPolicy.KEEP_LAST,
            depth=self.options.queue_depth,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if transient
            else DurabilityPolicy.VOLATILE)
        try:
            cls = message_class(msgtype)
            self.writer.add_topic(TopicInfo(name, msgtype, tuple(
                offered_qos(p.qos_profile) for p in publishers)))
        except (BagError, UnknownType) as exc:
            self.skipped.add(name)
            self.node.get_logger().error(f'Cannot record {name} ({msgtype}): {exc}')
            if self.writer.failed:
                self.error = self.writer.failed
            return
        every = self.selection.decimation(msgtype)
        self.written[name] = 0
        self.subscriptions[name] = self.node.create_subscription(
            cls, name, lambda data, info, topic=name, n=every: self._on_message(topic, data,
                                                                                info, n),
            qos, raw=True)
        self.node.get_logger().info(f'Subscribed to topic {name} ({msgtype})')

    def _on_message(self, topic: str, data: bytes, info, every: int) -> None:
        if self.error:
            return
        self.received += 1
        if not self.decimator.keep(topic, every):
            return
        stamp = self.node.get_clock().now().nanoseconds
        if self.options.use_sim_time and stamp == 0:
            self.before_clock += 1     # no /clock yet: rosbag2 writes nothing either
            return
        try:
            self.writer.write(topic, stamp, data, info.get('source_timestamp'))
            self.written[topic] += 1
        except BagError as exc:
            self.error = str(exc)

    def note_clock(self) -> None:
        """With --use-sim-time: say once when the first /clock has set the node's time."""
        if self.options.use_sim_time and not self.clock_seen:
            now_ns = self.node.get_clock().now().nanoseconds
            if now_ns > 0:
                self.clock_seen = True
                self.node.get_logger().info(f'Time from /clock: {now_ns * 1e-9:.3f} s; '
                                            'recording from now on')

    def _flush(self) -> None:
        if self.error:
            return
        try:
            self.writer.flush()
        except BagError as exc:
            self.error = str(exc)

    def summary(self) -> str:
        received = self.decimator.received
        per_topic = ', '.join(
            f'{t}: {n}' + (f' of {received[t]} received' if n != received.get(t, 0) else '')
            for t, n in sorted(self.written.items()))
        text = f'wrote {self.writer.message_count} messages ({per_topic or "none"})'
        if self.before_clock:
            text += f'; {self.before_clock} arrived before the first /clock and were not written'
        return text


def _spin_until_quiet(executor, recorder, quiet_s=0.2, limit_s=3.0) -> None:
    """Take what DDS already delivered: spin until nothing new arrives for quiet_s."""
    quiet_since, last = time.monotonic(), recorder.received
    deadline = time.monotonic() + limit_s
    while not recorder.error and time.monotonic() - quiet_since < quiet_s \
            and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
        if recorder.received != last:
            quiet_since, last = time.monotonic(), recorder.received


def record(options: RecordOptions, args=None) -> int:
    """Record as the `record` executable does until SIGINT/SIGTERM; returns the exit code."""
    from actuator_bags.bag_writer import SplitBagWriter
    try:
        writer = SplitBagWriter(options.bag_dir(), options.storage,
                                options.max_bag_duration_s or None,
                                options.max_bag_size or None, options.custom_data,
                                options.compression())
        writer.open()
    except BagError as exc:
        print(f'record: ERROR {exc}', file=sys.stderr, flush=True)
        return 1

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions
    init_rclpy('record', args, signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: stop.append(signum))
    node = rclpy.create_node(options.node_name, parameter_overrides=[
        Parameter('use_sim_time', Parameter.Type.BOOL, options.use_sim_time)])
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    recorder = Recorder(node, writer, options)
    how = options.storage if not writer.compression.compressed else \
        f'{options.storage}, {writer.compression.describe()}'
    node.get_logger().info(f'Recording to {writer.bag_dir} ({how})')
    try:
        while not stop and not recorder.error:
            executor.spin_once(timeout_sec=0.1)
            recorder.note_clock()
        _spin_until_quiet(executor, recorder)
    finally:
        try:
            writer.close()
        except BagError as exc:
            recorder.error = recorder.error or str(exc)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    if recorder.error:
        lost = f', {writer.lost} not saved' if writer.lost else ''
        left = writer.unfinished
        hint = (f'; `ros2 run actuator_bags repair {writer.bag_dir}` recovers what the '
                f'unfinished {left.name} holds' if left is not None else '')
        print(f'record: ERROR {recorder.error}; {writer.message_count} messages are in the '
              f'files metadata.yaml lists{lost}{hint} ({writer.bag_dir})', file=sys.stderr,
              flush=True)
        return 1
    print(f'record: {recorder.summary()} to {writer.bag_dir}', flush=True)
    return 0
