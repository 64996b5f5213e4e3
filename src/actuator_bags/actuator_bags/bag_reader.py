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

"""Reading bags: summary like `ros2 bag info`, messages in time order (no rclpy).

`Bag` opens metadata.yaml and every storage file it lists, each file on its
own (storage.McapFile / Sqlite3File): messages are matched to topics by
name, never by comparing the QoS written in metadata.yaml with the one in
the file (they differ in form between rosbag2 versions), and every message
of every file is read, also those before `starting_time`. Counts read are
compared with metadata.yaml by `count_mismatches`. Compressed bags (see
compression.py) read the same: message payloads come out decompressed, and
files compressed whole are decompressed into a temporary directory that
`close()` removes (nothing is written next to the bag).
"""

from __future__ import annotations

import datetime
import heapq
from dataclasses import dataclass
from pathlib import Path

from actuator_bags.bag_format import (BagError, RefusedBag, TopicInfo, full_type_name,
                                      is_service_event_topic,
                                      parse_metadata, read_metadata, resolve_file,
                                      same_type, service_of_event_topic)
from actuator_bags.compression import (CorruptData, MessageCodec, Scratch, compression_of,
                                       open_bag_file)


@dataclass(frozen=True)
class RawMessage:
    topic: str
    msgtype: str
    timestamp_ns: int
    data: bytes


class Bag:
    """A bag opened read-only; use as a context manager or call close()."""

    def __init__(self, bag_dir):
        self.path = Path(bag_dir)
        self.metadata = parse_metadata(read_metadata(self.path), self.path / 'metadata.yaml')
        meta = self.metadata
        self.compression = compression_of(meta.compression_mode, meta.compression_format,
                                          self.path / 'metadata.yaml')
        paths = [resolve_file(self.path, f) for f in meta.relative_file_paths]
        missing = [str(p.name) for p in paths if not p.is_file()]
        if missing:
            raise BagError(f'{self.path}: metadata.yaml lists missing file(s) '
                           f'{", ".join(missing)} (`repair` rewrites it for the files present)')
        self.files = []
        self._scratch = Scratch()        # decompressed copies of files compressed whole
        try:
            for path in paths:
                self.files.append(open_bag_file(path, self._scratch))
        except BagError:
            self.close()
            raise
        self.topics = self._merge_topics()

    def _merge_topics(self) -> dict:
        """Map topic name -> TopicInfo, from metadata.yaml and the storage files.

        Type, QoS and hash as metadata.yaml recorded them; the message definition (and
        what metadata lacks) from the storage files.
        """
        in_files = {}
        for storage in self.files:
            for name, topic in storage.topics.items():
                in_files.setdefault(name, topic)
        topics = {}
        for topic in self.metadata.topics:
            found = in_files.get(topic.name)
            if found is not None and same_type(found.msgtype, topic.msgtype):
                topic = TopicInfo(topic.name, topic.msgtype,
                                  topic.offered_qos or found.offered_qos, found.msgdef,
                                  topic.rihs01 or found.rihs01, topic.serialization_format,
                                  found.msgdef_encoding)
            topics.setdefault(topic.name, topic)
        for name, topic in in_files.items():
            topics.setdefault(name, topic)
        return topics

    def close(self) -> None:
        for storage in self.files:
            storage.close()
        self.files = []
        self._scratch.close()

    def __enter__(self):
        return self

    def __exit__(self, *_exc):
        self.close()

    def messages(self, topics=None):
        """Yield every message (of `topics`, if given) of every file as RawMessage, in time order.

        Payloads of a message-compressed bag come out decompressed.
        """
        wanted = None if topics is None else set(topics)
        codec = MessageCodec(self.compression.format) if self.compression.per_message else None
        streams = [self._file_messages(i, f, wanted, codec) for i, f in enumerate(self.files)]
        for stamp, _i, name, data in heapq.merge(*streams, key=lambda m: (m[0], m[1])):
            yield RawMessage(name, self.topics[name].msgtype if name in self.topics else '',
                             stamp, bytes(data))

    @staticmethod
    def _file_messages(index, storage, wanted, codec):
        for name, stamp, data in storage.messages(wanted):
            if codec is not None:
                try:
                    data = codec.decompress(data, f'{storage.label}: the message on {name} at '
                                                  f'{stamp} ns')
                except CorruptData as exc:
                    raise BagError(f'{storage.label}: the message on {name} at {stamp} ns does '
                                   f'not decompress ({exc})') from None
            yield stamp, index, name, data

    def count_mismatches(self, read_counts: dict, topics=None) -> list:
        """One line per topic whose count read differs from metadata.yaml's."""
        names = self.topics if topics is None else topics
        lines = []
        for name in sorted(names):
            want, got = self.metadata.topic_counts.get(name), read_counts.get(name, 0)
            if want is not None and want != got:
                lines.append(f'{name}: read {got} messages, metadata.yaml says {want}')
        return lines


