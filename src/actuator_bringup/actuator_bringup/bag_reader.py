"""Reading bags: summary like `ros2 bag info`, and messages in time order (no rclpy)."""

from __future__ import annotations

import datetime
from dataclasses import dataclass
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.interfaces import ConnectionExtRosbag2

from actuator_bringup.bag_format import BagError, parse_offered_qos, read_metadata


@dataclass(frozen=True)
class TopicSummary:
    name: str
    msgtype: str
    count: int
    serialization_format: str
    offered_qos: tuple


@dataclass(frozen=True)
class BagSummary:
    path: Path
    files: tuple
    size_bytes: int
    storage: str
    ros_distro: str
    version: int
    start_ns: int
    duration_ns: int
    message_count: int
    topics: tuple

    @property
    def duration_s(self) -> float:
        return self.duration_ns * 1e-9


def bag_summary(bag_dir) -> BagSummary:
    """Topics, types, counts, duration and size of a bag from its metadata.yaml."""
    bag_dir = Path(bag_dir)
    meta = read_metadata(bag_dir)
    files = tuple(meta.get('relative_file_paths') or [])
    missing = [f for f in files if not (bag_dir / f).is_file()]
    if missing:
        raise BagError(f'{bag_dir}: metadata lists missing file(s) {", ".join(missing)}')
    topics = tuple(
        TopicSummary(t['topic_metadata']['name'], t['topic_metadata']['type'],
                     int(t['message_count']),
                     t['topic_metadata'].get('serialization_format', 'cdr'),
                     tuple(parse_offered_qos(t['topic_metadata'].get('offered_qos_profiles'))))
        for t in meta.get('topics_with_message_count') or [])
    return BagSummary(
        bag_dir, files, sum((bag_dir / f).stat().st_size for f in files),
        meta.get('storage_identifier', ''), meta.get('ros_distro', ''),
        int(meta.get('version', 0)), int(meta['starting_time']['nanoseconds_since_epoch']),
        int(meta['duration']['nanoseconds']), int(meta['message_count']), topics)


def _human_size(n: float) -> str:
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if n < 1024 or unit == 'GiB':
            return f'{n:.1f} {unit}' if unit != 'B' else f'{int(n)} B'
        n /= 1024.0
    return f'{n:.1f} GiB'


def _stamp(ns: int) -> str:
    dt = datetime.datetime.fromtimestamp(ns // 1_000_000_000, datetime.timezone.utc)
    sec, nsec = divmod(ns, 1_000_000_000)
    return f'{dt:%b %d %Y %H:%M:%S}.{nsec:09d} UTC ({sec}.{nsec:09d})'


def format_summary(s: BagSummary) -> str:
    """The summary laid out as `ros2 bag info` prints it."""
    pad = 19
    lines = [f'{"Files:":<{pad}}' + ('\n' + ' ' * pad).join(s.files or ('(none)',)),
             f'{"Bag size:":<{pad}}{_human_size(s.size_bytes)}',
             f'{"Storage id:":<{pad}}{s.storage}',
             f'{"ROS Distro:":<{pad}}{s.ros_distro}',
             f'{"Duration:":<{pad}}{s.duration_ns * 1e-9:.9f}s',
             f'{"Start:":<{pad}}{_stamp(s.start_ns)}',
             f'{"End:":<{pad}}{_stamp(s.start_ns + s.duration_ns)}',
             f'{"Messages:":<{pad}}{s.message_count}']
    topic_lines = [f'Topic: {t.name} | Type: {t.msgtype} | Count: {t.count} | '
                   f'Serialization Format: {t.serialization_format}' for t in s.topics]
    lines.append(f'{"Topic information:":<{pad}}' + ('\n' + ' ' * pad).join(topic_lines))
    return '\n'.join(lines)


@dataclass(frozen=True)
class RawMessage:
    topic: str
    msgtype: str
    timestamp_ns: int
    data: bytes


def open_reader(bag_dir) -> AnyReader:
    """An AnyReader on a bag, with a clear BagError if it cannot be opened."""
    bag_dir = Path(bag_dir)
    read_metadata(bag_dir)  # a clear error for a missing or broken metadata.yaml
    try:
        reader = AnyReader([bag_dir])
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises several error types
        raise BagError(f'cannot read bag {bag_dir}: {exc}') from exc
    return reader


def topic_qos(reader: AnyReader) -> dict:
    """Topic name -> list of offered QoS (rosbags Qos) from the bag's connections."""
    qos = {}
    for conn in reader.connections:
        if isinstance(conn.ext, ConnectionExtRosbag2):
            qos.setdefault(conn.topic, []).extend(conn.ext.offered_qos_profiles)
    return qos


def raw_messages(bag_dir, topics=None):
    """Every message of the bag in timestamp order as RawMessage (still serialized)."""
    reader = open_reader(bag_dir)
    try:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn, stamp, data in reader.messages(connections=conns):
            yield RawMessage(conn.topic, conn.msgtype, stamp, bytes(data))
    finally:
        reader.close()


def decoded_messages(bag_dir, topics=None):
    """(topic, timestamp_ns, message object) in timestamp order, decoded by rosbags."""
    reader = open_reader(bag_dir)
    try:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn, stamp, data in reader.messages(connections=conns):
            yield conn.topic, stamp, reader.deserialize(data, conn.msgtype)
    finally:
        reader.close()
