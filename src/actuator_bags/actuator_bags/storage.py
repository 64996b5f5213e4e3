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

"""One storage file of a bag, read or written on its own (no rclpy).

mcap files go through the `mcap` library (chunk CRCs checked when present),
sqlite3 files through the standard library. Readers open files read-only and
never change them; every problem is a BagError naming the file. Writers
write what Jazzy's storage plugins write: for mcap the `ros2` profile, a
`ros2msg` schema per type, channel metadata `offered_qos_profiles` (YAML
string) and `topic_type_hash`, and the `rosbag2` metadata record at close;
for sqlite3 rosbag2's schema version 4 (tables schema, metadata, topics,
message_definitions, messages).
"""

from __future__ import annotations

import os
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import quote

from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import MCAP0_MAGIC as MCAP_MAGIC
from mcap.writer import CompressionType, Writer as McapWriter

from actuator_bags.bag_format import (BAG_VERSION, MESSAGE_FLOOR_BYTES, MESSAGE_MAX_BYTES,
                                      METADATA_MAX_BYTES,
                                      BagError, FileInfo, output_limit,
                                      RefusedBag, TopicInfo, load_yaml, offered_qos_yaml,
                                      open_inside, parse_offered_qos, ros_distro, storage_of)

#: rosbag2's sqlite3 schema version (rosbag2_storage_sqlite3, Jazzy).
SQLITE_SCHEMA_VERSION = 4
#: mcap chunk size [bytes]; a chunk is also closed by flush().
MCAP_CHUNK_BYTES = 1024 * 1024
LIBRARY = 'actuator_bags'
# Whatever a third-party parser raises on damaged bytes (struct, zstd, lz4, CRC, sqlite
# errors, ...) means the same to the user: the file is damaged at that point.
_READ_ERRORS = (Exception,)


def describe_error(exc) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    if isinstance(exc, sqlite3.Error) and str(exc):
        return str(exc)               # SQLite's own words ("database disk image is malformed")
    return f'{type(exc).__name__}: {exc}' if str(exc) else type(exc).__name__


def _damaged(path, exc) -> BagError:
    return BagError(f'{path}: damaged or unreadable ({describe_error(exc)})')


@dataclass
class FileContents:
    """Topics and message statistics of one storage file."""

    topics: dict = field(default_factory=dict)    # name -> TopicInfo
    info: FileInfo = None


def channel_topic(channel, schema) -> TopicInfo:
    """TopicInfo of an mcap channel record and its schema record (None if schemaless)."""
    meta = channel.metadata or {}
    return TopicInfo(channel.topic, schema.name if schema else '',
                     tuple(parse_offered_qos(meta.get('offered_qos_profiles', ''))),
                     schema.data.decode('utf8', 'replace') if schema else '',
                     meta.get('topic_type_hash', ''), channel.message_encoding,
                     schema.encoding if schema else '')


def open_storage(path, label=None) -> 'McapFile | Sqlite3File':
    """Open a read-only reader for a .mcap or .db3 file (BagError if it is neither).

    Errors name `label` (default: the path), e.g. the compressed file a decompressed copy
    came from.
    """
    storage = storage_of(path)
    if storage == 'mcap':
        return McapFile(path, label)
    if storage == 'sqlite3':
        return Sqlite3File(path, label)
    raise BagError(f'{label or path}: not a storage file (.mcap or .db3)')


