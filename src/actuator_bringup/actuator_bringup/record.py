"""`ros2 run actuator_bringup record`: record topics into a rosbag2 bag (mcap or sqlite3).

Thin ROS glue around bag_writer.SplitBagWriter: discovers topics with
get_topic_names_and_types(), subscribes with `raw=True` (messages stay
serialized, nothing is decoded or re-encoded) and QoS adapted to the offering
publishers (as rosbag2 does), and writes each message with its receive time.
SIGINT and SIGTERM stop the recording, take what is still queued, close the
bag and write metadata.yaml.
"""

from __future__ import annotations

import argparse
import importlib
import re
import signal
import sys
import time

from actuator_bringup.bag_format import IMAGE_TYPES, BagError, TopicInfo, qos_from_values

HIDDEN_TOPICS = frozenset({'/rosout', '/parameter_events'})


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='ros2 run actuator_bringup record',
        description='Record topics into a rosbag2 bag (readable by `ros2 bag info/play`). '
                    'ROS arguments go after --ros-args.')
    parser.add_argument('topics', nargs='*', help='topic names to record')
    parser.add_argument('-a', '--all', action='store_true',
                        help='record every topic (except /rosout, /parameter_events)')
    parser.add_argument('-e', '--regex', help='record topics whose full name matches this regex')
    parser.add_argument('-o', '--output', help='bag directory to create '
                        '(default rosbag2_YYYY_MM_DD-HH_MM_SS); never overwritten')
    parser.add_argument('-s', '--storage', choices=('mcap', 'sqlite3'), default='mcap')
    parser.add_argument('--max-duration-s', type=float, default=None,
                        help='start a new file after this much recorded time [s]')
    parser.add_argument('--max-size-bytes', type=int, default=None,
                        help='start a new file after about this many bytes')
    parser.add_argument('--exclude-images', action='store_true',
                        help='do not record sensor_msgs Image/CompressedImage topics')
    parser.add_argument('--image-decimation', type=int, default=1, metavar='N',
                        help='record every N-th message of image topics (default 1: all)')
    parser.add_argument('--queue-depth', type=int, default=100,
                        help='history depth of best-effort subscriptions (default 100); '
                             'reliable topics are subscribed keep-all')
    parser.add_argument('--flush-period-s', type=float, default=1.0,
                        help='hand buffered data to the OS this often, so `repair` can '
                             'recover a killed recording up to then (default 1 s)')
    return parser


