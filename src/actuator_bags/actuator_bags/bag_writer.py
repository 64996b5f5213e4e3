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

"""Writing rosbag2 bags split into files by duration or size (no rclpy).

`SplitBagWriter` takes already serialized CDR messages (the recorder
subscribes with `raw=True`) and writes them through one storage writer per
split file (storage.McapFileWriter / Sqlite3FileWriter). The file being
written lives in `<bag>/<bag>_<i>/`; each finished file is moved next to
`metadata.yaml`, which is then rewritten with the finished files, their
start, duration and counts, and the per-topic counts (see bag_format), so
metadata.yaml only ever describes complete files. `flush()` hands buffered
messages of the open file to the operating system (mcap: closes the pending
chunk; sqlite3: commits), so `repair` can recover an unfinished last file
up to the last flush.

Compression as `ros2 bag record --compression-mode` (compression.py): in
message mode each payload is compressed (one zstd frame) before it is
written, and size splits count the compressed bytes; in file mode each
finished file is compressed whole into `<name>.zstd` next to metadata.yaml
(the open file stays uncompressed in its folder, so `repair` recovers it as
always).

A write that fails (disk full, file size limit, I/O error) stops the bag
with one BagError line. What the open file already holds is kept: a sqlite3
file keeps its committed rows and joins the bag with the counts read back
from it; an mcap file (no footer yet) stays unfinished in its folder for
`repair`. Either way metadata.yaml matches the files it lists.
"""

from __future__ import annotations

import errno
import os
import shutil
import sqlite3
from pathlib import Path

from actuator_bags.bag_format import (BagError, FileInfo, TopicInfo, compose_metadata,
                                      embedded_metadata_text, split_name, storage_extension,
                                      write_metadata)
from actuator_bags.compression import NONE, Compression, MessageCodec, compress_file
from actuator_bags.message_types import describe_type
from actuator_bags.storage import Sqlite3File, describe_error, open_writer

#: rough per-message overhead of a storage file [bytes] for size-based splitting.
_RECORD_OVERHEAD_BYTES = 48
#: what a storage writer raises when the disk or the file system refuses data.
_WRITE_ERRORS = (OSError, sqlite3.Error)


_VERBS = {'write': 'writing', 'create': 'creating', 'finish': 'finishing'}


def _io_error(action: str, path: Path, exc) -> BagError:
    """One line: what failed (`action`: write, create, finish), where, and why."""
    text = describe_error(exc)
    if getattr(exc, 'errno', None) == errno.ENOSPC or 'disk is full' in text:
        return BagError(f'disk full while {_VERBS[action]} {path}: recording stopped')
    if getattr(exc, 'errno', None) == errno.EFBIG:
        return BagError(f'file size limit reached while {_VERBS[action]} {path}: '
                        'recording stopped')
    return BagError(f'cannot {action} {path}: {text}: recording stopped')


