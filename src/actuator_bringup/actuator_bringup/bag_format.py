"""rosbag2 bag layout shared by the recorder, `repair` and `info` (no rclpy).

A bag is a directory holding `metadata.yaml` and one or more storage files
(`<bag>_<i>.mcap` or `<bag>_<i>.db3`, the names `ros2 bag record` gives its
splits). Metadata is written in rosbag2 format version 9, the version Jazzy's
rosbag2 (0.26) writes and reads: `offered_qos_profiles` is a YAML list of
dicts with lower-case policy names, every topic has a `type_description_hash`
(RIHS01), and `files` lists each storage file with its own start, duration
and message count.

While a split is being written it lives in `<bag>/<bag>_<i>/<bag>_<i>.<ext>`
(rosbags' Writer creates one directory per file); when it is finished it is
moved up next to `metadata.yaml` and the metadata is rewritten, so a bag
killed outright is readable up to its last finished file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from io import StringIO
from pathlib import Path

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
from ruamel.yaml import YAML

#: rosbag2 metadata version written (Jazzy writes and reads 9).
BAG_VERSION = 9
STORAGE_EXTENSIONS = {'mcap': '.mcap', 'sqlite3': '.db3'}
IMAGE_TYPES = frozenset({'sensor_msgs/msg/Image', 'sensor_msgs/msg/CompressedImage'})


class BagError(RuntimeError):
    """A bag cannot be created, written, read or repaired; the message says why."""


@dataclass(frozen=True)
class TopicInfo:
    """One recorded topic: name, type, offered QoS, definition and type hash."""

    name: str
    msgtype: str
    offered_qos: tuple = ()
    msgdef: str = ''
    rihs01: str = ''
    serialization_format: str = 'cdr'


@dataclass
class FileInfo:
    """One finished storage file of a bag."""

    path: str
    start_ns: int = 0
    end_ns: int = 0
    message_count: int = 0
    topic_counts: dict = field(default_factory=dict)

    def add(self, topic: str, timestamp_ns: int) -> None:
        if self.message_count == 0:
            self.start_ns = self.end_ns = timestamp_ns
        else:
            self.start_ns = min(self.start_ns, timestamp_ns)
            self.end_ns = max(self.end_ns, timestamp_ns)
        self.message_count += 1
        self.topic_counts[topic] = self.topic_counts.get(topic, 0) + 1


def storage_extension(storage: str) -> str:
    try:
        return STORAGE_EXTENSIONS[storage]
    except KeyError:
        raise BagError(f"unknown storage '{storage}': use one of "
                       f'{", ".join(STORAGE_EXTENSIONS)}') from None


def split_name(bag_dir: Path, index: int) -> str:
    """Stem of the index-th storage file, as `ros2 bag record` names splits."""
    return f'{Path(bag_dir).name}_{index}'


def qos_from_values(history: int, depth: int, reliability: int, durability: int,
                    deadline_ns: int = 0, lifespan_ns: int = 0, liveliness: int = 1,
                    lease_ns: int = 0, avoid_ros_namespace_conventions: bool = False) -> Qos:
    """A rosbags Qos from rmw enum values (rclpy's QoSProfile fields) and durations in ns."""
    def enum(cls, value, unknown):
        try:
            return cls(int(value))
        except ValueError:
            return unknown

    def qtime(ns):
        ns = max(0, int(ns))
        return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)

    return Qos(enum(QosHistory, history, QosHistory.UNKNOWN), int(depth),
               enum(QosReliability, reliability, QosReliability.UNKNOWN),
               enum(QosDurability, durability, QosDurability.UNKNOWN),
               qtime(deadline_ns), qtime(lifespan_ns),
               enum(QosLiveliness, liveliness, QosLiveliness.UNKNOWN), qtime(lease_ns),
               bool(avoid_ros_namespace_conventions))