def message_class(msgtype: str):
    """The Python message class of 'pkg/msg/Name'."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def offered_qos(endpoint_qos) -> object:
    """rclpy QoSProfile of a discovered publisher -> rosbags Qos for the metadata."""
    return qos_from_values(
        int(endpoint_qos.history), endpoint_qos.depth, int(endpoint_qos.reliability),
        int(endpoint_qos.durability), endpoint_qos.deadline.nanoseconds,
        endpoint_qos.lifespan.nanoseconds, int(endpoint_qos.liveliness),
        endpoint_qos.liveliness_lease_duration.nanoseconds,
        endpoint_qos.avoid_ros_namespace_conventions)


class Recorder:
    """Subscribes to the selected topics as they appear and writes what arrives."""

    def __init__(self, node, writer, opts):
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        self._qos_types = (QoSProfile, ReliabilityPolicy, DurabilityPolicy)
        self.node = node
        self.writer = writer
        self.opts = opts
        self.names = {self._resolve(t) for t in opts.topics}
        self.regex = re.compile(opts.regex) if opts.regex else None
        self.subscriptions = {}
        self.skipped = set()
        self.counts = {}
        self.written = {}
        self.received = 0
        self.error = None
        self._discover()
        node.create_timer(0.2, self._discover)
        if opts.flush_period_s > 0:
            node.create_timer(opts.flush_period_s, self._flush)

    def _resolve(self, name: str) -> str:
        try:
            return self.node.resolve_topic_name(name)
        except AttributeError:  # older rclpy
            return name if name.startswith('/') else '/' + name

    def _wanted(self, name: str) -> bool:
        if name in self.names:
            return True
        if name in HIDDEN_TOPICS:
            return False
        return self.opts.all or bool(self.regex and self.regex.search(name))

    def _discover(self) -> None:
        if self.error:
            return
        for name, types in self.node.get_topic_names_and_types():
            if name in self.subscriptions or name in self.skipped or not self._wanted(name):
                continue
            msgtype = types[0]
            if self.opts.exclude_images and msgtype in IMAGE_TYPES:
                self.skipped.add(name)
                self.node.get_logger().info(f'Not recording image topic {name}')
                continue
            publishers = self.node.get_publishers_info_by_topic(name)
            if not publishers:
                continue  # a subscriber made it visible; wait for a publisher's QoS
            self._subscribe(name, msgtype, [offered_qos(p.qos_profile) for p in publishers],
                            publishers)

    def _subscribe(self, name, msgtype, offered, publishers) -> None:
        QoSProfile, Reliability, Durability = self._qos_types
        from rclpy.qos import HistoryPolicy
        reliable = all(p.qos_profile.reliability == Reliability.RELIABLE for p in publishers)
        transient = all(p.qos_profile.durability == Durability.TRANSIENT_LOCAL
                        for p in publishers)
        # Reliable topics: keep-all, so a sample is acknowledged only once it is queued
        # for this recorder (never replaced by a newer one); best effort: keep-last N.
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_ALL if reliable else HistoryPolicy.KEEP_LAST,
            depth=self.opts.queue_depth,
            reliability=Reliability.RELIABLE if reliable else Reliability.BEST_EFFORT,
            durability=Durability.TRANSIENT_LOCAL if transient else Durability.VOLATILE)
        try:
            self.writer.add_topic(TopicInfo(name, msgtype, tuple(offered)))
            cls = message_class(msgtype)
        except (BagError, ImportError, AttributeError, ValueError) as exc:
            self.skipped.add(name)
            self.node.get_logger().error(f'Cannot record {name} ({msgtype}): {exc}')
            return
        decimation = self.opts.image_decimation if msgtype in IMAGE_TYPES else 1
        self.counts[name] = 0
        self.written[name] = 0
        self.subscriptions[name] = self.node.create_subscription(
            cls, name, lambda data, topic=name, n=decimation: self._on_message(topic, data, n),
            qos, raw=True)
        self.node.get_logger().info(f'Subscribed to topic {name} ({msgtype})')

    def _on_message(self, topic: str, data: bytes, decimation: int) -> None:
        if self.error:
            return
        self.counts[topic] += 1
        self.received += 1
        if (self.counts[topic] - 1) % decimation:
            return
        try:
            self.writer.write(topic, self.node.get_clock().now().nanoseconds, data)
            self.written[topic] += 1
        except BagError as exc:
            self.error = str(exc)

    def _flush(self) -> None:
        if self.error:
            return
        try:
            self.writer.flush()
        except BagError as exc:
            self.error = str(exc)


def _default_output() -> str:
    return time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


def main(args=None) -> int:
    from rclpy.utilities import remove_ros_args
    argv = list(sys.argv if args is None else args)
    opts = build_parser().parse_args(remove_ros_args(argv)[1:])  # --help exits here
    if not (opts.topics or opts.all or opts.regex):
        print('record: name topics, or use --all or --regex', file=sys.stderr)
        return 2
    if opts.image_decimation < 1 or opts.queue_depth < 1:
        print('record: --image-decimation and --queue-depth must be >= 1', file=sys.stderr)
        return 2

    from actuator_bringup.bag_writer import SplitBagWriter
    try:
        writer = SplitBagWriter(opts.output or _default_output(), opts.storage,
                                opts.max_duration_s, opts.max_size_bytes)
        writer.open()
    except BagError as exc:
        print(f'record: {exc}', file=sys.stderr)
        return 1

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: stop.append(signum))
    node = rclpy.create_node('recorder')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    recorder = Recorder(node, writer, opts)
    node.get_logger().info(f'Recording to {writer.bag_dir} ({opts.storage})')
    try:
        while not stop and not recorder.error:
            executor.spin_once(timeout_sec=0.1)
        # Take what DDS already delivered: spin until nothing new arrives for 0.2 s.
        quiet_since, last, deadline = time.monotonic(), recorder.received, time.monotonic() + 3
        while not recorder.error and time.monotonic() - quiet_since < 0.2 \
                and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
            if recorder.received != last:
                quiet_since, last = time.monotonic(), recorder.received
    finally:
        try:
            writer.close()
        except BagError as exc:
            recorder.error = recorder.error or str(exc)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    if recorder.error:
        print(f'record: ERROR {recorder.error}; {writer.message_count} messages are in '
              f'{writer.bag_dir} (run `repair` on it if its metadata is incomplete)',
              file=sys.stderr)
        return 1
    per_topic = ', '.join(
        f'{t}: {n}' + (f' of {recorder.counts[t]} received' if n != recorder.counts[t] else '')
        for t, n in sorted(recorder.written.items()))
    print(f'record: wrote {writer.message_count} messages ({per_topic or "none"}) '
          f'to {writer.bag_dir}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
