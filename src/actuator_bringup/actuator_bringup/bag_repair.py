"""Rebuild metadata.yaml of a bag whose recorder died (no rclpy).

Reads every storage file present: finished files next to metadata.yaml and
the unfinished one the recorder was writing (`<bag>/<bag>_<i>/<bag>_<i>.ext`).
mcap files are read record by record (the mcap library's StreamReader, which
needs no summary section), so a file cut off mid-chunk yields every message
of its complete chunks; sqlite3 files yield their committed rows. An
unfinished or truncated file is rewritten as a proper storage file with the
messages recovered from it (or dropped, with the reason, if nothing was
recoverable); then metadata.yaml is written from what the files hold.
"""

from __future__ import annotations

import re
import shutil
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.msg import get_types_from_msg

from actuator_bringup.bag_format import (BagError, FileInfo, TopicInfo, compose_metadata,
                                         parse_offered_qos, read_metadata, write_metadata)


@dataclass
class ScannedFile:
    """What one storage file holds."""

    path: Path
    storage: str
    complete: bool
    topics: dict = field(default_factory=dict)    # name -> TopicInfo
    messages: list = field(default_factory=list)  # (topic, timestamp_ns, bytes) if kept
    info: FileInfo = None
    problem: str = ''


@dataclass
class RepairReport:
    bag_dir: Path
    files: list
    recovered: list
    dropped: list
    message_count: int

    def summary(self) -> str:
        lines = [f'repaired {self.bag_dir}: {len(self.files)} file(s), '
                 f'{self.message_count} messages']
        lines += [f'  recovered unfinished file {name}: {count} messages ({why})'
                  for name, count, why in self.recovered]
        lines += [f'  dropped {name}: {why}' for name, why in self.dropped]
        return '\n'.join(lines)


def _hash_of(msgtype: str, msgdef: str) -> str:
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(msgdef, msgtype))
    return store.hash_rihs01(msgtype)