def playback_qos(offered: list, default_depth: int = 10) -> dict:
    """QoS a player offers for a topic recorded with these offered profiles.

    Like rosbag2's player: reliable only when every recorded publisher was
    reliable, transient-local only when every one was; keep-last with the
    largest recorded depth (discovery often reports depth 0: then
    `default_depth`). Returns plain values: history, depth, reliability,
    durability as rmw enum ints.
    """
    offered = list(offered)
    reliable = bool(offered) and all(q.reliability == QosReliability.RELIABLE for q in offered)
    transient = bool(offered) and all(q.durability == QosDurability.TRANSIENT_LOCAL
                                      for q in offered)
    depth = max([q.depth for q in offered if q.depth > 0], default=0) or default_depth
    reliability = QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT
    durability = QosDurability.TRANSIENT_LOCAL if transient else QosDurability.VOLATILE
    return {'history': QosHistory.KEEP_LAST.value, 'depth': int(depth),
            'reliability': reliability.value, 'durability': durability.value}


def parse_offered_qos(value) -> list:
    """offered_qos_profiles of metadata.yaml (v9 list or v8 string) -> list of Qos."""
    return parse_qos(value) if value else []


def compose_metadata(storage: str, files: list, topics: list,
                     custom_data: dict | None = None) -> dict:
    """The `rosbag2_bagfile_information` dict for these finished files and topics."""
    counts = {}
    for info in files:
        for name, count in info.topic_counts.items():
            counts[name] = counts.get(name, 0) + count
    nonempty = [f for f in files if f.message_count]
    start = min((f.start_ns for f in nonempty), default=0)
    end = max((f.end_ns for f in nonempty), default=0)
    return {
        'version': BAG_VERSION,
        'storage_identifier': storage,
        'relative_file_paths': [f.path for f in files],
        'duration': {'nanoseconds': max(0, end - start)},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(f.message_count for f in files),
        'topics_with_message_count': [
            {'topic_metadata': {
                'name': t.name,
                'type': t.msgtype,
                'serialization_format': t.serialization_format,
                'offered_qos_profiles': dump_qos_v9(list(t.offered_qos)),
                'type_description_hash': t.rihs01,
            }, 'message_count': counts.get(t.name, 0)}
            for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'files': [
            {'path': f.path,
             'starting_time': {'nanoseconds_since_epoch': f.start_ns},
             'duration': {'nanoseconds': max(0, f.end_ns - f.start_ns)},
             'message_count': f.message_count}
            for f in files],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': os.environ.get('ROS_DISTRO', 'jazzy'),
    }


def write_metadata(bag_dir: Path, info: dict) -> Path:
    """Write `metadata.yaml` atomically (temporary file, then rename)."""
    yaml = YAML(typ='safe')
    yaml.default_flow_style = False
    yaml.width = 4096  # one line per scalar (the RIHS01 hashes), as rosbag2 writes
    text = StringIO()
    yaml.dump({'rosbag2_bagfile_information': info}, text)
    path = Path(bag_dir) / 'metadata.yaml'
    tmp = path.with_suffix('.yaml.tmp')
    try:
        tmp.write_text(text.getvalue(), 'utf8')
        os.replace(tmp, path)
    except OSError as exc:
        raise BagError(f'cannot write {path}: {exc.strerror or exc}') from exc
    return path


def read_metadata(bag_dir: Path) -> dict:
    """The `rosbag2_bagfile_information` dict of a bag; BagError if missing or broken."""
    path = Path(bag_dir) / 'metadata.yaml'
    try:
        data = YAML(typ='safe').load(path.read_text('utf8'))
        return data['rosbag2_bagfile_information']
    except FileNotFoundError:
        raise BagError(f'{bag_dir} is not a bag: no metadata.yaml '
                       '(an unfinished recording? try `repair`)') from None
    except Exception as exc:  # noqa: BLE001 - any parse error means the same to the user
        raise BagError(f'cannot read {path}: {exc}') from exc