class McapFile:
    """Read-only mcap file; `complete` is False when it has no footer (cut off or unfinished)."""

    storage = 'mcap'

    def __init__(self, path, label=None):
        self.path = Path(path)
        self.label = label or self.path
        try:
            self._stream = open_inside(self.path, 'storage file')
        except OSError as exc:
            raise _damaged(self.label, exc) from exc
        if not self._ends_with_magic():
            self.close()
            raise BagError(f'{self.label}: cut off or not finished (no mcap footer); `repair` '
                           'recovers what such a file holds')
        try:
            self._reader = make_reader(self._stream, validate_crcs=True)
            self._summary = self._reader.get_summary()
        except _READ_ERRORS as exc:
            self.close()
            raise BagError(f'{self.label}: not a complete mcap file ({describe_error(exc)}); '
                           '`repair` recovers what a cut-off or unfinished file holds') from exc
        for index in (self._summary.chunk_indexes if self._summary else ()):
            limit = output_limit(index.compressed_size, MESSAGE_FLOOR_BYTES, MESSAGE_MAX_BYTES)
            if index.uncompressed_size > limit:
                self.close()
                raise RefusedBag(f'{self.label}: a chunk of {index.compressed_size} bytes '
                                 f'claims {index.uncompressed_size} bytes uncompressed, over '
                                 f'the limit of {limit}; refused (a decompression bomb?)')
        self._topics = None

    def _ends_with_magic(self) -> bool:
        try:
            size = self._stream.seek(0, 2)
            self._stream.seek(max(0, size - len(MCAP_MAGIC)))
            return size >= 2 * len(MCAP_MAGIC) and self._stream.read() == MCAP_MAGIC
        finally:
            self._stream.seek(0)

    def close(self) -> None:
        self._stream.close()

    def embedded_metadata(self) -> dict | None:
        """Return the metadata the last `rosbag2` metadata record embeds (None: none readable)."""
        try:
            texts = [m.metadata.get('serialized_metadata', '')
                     for m in self._reader.iter_metadata() if m.name == 'rosbag2']
        except _READ_ERRORS:
            return None
        return _embedded(texts[-1] if texts else '', self.label)

    def distro(self) -> str:
        return (self.embedded_metadata() or {}).get('ros_distro') or ''

    @property
    def topics(self) -> dict:
        """Topic name -> TopicInfo from the file's schemas and channels."""
        if self._topics is None:
            if self._summary is not None:
                channels, schemas = self._summary.channels, self._summary.schemas
            else:  # no summary section: the channel records are in the data section
                channels, schemas = scan_mcap_records(self.path, messages=False)[1:]
            self._topics = {}
            for channel in channels.values():
                self._topics.setdefault(channel.topic, channel_topic(
                    channel, schemas.get(channel.schema_id)))
        return self._topics

    def statistics(self) -> dict | None:
        """Topic name -> message count from the summary's statistics (None if it has none)."""
        stats = self._summary.statistics if self._summary else None
        if stats is None:
            return None
        counts = {}
        for cid, count in stats.channel_message_counts.items():
            name = self._summary.channels[cid].topic
            counts[name] = counts.get(name, 0) + count
        return counts

    def messages(self, topics=None):
        """(topic, log time ns, data) in log-time order; BagError at a damaged record."""
        try:
            for _schema, channel, message in self._reader.iter_messages(
                    topics=None if topics is None else list(topics), log_time_order=True):
                yield channel.topic, message.log_time, message.data
        except _READ_ERRORS as exc:
            raise _damaged(self.label, exc) from exc


class Sqlite3File:
    """Read-only db3 file of any rosbag2 schema version (1 to 4)."""

    storage = 'sqlite3'

    def __init__(self, path, label=None):
        self.path = Path(path)
        self.label = label or self.path
        if self.path.is_symlink():
            raise RefusedBag(f'{self.label}: a symbolic link; not followed (a storage file '
                             'must be in the bag itself)')
        if not self.path.is_file():
            raise BagError(f'{self.label}: no such file')
        journal = [p for p in (Path(f'{self.path}-journal'), Path(f'{self.path}-wal'))
                   if p.exists() and p.stat().st_size > 0]
        if journal:
            raise BagError(f'{self.label}: not closed by its writer ({journal[0].name} next to '
                           'it); `repair` recovers what it holds without changing it')
        try:
            # immutable: no locks, and no -wal/-shm files created next to a WAL-mode file
            # (safe: a pending journal or WAL was refused above)
            # (read-only, so it may be read from another thread than the one that opened it)
            self._conn = sqlite3.connect(f'file:{quote(str(self.path))}?mode=ro&immutable=1',
                                         uri=True, check_same_thread=False)
            self._columns = {r[1] for r in self._conn.execute('PRAGMA table_info(topics)')}
            if not self._columns:
                raise sqlite3.DatabaseError('no topics table')
            self._topics = self._read_topics()
        except sqlite3.Error as exc:
            self.close()
            raise _damaged(self.label, exc) from exc

    def close(self) -> None:
        conn = getattr(self, '_conn', None)
        if conn is not None:
            conn.close()

    def _one(self, query) -> str:
        try:
            row = self._conn.execute(query).fetchone()
        except sqlite3.Error:
            return ''
        return str(row[0]) if row and row[0] is not None else ''

    def embedded_metadata(self) -> dict | None:
        """Return the metadata the last row of the `metadata` table holds (None: none readable)."""
        return _embedded(self._one('SELECT metadata FROM metadata ORDER BY id DESC LIMIT 1'),
                         self.label)

    def distro(self) -> str:
        """Return the ROS distro the `schema` table names ('' for schema versions before 3)."""
        return self._one('SELECT ros_distro FROM schema')

    def _read_topics(self) -> dict:
        tables = {r[0] for r in self._conn.execute(
            "SELECT name FROM sqlite_master WHERE type='table'")}
        defs = {}
        if 'message_definitions' in tables:
            for msgtype, encoding, text in self._conn.execute(
                    'SELECT topic_type, encoding, encoded_message_definition '
                    'FROM message_definitions'):
                defs[msgtype] = (text, encoding)
        wanted = ['id', 'name', 'type', 'serialization_format', 'offered_qos_profiles',
                  'type_description_hash']
        present = [c for c in wanted if c in self._columns]
        self._ids = {}
        topics = {}
        for row in self._conn.execute(f'SELECT {", ".join(present)} FROM topics'):
            values = dict(zip(present, row))
            text, encoding = defs.get(values['type'], ('', ''))
            self._ids[values['id']] = values['name']
            topics.setdefault(values['name'], TopicInfo(
                values['name'], values['type'],
                tuple(parse_offered_qos(values.get('offered_qos_profiles', ''))), text,
                values.get('type_description_hash', '') or '',
                values.get('serialization_format', 'cdr'), encoding))
        return topics

    @property
    def topics(self) -> dict:
        return self._topics

    def statistics(self) -> dict:
        try:
            rows = self._conn.execute(
                'SELECT topic_id, count(*) FROM messages GROUP BY topic_id').fetchall()
        except sqlite3.Error as exc:
            raise _damaged(self.label, exc) from exc
        counts = {}
        for tid, count in rows:
            name = self._ids.get(tid, f'<topic id {tid}>')
            counts[name] = counts.get(name, 0) + count
        return counts

    def messages(self, topics=None):
        ids = [i for i, n in self._ids.items() if topics is None or n in topics]
        query = (f'SELECT topic_id, timestamp, data FROM messages WHERE topic_id IN '
                 f'({",".join("?" * len(ids))}) ORDER BY timestamp, id')
        try:
            for tid, stamp, data in self._conn.execute(query, ids):
                yield self._ids[tid], stamp, data
        except sqlite3.Error as exc:
            raise _damaged(self.label, exc) from exc