def scan_mcap(path: Path, keep_messages: bool) -> ScannedFile:
    """Read an mcap file record by record; stops cleanly at a truncation."""
    scanned = ScannedFile(path, 'mcap', complete=False, info=FileInfo(path.name))
    schemas, channels = {}, {}
    try:
        with path.open('rb') as stream:
            for record in StreamReader(stream, emit_chunks=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                    schema = schemas.get(record.schema_id)
                    msgdef = schema.data.decode() if schema else ''
                    qos = parse_offered_qos(record.metadata.get('offered_qos_profiles', ''))
                    scanned.topics.setdefault(record.topic, TopicInfo(
                        record.topic, schema.name if schema else '', tuple(qos), msgdef,
                        _hash_of(schema.name, msgdef) if msgdef else '',
                        record.message_encoding))
                elif isinstance(record, Message):
                    topic = channels[record.channel_id].topic
                    scanned.info.add(topic, record.log_time)
                    if keep_messages:
                        scanned.messages.append((topic, record.log_time, bytes(record.data)))
                elif isinstance(record, Footer):
                    scanned.complete = True
    except Exception as exc:  # noqa: BLE001 - a truncated file ends in any parse error
        scanned.problem = f'truncated after {scanned.info.message_count} messages ({exc!r})'
    if not scanned.complete and not scanned.problem:
        scanned.problem = 'no footer (file not finished)'
    return scanned


def scan_sqlite3(path: Path, keep_messages: bool) -> ScannedFile:
    """Read the committed rows of a db3 file (opening it rolls back a torn transaction)."""
    scanned = ScannedFile(path, 'sqlite3', complete=True, info=FileInfo(path.name))
    try:
        conn = sqlite3.connect(str(path))
        try:
            defs = dict(conn.execute(
                'SELECT topic_type, encoded_message_definition FROM message_definitions'))
            names = {}
            for tid, name, msgtype, fmt, qos, rihs in conn.execute(
                    'SELECT id, name, type, serialization_format, offered_qos_profiles, '
                    'type_description_hash FROM topics'):
                names[tid] = name
                scanned.topics[name] = TopicInfo(name, msgtype, tuple(parse_offered_qos(qos)),
                                                 defs.get(msgtype, ''), rihs, fmt)
            for tid, stamp, data in conn.execute(
                    'SELECT topic_id, timestamp, data FROM messages ORDER BY id'):
                scanned.info.add(names[tid], stamp)
                if keep_messages:
                    scanned.messages.append((names[tid], stamp, bytes(data)))
            (done,) = conn.execute('SELECT count(*) FROM metadata').fetchone()
            scanned.complete = done > 0
            if not scanned.complete:
                scanned.problem = 'not closed by the recorder'
        finally:
            conn.close()
    except sqlite3.DatabaseError as exc:
        scanned.complete = False
        scanned.problem = f'unreadable sqlite3 file ({exc})'
    return scanned


def _rewrite(scanned: ScannedFile, target: Path) -> None:
    """Write the recovered messages of `scanned` as a finished storage file at `target`."""
    tmp_dir = target.parent / ('.repair_' + target.stem)
    shutil.rmtree(tmp_dir, ignore_errors=True)
    plugin = StoragePlugin.MCAP if scanned.storage == 'mcap' else StoragePlugin.SQLITE3
    writer = Writer(tmp_dir, version=9, storage_plugin=plugin)
    writer.open()
    conns = {}
    for topic in scanned.topics.values():
        conns[topic.name] = writer.add_connection(
            topic.name, topic.msgtype, msgdef=topic.msgdef, rihs01=topic.rihs01,
            serialization_format=topic.serialization_format,
            offered_qos_profiles=list(topic.offered_qos))
    for name, stamp, data in scanned.messages:
        writer.write(conns[name], stamp, data)
    writer.close()
    (tmp_dir / (tmp_dir.name + target.suffix)).replace(target)
    shutil.rmtree(tmp_dir)


def _file_index(path: Path) -> int:
    match = re.search(r'_(\d+)$', path.stem)
    return int(match.group(1)) if match else 0


def repair_bag(bag_dir) -> RepairReport:
    """Rebuild metadata.yaml of `bag_dir` from the storage files it holds."""
    bag_dir = Path(bag_dir)
    if not bag_dir.is_dir():
        raise BagError(f'{bag_dir} is not a directory')
    candidates = []
    for ext, storage in (('.mcap', 'mcap'), ('.db3', 'sqlite3')):
        candidates += [(p, storage, True) for p in bag_dir.glob('*' + ext)]
        candidates += [(p, storage, False) for p in bag_dir.glob('*/*' + ext)
                       if p.parent.name == p.stem and not p.stem.startswith('.')]
    if not candidates:
        raise BagError(f'{bag_dir} holds no .mcap or .db3 file: nothing to repair')
    storages = {c[1] for c in candidates}
    if len(storages) > 1:
        raise BagError(f'{bag_dir} mixes mcap and sqlite3 files')
    storage = storages.pop()
    try:
        known = {t['topic_metadata']['name']: t['topic_metadata']
                 for t in read_metadata(bag_dir).get('topics_with_message_count', [])}
    except BagError:
        known = {}

    files, recovered, dropped, topics = [], [], [], {}
    for path, _, in_place in sorted(candidates, key=lambda c: _file_index(c[0])):
        scan = scan_mcap if storage == 'mcap' else scan_sqlite3
        scanned = scan(path, keep_messages=False)
        if not (in_place and scanned.complete):
            scanned = scan(path, keep_messages=True)
            target = bag_dir / path.name
            if scanned.info.message_count == 0 and not scanned.topics:
                dropped.append((path.name, scanned.problem + '; no message recoverable'))
                _remove(path, in_place)
                continue
            _rewrite(scanned, target)
            if not in_place:
                shutil.rmtree(path.parent)
            recovered.append((path.name, scanned.info.message_count,
                              scanned.problem or 'unfinished'))
            scanned.info.path = target.name
        files.append(scanned.info)
        for name, topic in scanned.topics.items():
            topics.setdefault(name, topic)
    topic_list = []
    for name, topic in topics.items():
        meta = known.get(name)
        if meta and meta.get('type') == topic.msgtype:  # recorder's QoS and hash win
            topic = TopicInfo(name, topic.msgtype,
                              tuple(parse_offered_qos(meta.get('offered_qos_profiles'))),
                              topic.msgdef, meta.get('type_description_hash') or topic.rihs01,
                              topic.serialization_format)
        topic_list.append(topic)
    write_metadata(bag_dir, compose_metadata(storage, files, topic_list))
    return RepairReport(bag_dir, [f.path for f in files], recovered, dropped,
                        sum(f.message_count for f in files))


def _remove(path: Path, in_place: bool) -> None:
    if in_place:
        path.unlink()
    else:
        shutil.rmtree(path.parent)