# -- info ------------------------------------------------------------------------------------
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
    problems: tuple = ()
    compression: str = ''          # e.g. 'zstd, message mode'; '' when not compressed
    refused: bool = False          # a problem was a refusal (a bomb, a link): exit code 2

    @property
    def duration_s(self) -> float:
        return self.duration_ns * 1e-9

    @property
    def service_events(self) -> tuple:
        return tuple(t for t in self.topics if is_service_event_topic(t.name, t.msgtype))

    @property
    def plain_topics(self) -> tuple:
        return tuple(t for t in self.topics if not is_service_event_topic(t.name, t.msgtype))


def bag_summary(bag_dir) -> BagSummary:
    """Summarise a bag: topics, types, counts, duration and size as metadata.yaml records them.

    Also the problems found comparing it with the storage files (their own counts).
    """
    bag_dir = Path(bag_dir)
    meta = parse_metadata(read_metadata(bag_dir), bag_dir / 'metadata.yaml')
    paths = [resolve_file(bag_dir, f) for f in meta.relative_file_paths]
    missing = [p.name for p in paths if not p.is_file()]
    if missing:
        raise BagError(f'{bag_dir}: metadata.yaml lists missing file(s) {", ".join(missing)} '
                       '(`repair` rewrites it for the files present)')
    topics = tuple(TopicSummary(t.name, t.msgtype, meta.topic_counts.get(t.name, 0),
                                t.serialization_format, t.offered_qos) for t in meta.topics)
    mode = (meta.compression_mode or '').lower()
    compression = '' if mode in ('', 'none') else f'{meta.compression_format}, {mode} mode'
    problems = _file_problems(bag_dir, meta, paths)
    return BagSummary(bag_dir, meta.relative_file_paths, sum(p.stat().st_size for p in paths),
                      meta.storage, meta.ros_distro, meta.version, meta.start_ns,
                      meta.duration_ns, meta.message_count, topics,
                      tuple(str(p) for p in problems), compression,
                      any(isinstance(p, RefusedBag) for p in problems))


def _file_problems(bag_dir, meta, paths) -> list:
    """List the counts in the storage files (their own statistics) that disagree with metadata.

    Files compressed whole are decompressed one at a time into a temporary directory.
    """
    try:
        compression_of(meta.compression_mode, meta.compression_format,
                       bag_dir / 'metadata.yaml')
    except BagError as exc:
        return [f'{exc}; the storage files were not checked']
    counts, problems = {}, []
    scratch = Scratch()
    try:
        for path in paths:
            try:
                storage = open_bag_file(path, scratch)
                try:
                    stats = storage.statistics()
                finally:
                    storage.close()
                    if storage.path != path:       # a decompressed copy: done with it
                        storage.path.unlink(missing_ok=True)
            except BagError as exc:
                problems.append(exc)          # a RefusedBag stays one, for the exit code
                continue
            if stats is None:
                problems.append(f'{path.name}: no statistics in the file; counts not checked')
                continue
            for name, count in stats.items():
                counts[name] = counts.get(name, 0) + count
    finally:
        scratch.close()
    if problems:
        return problems
    for name in sorted(set(counts) | set(meta.topic_counts)):
        if counts.get(name, 0) != meta.topic_counts.get(name, 0):
            problems.append(f'{name}: the storage files hold {counts.get(name, 0)} messages, '
                            f'metadata.yaml says {meta.topic_counts.get(name, 0)}')
    if sum(counts.values()) != meta.message_count:
        problems.append(f'the storage files hold {sum(counts.values())} messages, '
                        f'metadata.yaml says {meta.message_count} in all')
    return problems