def _embedded(text: str, label) -> dict | None:
    """Parse embedded metadata text into the map rosbag2 decodes.

    The whole-document form this project wrote before is read too; None if there is none
    or it is not a map. A bomb in it is refused as in metadata.yaml (RefusedBag).
    """
    if not text:
        return None
    if len(text) > METADATA_MAX_BYTES:
        raise RefusedBag(f'{label}: embedded metadata larger than '
                         f'{METADATA_MAX_BYTES // 2**20} MiB; refused')
    try:
        data = load_yaml(text, f'{label}: embedded metadata')
    except RefusedBag:
        raise
    except BagError:
        return None
    if isinstance(data, dict) and isinstance(data.get('rosbag2_bagfile_information'), dict):
        data = data['rosbag2_bagfile_information']
    return data if isinstance(data, dict) else None


def scan_mcap_records(path, messages=True):
    """Read an mcap file record by record from the start, as far as it is intact.

    A chunk whose CRC fails or that does not decompress is skipped (its messages
    lost, the chunks after it read); the scan stops where the records themselves
    can no longer be framed (a cut, a broken record length). Returns (FileContents,
    channels, schemas, kept, error, lost): `kept` is the list of (topic, log
    time, data) when `messages` is true, `error` the exception that stopped the
    scan (None if the footer was reached), `lost` how many chunks were skipped.
    """
    path = Path(path)
    contents = FileContents(info=FileInfo(path.name))
    schemas, channels, kept, error, footer, lost = {}, {}, [], None, False, []

    def take(record):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            channel = channels[record.channel_id]
            contents.info.add(channel.topic, record.log_time)
            if messages:
                kept.append((channel.topic, record.log_time, record.data))

    try:
        with open_inside(path, 'storage file') as stream:
            size = os.fstat(stream.fileno()).st_size       # no record is longer than that
            for record in StreamReader(stream, emit_chunks=True, validate_crcs=True,
                                       record_size_limit=size).records:
                if isinstance(record, Chunk):
                    limit = output_limit(len(record.data), MESSAGE_FLOOR_BYTES,
                                         MESSAGE_MAX_BYTES)
                    try:
                        if record.uncompressed_size > limit:
                            raise ValueError(f'claims {record.uncompressed_size} bytes')
                        inner = breakup_chunk(record, validate_crc=True)
                    except Exception as exc:  # noqa: BLE001 - a damaged chunk: skip it
                        lost.append(exc)
                        continue
                    for item in inner:
                        take(item)
                elif isinstance(record, Footer):
                    footer = True
                else:
                    take(record)
    except Exception as exc:  # noqa: BLE001 - a cut-off file ends in any parse error
        error = exc
    if error is None and not footer:
        error = EOFError('no footer')
    for channel in channels.values():
        contents.topics.setdefault(channel.topic,
                                   channel_topic(channel, schemas.get(channel.schema_id)))
    if messages:
        return contents, channels, schemas, kept, error, lost
    return contents, channels, schemas


