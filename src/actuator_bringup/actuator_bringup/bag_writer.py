"""Writing rosbag2 bags split into files by duration or size (no rclpy).

`SplitBagWriter` takes already serialized CDR messages (the recorder
subscribes with `raw=True`) and writes them with one rosbags `Writer` per
split file. rosbags writes one storage file per Writer, so this class keeps
the bag-level bookkeeping itself: each finished file is moved next to
`metadata.yaml`, which is rewritten with the list of finished files, their
start, duration and counts, and the per-topic counts (see bag_format).
`flush()` pushes buffered messages of the open file to the operating system
(mcap: closes the pending chunk; sqlite3: commits), so `repair` can recover
an unfinished last file up to the last flush.
"""

from __future__ import annotations

import errno
import shutil
from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.base import TypesysError
from rosbags.typesys.msg import get_types_from_msg

from actuator_bringup.bag_format import (BagError, FileInfo, TopicInfo, compose_metadata,
                                         split_name, storage_extension, write_metadata)

#: rough per-message overhead of a storage file [bytes] for size-based splitting.
_RECORD_OVERHEAD_BYTES = 48
_typestore = None


def _store():
    global _typestore  # one parsed Jazzy typestore per process; parsing it takes ~0.1 s
    if _typestore is None:
        _typestore = get_typestore(Stores.ROS2_JAZZY)
    return _typestore


def _register_from_share(msgtype: str) -> None:
    """Register a type missing from rosbags' Jazzy store from its installed .msg file."""
    from ament_index_python.packages import (PackageNotFoundError,
                                             get_package_share_directory)
    package, _, name = msgtype.split('/')
    try:
        path = Path(get_package_share_directory(package)) / 'msg' / f'{name}.msg'
        _store().register(get_types_from_msg(path.read_text('utf8'), msgtype))
    except (PackageNotFoundError, OSError) as exc:
        raise BagError(f"message type '{msgtype}' is unknown: not in rosbags' Jazzy "
                       f'types and no installed .msg ({exc})') from exc


def describe_type(msgtype: str) -> tuple:
    """(message definition text, RIHS01 hash) of a ROS 2 type, e.g. 'std_msgs/msg/Float64'."""
    for _ in range(32):  # register missing dependencies one by one
        try:
            msgdef, _ = _store().generate_msgdef(msgtype, ros_version=2)
            return msgdef, _store().hash_rihs01(msgtype)
        except TypesysError as exc:
            missing = str(exc).split("'")[1] if "'" in str(exc) else msgtype
            _register_from_share(missing)
    raise BagError(f"cannot describe message type '{msgtype}'")


def _io_error(action: str, path: Path, exc: OSError) -> BagError:
    if exc.errno == errno.ENOSPC:
        return BagError(f'disk full while {action} {path}: recording stopped')
    return BagError(f'cannot {action} {path}: {exc.strerror or exc}')