def _human_size(n: float) -> str:
    """As rosbag2 prints sizes: B without decimals, then KiB, MiB, ... with one."""
    units = ('B', 'KiB', 'MiB', 'GiB', 'TiB')
    index = 0
    while n >= 1024 and index < len(units) - 1:
        n /= 1024.0
        index += 1
    return f'{int(n)} B' if index == 0 else f'{n:.1f} {units[index]}'


def _stamp(ns: int) -> str:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    dt = datetime.datetime.fromtimestamp(sec, datetime.timezone.utc)
    return f'{dt:%b %d %Y %H:%M:%S}.{nsec:09d} UTC ({sec}.{nsec:09d})'


def format_summary(s: BagSummary, topic_names_only: bool = False) -> str:
    """Lay the summary out as `ros2 bag info` prints it (times in UTC).

    Service event topics are listed apart as services; then one `Warning:` line per
    problem found.
    """
    if topic_names_only:
        return '\n'.join(t.name for t in s.plain_topics)
    pad = 19
    services = s.service_events
    event_count = sum(t.count for t in services)
    lines = [f'{"Files:":<{pad}}' + ('\n' + ' ' * pad).join(s.files or ('',)),
             f'{"Bag size:":<{pad}}{_human_size(s.size_bytes)}',
             f'{"Storage id:":<{pad}}{s.storage}',
             *([f'{"Compression:":<{pad}}{s.compression}'] if s.compression else []),
             f'{"ROS Distro:":<{pad}}{s.ros_distro or "unknown"}',
             f'{"Duration:":<{pad}}{s.duration_ns // 10**9}.{s.duration_ns % 10**9:09d}s',
             f'{"Start:":<{pad}}{_stamp(s.start_ns)}',
             f'{"End:":<{pad}}{_stamp(s.start_ns + s.duration_ns)}',
             f'{"Messages:":<{pad}}{s.message_count - event_count}']
    topic_lines = [f'Topic: {t.name} | Type: {t.msgtype} | Count: {t.count} | '
                   f'Serialization Format: {t.serialization_format}' for t in s.plain_topics]
    lines.append(f'{"Topic information:":<{pad}}' + ('\n' + ' ' * pad).join(topic_lines))
    lines.append(f'{"Service:":<{pad}}{len(services)}')
    service_lines = []
    for t in services:
        name, srv_type = service_of_event_topic(t.name, t.msgtype)
        service_lines.append(f'Service: {name} | Type: {srv_type} | Event Count: {t.count} | '
                             f'Serialization Format: {t.serialization_format}')
    lines.append('Service information: ' + ('\n' + ' ' * (pad + 2)).join(service_lines))
    lines += [f'Warning: {p}' for p in s.problems]
    return '\n'.join(lines)


# -- convenience for analysis code -----------------------------------------------------------
def raw_messages(bag_dir, topics=None):
    """Every message of the bag (of `topics`, if given) as RawMessage in time order."""
    with Bag(bag_dir) as bag:
        yield from bag.messages(topics)


def decoded_messages(bag_dir, topics=None):
    """Yield (topic, timestamp_ns, message object) in time order.

    Messages are decoded with rosbags' type store from the definitions stored in the bag
    (Jazzy's types where none is stored).
    """
    from actuator_bags.message_types import typestore_for
    with Bag(bag_dir) as bag:
        wanted = bag.topics if topics is None else {n: bag.topics[n] for n in topics
                                                    if n in bag.topics}
        store = typestore_for(wanted.values())
        for msg in bag.messages(wanted):
            try:
                yield msg.topic, msg.timestamp_ns, store.deserialize_cdr(
                    msg.data, full_type_name(msg.msgtype))
            except Exception as exc:  # noqa: BLE001 - bad bytes: say which message
                raise BagError(f'{bag.path}: cannot decode a {msg.msgtype} message on '
                               f'{msg.topic} at {msg.timestamp_ns} ns ({type(exc).__name__}: '
                               f'{exc})') from exc