# -- writers ---------------------------------------------------------------------------------
class McapFileWriter:
    """Writes one mcap file as Jazzy's rosbag2_storage_mcap does (uncompressed chunks)."""

    storage = 'mcap'

    def __init__(self, path):
        self.path = Path(path)
        self._stream = self.path.open('xb')
        self._writer = McapWriter(self._stream, chunk_size=MCAP_CHUNK_BYTES,
                                  compression=CompressionType.NONE)
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schemas = {}
        self._channels = {}

    def add_topic(self, topic: TopicInfo) -> None:
        if topic.msgtype not in self._schemas:
            self._schemas[topic.msgtype] = self._writer.register_schema(
                topic.msgtype, topic.msgdef_encoding or 'ros2msg', topic.msgdef.encode('utf8'))
        self._channels[topic.name] = self._writer.register_channel(
            topic.name, topic.serialization_format, self._schemas[topic.msgtype],
            {'offered_qos_profiles': offered_qos_yaml(topic.offered_qos),
             'topic_type_hash': topic.rihs01})

    def write(self, topic: str, timestamp_ns: int, data, publish_time_ns=None) -> None:
        self._writer.add_message(self._channels[topic], int(timestamp_ns), bytes(data),
                                 int(timestamp_ns if publish_time_ns is None
                                     else publish_time_ns))

    def flush(self) -> None:
        self._writer.flush()

    def close(self, metadata_yaml: str = '') -> None:
        try:
            if metadata_yaml:
                self._writer.add_metadata('rosbag2', {'serialized_metadata': metadata_yaml})
            self._writer.finish()
        finally:
            self._stream.close()

    def abort(self) -> None:
        """Close without index and footer (what a killed writer leaves; `repair` reads it)."""
        try:
            self._stream.close()
        except OSError:
            pass


class Sqlite3FileWriter:
    """Writes one db3 file with rosbag2's schema; rows are committed by flush() and close()."""

    storage = 'sqlite3'
    SCHEMA = (
        'CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);'
        'CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, '
        'metadata TEXT NOT NULL);'
        'CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, '
        'serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, '
        'type_description_hash TEXT NOT NULL);'
        'CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL, '
        'encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL, '
        'type_description_hash TEXT NOT NULL);'
        'CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, '
        'timestamp INTEGER NOT NULL, data BLOB NOT NULL);'
        'CREATE INDEX timestamp_idx ON messages (timestamp ASC);')

    def __init__(self, path):
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(17, 'File exists', str(self.path))
        self._conn = sqlite3.connect(str(self.path), isolation_level=None)
        self._conn.executescript(self.SCHEMA)
        self._conn.execute('INSERT INTO schema VALUES (?, ?)',
                           (SQLITE_SCHEMA_VERSION, ros_distro()))
        self._conn.execute('BEGIN')
        self._ids = {}
        self._types = set()

    def add_topic(self, topic: TopicInfo) -> None:
        cur = self._conn.execute(
            'INSERT INTO topics (name, type, serialization_format, offered_qos_profiles, '
            'type_description_hash) VALUES (?, ?, ?, ?, ?)',
            (topic.name, topic.msgtype, topic.serialization_format,
             offered_qos_yaml(topic.offered_qos), topic.rihs01))
        self._ids[topic.name] = cur.lastrowid
        if topic.msgtype not in self._types:
            self._types.add(topic.msgtype)
            self._conn.execute(
                'INSERT INTO message_definitions (topic_type, encoding, '
                'encoded_message_definition, type_description_hash) VALUES (?, ?, ?, ?)',
                (topic.msgtype, topic.msgdef_encoding or 'ros2msg', topic.msgdef,
                 topic.rihs01))

    def write(self, topic: str, timestamp_ns: int, data, publish_time_ns=None) -> None:
        self._conn.execute('INSERT INTO messages (timestamp, topic_id, data) VALUES (?, ?, ?)',
                           (int(timestamp_ns), self._ids[topic], bytes(data)))

    def flush(self) -> None:
        self._conn.execute('COMMIT')
        self._conn.execute('BEGIN')

    def close(self, metadata_yaml: str = '') -> None:
        try:
            if metadata_yaml:
                self._conn.execute(
                    'INSERT INTO metadata (metadata_version, metadata) VALUES (?, ?)',
                    (BAG_VERSION, metadata_yaml))
            self._conn.execute('COMMIT')
        finally:
            self._conn.close()

    def abort(self) -> None:
        """Close keeping what was committed (rows since the last flush are rolled back)."""
        try:
            self._conn.rollback()
        except sqlite3.Error:
            pass
        finally:
            self._conn.close()


def open_writer(path, storage: str):
    return McapFileWriter(path) if storage == 'mcap' else Sqlite3FileWriter(path)