class SplitBagWriter:
    """A rosbag2 bag written as numbered files, split by duration and/or size.

    Use: `open()`, `add_topic(TopicInfo)` for each topic (before or between
    writes), `write(topic, timestamp_ns, data)`, `close()`. Every error is
    raised as BagError with the path and the reason; nothing is dropped
    silently. After a failed write `failed` holds the reason and further
    writes raise it again.
    """

    def __init__(self, bag_dir, storage: str = 'mcap', max_duration_s: float | None = None,
                 max_size_bytes: int | None = None, custom_data: dict | None = None,
                 compression: Compression = NONE):
        self.bag_dir = Path(bag_dir)
        self.storage = storage
        self.extension = storage_extension(storage)
        self.compression = compression
        self._codec = MessageCodec(compression.format) if compression.per_message else None
        if max_duration_s is not None and max_duration_s <= 0:
            raise BagError(f'max_duration_s must be > 0, got {max_duration_s}')
        if max_size_bytes is not None and max_size_bytes <= 0:
            raise BagError(f'max_size_bytes must be > 0, got {max_size_bytes}')
        self.max_duration_ns = None if max_duration_s is None else int(max_duration_s * 1e9)
        self.max_size_bytes = max_size_bytes
        self.custom_data = dict(custom_data or {})
        self.topics: dict = {}
        self.files: list = []
        self.failed = None
        self.lost = 0            # after a failure: messages that no listed file holds
        self._writer = None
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
            raise BagError(f'cannot create bag directory {self.bag_dir}: '
                           f'{describe_error(exc)}') from exc
        self._write_metadata()
        self._open_split()

    def close(self) -> list:
        """Finish the open file and write metadata.yaml; returns the FileInfo list."""
        if self.closed:
            return self.files
        self.closed = True
        if self.failed:              # already reported; the metadata was written then
            return self.files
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
        if self._writer is not None and not self.failed:
            self._guarded('write', self._writer.add_topic, topic)

    def write(self, topic: str, timestamp_ns: int, data, publish_time_ns=None) -> None:
        if self.failed:
            raise BagError(self.failed)
        if self.closed or self._writer is None:
            raise BagError(f'bag {self.bag_dir} is not open for writing')
        if topic not in self.topics:
            raise BagError(f"topic '{topic}' was not added to bag {self.bag_dir}")
        if self._should_split(timestamp_ns):
            self._finish_split()
            self._open_split()
        if self._codec is not None:
            data = self._codec.compress(data)
        self._current.add(topic, int(timestamp_ns))
        self._current_bytes += len(data) + _RECORD_OVERHEAD_BYTES
        self._guarded('write', self._writer.write, topic, timestamp_ns, data, publish_time_ns)

    def flush(self) -> None:
        """Hand buffered messages of the open file to the OS (survives SIGKILL)."""
        if self._writer is not None and not self.failed:
            self._guarded('write', self._writer.flush)

    @property
    def unfinished(self) -> Path | None:
        """The file left in its folder after a failed write (for `repair`), else None."""
        path = self._split_path()
        return path if self.failed and path.exists() else None

    @property
    def message_count(self) -> int:
        """Messages the bag's files hold (those listed in metadata.yaml and the open one)."""
        current = self._current.message_count if self._writer is not None else 0
        return sum(f.message_count for f in self.files) + current

    # -- internals --------------------------------------------------------------------
    def _guarded(self, action, call, *args):
        try:
            return call(*args)
        except _WRITE_ERRORS as exc:
            self._fail(_io_error(action, self._split_path(), exc))

    def _fail(self, error: BagError):
        """Stop writing: keep what the open file holds (see the module doc) and raise `error`.

        The metadata is rewritten for that file; `error` gets a note if the metadata could
        not be written.
        """
        self.failed = str(error)
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.abort()
            self._adopt_failed_split()
        try:
            self._write_metadata()
        except BagError as exc:
            self.failed += f' (and metadata.yaml could not be updated: {exc}; it lists the ' \
                           'files finished before)'
        raise BagError(self.failed) from error

    def _adopt_failed_split(self) -> None:
        """After a failed write: a sqlite3 split's committed rows join the bag as they are."""
        src = self._split_path()
        expected = self._current.message_count
        for side in (Path(f'{src}-journal'), Path(f'{src}-wal')):
            if side.is_file() and not side.is_symlink() and side.stat().st_size == 0:
                side.unlink()          # an empty journal holds nothing to roll back
        journal = any(os.path.lexists(f'{src}{s}') for s in ('-journal', '-wal'))
        if self.storage != 'sqlite3' or not src.exists() or journal:
            # (a journal SQLite could not roll back stays with its file, in its folder, for
            # `repair`: the file is never listed without it)
            self.lost = expected
            return
        try:
            reader = Sqlite3File(src)
        except BagError:
            self.lost = expected
            return
        try:
            info = FileInfo(src.name)
            for topic, stamp, _data in reader.messages():
                info.add(topic, stamp)
        except BagError:
            self.lost = expected
            return
        finally:
            reader.close()
        try:
            src.replace(self.bag_dir / src.name)
        except OSError:
            self.lost = expected
            return
        try:
            self._split_dir().rmdir()
        except OSError:
            pass                       # the file is up and listed; the folder stays
        self.files.append(info)
        self.lost = expected - info.message_count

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
        try:
            self._split_dir().mkdir()
            self._writer = open_writer(self._split_path(), self.storage)
        except _WRITE_ERRORS as exc:
            raise _io_error('create', self._split_path(), exc) from exc
        self._current = FileInfo(split_name(self.bag_dir, self._index) + self.extension)
        self._current_bytes = 0
        for topic in self.topics.values():
            self._guarded('write', self._writer.add_topic, topic)

    def _finish_split(self) -> None:
        """Close the open file and move it up next to metadata.yaml.

        In file compression mode it is compressed first (`<name>.zstd`, moved up before
        the original is removed, so a kill at any point leaves a complete file for
        `repair`).
        """
        src, split_dir = self._split_path(), self._split_dir()
        suffix = self.compression.suffix
        if suffix:
            self._current.stored_as = self._current.path + suffix
        files = self.files + [self._current]
        text = embedded_metadata_text(compose_metadata(
            self.storage, files, list(self.topics.values()), self.custom_data,
            self.compression))
        self._guarded('finish', self._writer.close, text)
        self._writer = None
        packed = src.with_name(src.name + suffix)
        try:
            if suffix:
                compress_file(src, packed)
                packed.replace(self.bag_dir / packed.name)
                src.unlink()
            else:
                src.replace(self.bag_dir / src.name)
            split_dir.rmdir()
        except OSError as exc:
            if suffix and packed.exists():
                packed.unlink(missing_ok=True)      # a partial one; the original stays
            self.lost = self._current.message_count
            self._fail(_io_error('finish', src, exc))
        self.files.append(self._current)
        self._index += 1
        self._write_metadata()

    def _discard_split(self) -> None:
        self._writer.abort()
        shutil.rmtree(self._split_dir(), ignore_errors=True)
        self._writer = None

    def _write_metadata(self) -> None:
        write_metadata(self.bag_dir, compose_metadata(
            self.storage, self.files, list(self.topics.values()), self.custom_data,
            self.compression))