class SplitBagWriter:
    """A rosbag2 bag written as numbered files, split by duration and/or size.

    Use: `open()`, `add_topic(TopicInfo)` for each topic (before or between
    writes), `write(topic, timestamp_ns, data)`, `close()`. Every error is
    raised as BagError with the path and the reason; nothing is dropped
    silently.
    """

    def __init__(self, bag_dir, storage: str = 'mcap', max_duration_s: float | None = None,
                 max_size_bytes: int | None = None, custom_data: dict | None = None):
        self.bag_dir = Path(bag_dir)
        self.storage = storage
        self.extension = storage_extension(storage)
        if max_duration_s is not None and max_duration_s <= 0:
            raise BagError(f'max_duration_s must be > 0, got {max_duration_s}')
        if max_size_bytes is not None and max_size_bytes <= 0:
            raise BagError(f'max_size_bytes must be > 0, got {max_size_bytes}')
        self.max_duration_ns = None if max_duration_s is None else int(max_duration_s * 1e9)
        self.max_size_bytes = max_size_bytes
        self.custom_data = dict(custom_data or {})
        self.topics: dict = {}
        self.files: list = []
        self._writer = None
        self._connections: dict = {}
        self._current = None
        self._current_bytes = 0
        self._index = 0
        self.closed = False

    # -- life cycle -------------------------------------------------------------------
    def open(self) -> None:
        if self.bag_dir.exists():
            raise BagError(f'{self.bag_dir} exists already: not overwriting it '
                           '(choose another output or delete it)')
        try:
            self.bag_dir.mkdir(parents=True)
        except OSError as exc:
            raise _io_error('create bag directory', self.bag_dir, exc) from exc
        self._write_metadata()
        self._open_split()

    def close(self) -> list:
        """Finish the open file and write metadata.yaml; returns the FileInfo list."""
        if self.closed:
            return self.files
        self.closed = True
        if self._writer is not None:
            if self._current.message_count == 0 and self.files:
                self._discard_split()
            else:
                self._finish_split()
        self._write_metadata()
        return self.files

    # -- topics and messages ----------------------------------------------------------
    def add_topic(self, topic: TopicInfo) -> None:
        if topic.name in self.topics:
            raise BagError(f"topic '{topic.name}' is already in the bag")
        if not (topic.msgdef and topic.rihs01):
            msgdef, rihs01 = describe_type(topic.msgtype)
            topic = TopicInfo(topic.name, topic.msgtype, tuple(topic.offered_qos), msgdef,
                              rihs01, topic.serialization_format)
        self.topics[topic.name] = topic
        if self._writer is not None:
            self._add_connection(topic)

    def write(self, topic: str, timestamp_ns: int, data) -> None:
        if self.closed or self._writer is None:
            raise BagError(f'bag {self.bag_dir} is not open for writing')
        if topic not in self._connections:
            raise BagError(f"topic '{topic}' was not added to bag {self.bag_dir}")
        if self._should_split(timestamp_ns):
            self._finish_split()
            self._open_split()
        try:
            self._writer.write(self._connections[topic], int(timestamp_ns), data)
        except OSError as exc:
            raise _io_error('write to', self._split_path(), exc) from exc
        self._current.add(topic, int(timestamp_ns))
        self._current_bytes += len(data) + _RECORD_OVERHEAD_BYTES

    def flush(self) -> None:
        """Hand buffered messages of the open file to the OS (survives SIGKILL)."""
        storage = getattr(self._writer, 'storage', None)
        if storage is None:
            return
        try:
            if hasattr(storage, 'close_chunk') and storage.chunk.msgs:
                storage.close_chunk()  # rosbags' McapWriter keeps up to 1 MB in memory
                storage.bio.flush()
            elif hasattr(storage, 'conn'):
                storage.conn.commit()  # rosbags' Sqlite3Writer commits only on close
        except OSError as exc:
            raise _io_error('write to', self._split_path(), exc) from exc

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self.files) + (
            self._current.message_count if self._writer is not None else 0)

    # -- internals --------------------------------------------------------------------
    def _should_split(self, timestamp_ns: int) -> bool:
        if self._current.message_count == 0:
            return False
        if (self.max_duration_ns is not None
                and timestamp_ns - self._current.start_ns >= self.max_duration_ns):
            return True
        return self.max_size_bytes is not None and self._current_bytes >= self.max_size_bytes

    def _split_dir(self) -> Path:
        return self.bag_dir / split_name(self.bag_dir, self._index)

    def _split_path(self) -> Path:
        name = split_name(self.bag_dir, self._index)
        return self.bag_dir / name / (name + self.extension)

    def _open_split(self) -> None:
        plugin = StoragePlugin.MCAP if self.storage == 'mcap' else StoragePlugin.SQLITE3
        writer = Writer(self._split_dir(), version=9, storage_plugin=plugin)
        try:
            writer.open()
        except OSError as exc:
            raise _io_error('create', self._split_path(), exc) from exc
        except WriterError as exc:
            raise BagError(str(exc)) from exc
        self._writer = writer
        self._connections = {}
        self._current = FileInfo(split_name(self.bag_dir, self._index) + self.extension)
        self._current_bytes = 0
        for topic in self.topics.values():
            self._add_connection(topic)

    def _add_connection(self, topic: TopicInfo) -> None:
        try:
            self._connections[topic.name] = self._writer.add_connection(
                topic.name, topic.msgtype, msgdef=topic.msgdef, rihs01=topic.rihs01,
                serialization_format=topic.serialization_format,
                offered_qos_profiles=list(topic.offered_qos))
        except OSError as exc:
            raise _io_error('write to', self._split_path(), exc) from exc

    def _finish_split(self) -> None:
        src, split_dir = self._split_path(), self._split_dir()
        try:
            self._writer.close()
            src.replace(self.bag_dir / src.name)
            (split_dir / 'metadata.yaml').unlink(missing_ok=True)
            split_dir.rmdir()
        except OSError as exc:
            raise _io_error('finish', src, exc) from exc
        self.files.append(self._current)
        self._writer = None
        self._index += 1
        self._write_metadata()

    def _discard_split(self) -> None:
        self._writer.abort()
        shutil.rmtree(self._split_dir(), ignore_errors=True)
        self._writer = None

    def _write_metadata(self) -> None:
        write_metadata(self.bag_dir, compose_metadata(
            self.storage, self.files, list(self.topics.values()), self.custom_data))
