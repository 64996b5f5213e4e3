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

"""Rebuild metadata.yaml of a bag from its storage files, never destroying one (no rclpy).

What `repair` (and `reindex`) do with each storage file of the bag: the
finished files next to metadata.yaml and an unfinished one the recorder was
writing (`<bag>/<stem>/<stem>.<ext>`, see bag_format):

- a file that opens and reads to its end is left exactly as it is (never
  deleted, truncated or rewritten) and described as it is;
- an unfinished file in its folder whose readable part is complete (a
  sqlite3 file without a pending journal) is copied up next to metadata.yaml;
- a damaged or cut-off file (mcap without footer, a bad chunk, a sqlite3
  file with a pending journal or broken pages) is first copied aside
  (`<name>.damaged`; an unfinished file's original stays in its folder), then
  what can be read from it (mcap record by record up to the damage, sqlite3
  rows up to the damage, read from a copy) is written as a complete file
  under its name. If nothing can be read it is left as it is, out of the
  metadata, and the report says so.

Compressed bags (compression.py): a file compressed whole (`.zstd`) is
decompressed into the temporary folder to be read, and treated as above
(left as it is if it reads to its end; else copied aside, and what
decompressed before the damage salvaged and compressed again under its
name); an unfinished file of such a bag joins it compressed. The bag's
compression is read from the files (`.zstd` names; payloads that are all
zstd frames), so it survives a lost metadata.yaml; payloads that do not
decompress are reported. A previous metadata.yaml naming a compression this
tool cannot read is refused (the new one would lose it).

Then metadata.yaml is written for what the files hold (the recorder's QoS and
type hashes kept where the previous metadata knew them; a previous
metadata.yaml that differs is kept as metadata.yaml.bak). The report says
per file what was found and where counts disagree with the old metadata.
Temporary files live in the bag directory and are removed on every path.
"""

from __future__ import annotations

import os
import re
import shutil
import sqlite3
import tempfile
from dataclasses import dataclass, field
from pathlib import Path, PurePath

from actuator_bags.bag_format import (METADATA_MAX_BYTES, BagError, FileInfo, RefusedBag,
                                      TopicInfo, compose_metadata, create_exclusive,
                                      embedded_metadata_text, metadata_text, open_inside,
                                      parse_metadata, read_metadata, same_type, storage_of,
                                      write_inside, write_metadata)
from actuator_bags.compression import (FORMATS, NONE, Compression, CorruptData, PayloadCheck,
                                       bag_storage_of, compress_stream, compression_of,
                                       decompress_file, split_compressed_name)
from actuator_bags.storage import (describe_error, open_storage, open_writer,
                                   scan_mcap_records)


@dataclass
class FileReport:
    name: str               # relative to the bag
    status: str             # 'ok', 'copied', 'recovered', 'unreadable', 'superseded'
    info: FileInfo | None = None
    note: str = ''

    def line(self) -> str:
        if self.status == 'link':
            return f'  {self.name}: {self.note}'
        count = f'{self.info.message_count} messages' if self.info else 'no messages'
        note = f'; {self.note}' if self.note else ''
        text = {'ok': f'{self.name}: ok, {count} (unchanged){note}',
                'copied': f'{self.name}: unfinished but readable, {count}; copied next to '
                          f'metadata.yaml{note}',
                'recovered': f'{self.name}: {self.note}',
                'unreadable': f'{self.name}: {self.note}',
                'superseded': f'{self.name}: {self.note}'}[self.status]
        return '  ' + text


@dataclass
class RepairReport:
    bag_dir: Path
    files: list                      # FileReport, in bag order
    message_count: int
    previous_count: int | None = None
    count_notes: list = field(default_factory=list)
    backup: str = ''
    compression: Compression = NONE
    unchanged: bool = False          # a healthy bag: nothing written

    @property
    def listed(self) -> list:
        return [r.info.path for r in self.files if r.info is not None
                and r.status in ('ok', 'copied', 'recovered')]

    @property
    def recovered(self) -> list:
        return [r for r in self.files if r.status == 'recovered']

    @property
    def dropped(self) -> list:
        return [r for r in self.files if r.status == 'unreadable']

    def summary(self) -> str:
        said = '' if self.previous_count is None else \
            f' (metadata.yaml said {self.previous_count})'
        packed = f', {self.compression.describe()}' if self.compression.compressed else ''
        if self.unchanged:
            lines = [f'{self.bag_dir}: healthy, nothing changed: metadata.yaml matches its '
                     f'{len(self.listed)} file(s), {self.message_count} messages{packed}']
        else:
            lines = [f'repaired {self.bag_dir}: {len(self.listed)} file(s), '
                     f'{self.message_count} messages{said}{packed}']
        lines += [r.line() for r in self.files]
        lines += [f'  {note}' for note in self.count_notes]
        if self.backup:
            lines.append(f'  the previous metadata.yaml is kept as {self.backup}')
        return '\n'.join(lines)


@dataclass
class _Scan:
    info: FileInfo
    topics: dict
    messages: list | None       # kept only when the file must be rewritten
    problem: str = ''
    payloads: PayloadCheck = None
    embedded: dict | None = None     # the metadata the file embeds (rosbag2's map)
    distro: str = ''                 # the ROS distro the file names (sqlite3 schema table)


def _file_index(path: Path) -> tuple:
    match = re.search(r'_(\d+)$', path.stem)
    return (int(match.group(1)) if match else 0, path.name)


def _read_whole(path: Path, label=None) -> _Scan:
    """Read a storage file that opens; BagError if it does not read to its end."""
    storage = open_storage(path, label)
    try:
        info, payloads = FileInfo(path.name), PayloadCheck()
        for topic, stamp, data in storage.messages():
            info.add(topic, stamp)
            payloads.add(topic, stamp, data)
        embedded = storage.embedded_metadata()
        return _Scan(info, dict(storage.topics), None, payloads=payloads, embedded=embedded,
                     distro=(embedded or {}).get('ros_distro') or storage.distro())
    finally:
        storage.close()


def _with_payloads(scan: _Scan) -> _Scan:
    scan.payloads = PayloadCheck()
    for topic, stamp, data in scan.messages or ():
        scan.payloads.add(topic, stamp, data)
    return scan


def _salvage_mcap(path: Path) -> _Scan:
    contents, _channels, _schemas, kept, error, lost = scan_mcap_records(path)
    if error is None:
        what = ''
    elif isinstance(error, EOFError) and str(error) == 'no footer':
        what = 'no footer (not finished)'
    else:
        what = f'cut off or damaged after {len(kept)} messages ({describe_error(error)})'
    if lost:
        what = '; '.join(filter(None, [what, f'{len(lost)} damaged chunk(s) skipped, the '
                                             f'first: {describe_error(lost[0])}']))
    return _Scan(contents.info, contents.topics, kept, what)


def _salvage_sqlite3(path: Path, work_dir: Path) -> _Scan:
    """Read the rows of a db3 that does not open read-only, from a copy.

    The copy has its journal, so SQLite rolls back an interrupted transaction on the copy,
    never on the original.
    """
    copy = work_dir / path.name
    shutil.copy2(path, copy)
    journal = False
    for suffix in ('-journal', '-wal', '-shm'):
        side = Path(f'{path}{suffix}')
        if side.is_file() and not side.is_symlink():     # a link is never followed
            journal = True
            shutil.copy2(side, Path(f'{copy}{suffix}'))
    if not journal:
        _fit_page_count(copy)
    info, topics, kept, problem = FileInfo(path.name), {}, [], ''
    try:
        conn = sqlite3.connect(str(copy))
        try:
            storage_topics = {}
            for tid, name, msgtype in conn.execute('SELECT id, name, type FROM topics'):
                storage_topics[tid] = name
                topics.setdefault(name, TopicInfo(name, msgtype))
            last = 0
            while True:        # row by row, so a broken page loses only what follows it
                row = conn.execute('SELECT id, topic_id, timestamp, data FROM messages '
                                   'WHERE id > ? ORDER BY id LIMIT 1', (last,)).fetchone()
                if row is None:
                    break
                last, tid, stamp, data = row
                info.add(storage_topics[tid], stamp)
                kept.append((storage_topics[tid], stamp, bytes(data)))
        finally:
            conn.close()
        for suffix in ('-journal', '-wal', '-shm'):
            # what is left next to the copy is a journal SQLite did not need (a hot one is
            # rolled back and removed by the first read); the original keeps its own
            Path(f'{copy}{suffix}').unlink(missing_ok=True)
        try:             # definitions and QoS, as the read-only reader parses them
            reader = open_storage(copy)
            topics.update(reader.topics)
            reader.close()
        except BagError:
            pass
    except (sqlite3.Error, KeyError) as exc:
        problem = describe_error(exc)
    journal = any(os.path.lexists(f'{path}{s}') for s in ('-journal', '-wal'))
    problem = problem or ('not closed by its writer (pending journal)' if journal else '')
    return _Scan(info, topics, kept, problem)


def _fit_page_count(copy: Path) -> None:
    """Make the header of a cut-off db3 copy count the pages that are there.

    A cut-off db3 (e.g. the readable part of a cut-off `.db3.zstd`) still counts the pages
    it had in its header, and SQLite then calls the whole file malformed; with the header
    mended, the rows on the pages present can be read.
    """
    try:
        with copy.open('r+b') as stream:
            header = stream.read(100)
            if len(header) < 100 or not header.startswith(b'SQLite format 3\0'):
                return
            page_size = int.from_bytes(header[16:18], 'big')
            page_size = 65536 if page_size == 1 else page_size
            pages = copy.stat().st_size // page_size
            if 0 < pages < int.from_bytes(header[28:32], 'big'):
                stream.seek(28)
                stream.write(pages.to_bytes(4, 'big'))
    except OSError:
        pass


def _copy_aside(path: Path, suffix: str) -> str:
    """Copy `path` to `<name><suffix>[.N]` beside it; return the copy's name.

    The copy is created exclusively (an existing name, also a symbolic link, is never
    written through).
    """
    names = (f'{path.name}{suffix}' + (f'.{n}' if n else '') for n in range(1000))
    target, out = create_exclusive(path.parent, names)
    try:
        with out, open_inside(path) as src:
            shutil.copyfileobj(src, out, 1 << 20)
    except OSError as exc:
        target.unlink(missing_ok=True)
        raise BagError(f'cannot copy {path.name} aside: {describe_error(exc)} (nothing was '
                       'changed)') from exc
    return target.name


def _write_recovered(scan: _Scan, target: Path, storage: str, embedded: str,
                     work_dir: Path) -> None:
    """Write the recovered messages as a complete file at `target`.

    The file is written in the private work folder, then placed by `_place`; compressed
    whole if `target` is a `.zstd` name. `embedded`: the metadata the file embeds.
    """
    folder = Path(tempfile.mkdtemp(prefix='out-', dir=work_dir))
    tmp = folder / split_compressed_name(target)[0]
    try:
        writer = open_writer(tmp, storage)
        for topic in scan.topics.values():
            writer.add_topic(topic)
        for name, stamp, data in scan.messages:
            writer.write(name, stamp, data)
        writer.close(embedded)
        _place(tmp, target)
    except (OSError, sqlite3.Error) as exc:
        raise BagError(f'cannot write the recovered {target.name}: {describe_error(exc)} '
                       '(nothing was changed)') from exc
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _place(src: Path, target: Path) -> None:
    """Put a copy of `src` at `target`, compressed whole if `target` is a `.zstd` name.

    The copy goes into an exclusive temporary file beside `target`, renamed into place
    (write_inside).
    """
    packed = bool(split_compressed_name(target)[1])

    def fill(out):
        with open_inside(src) as fin:
            if packed:
                compress_stream(fin, out, src.stat().st_size)
            else:
                shutil.copyfileobj(fin, out, 1 << 20)
    write_inside(target, fill)


def _decompressed(path: Path, work_dir: Path) -> tuple:
    """Decompress into work_dir; return (the copy, '' or what is wrong with the file).

    The copy holds what decompressed before any damage.
    """
    folder = work_dir / 'unpacked'         # not work_dir itself: sqlite3 salvage copies there
    folder.mkdir(exist_ok=True)
    copy = folder / split_compressed_name(path)[0]
    copy.unlink(missing_ok=True)
    try:
        decompress_file(path, copy)
        return copy, ''
    except CorruptData as exc:
        copy.touch()
        return copy, f'damaged compressed file ({exc})'
    except OSError as exc:
        raise BagError(f'cannot decompress {path.name} to check it: {describe_error(exc)} '
                       '(nothing was changed)') from exc


def _candidates(bag_dir: Path) -> tuple:
    """Sort the bag's files: (top-level storage files, unfinished ones, superseded ones).

    Top-level files may be compressed whole or not; unfinished ones are in their folder. A
    compressed file whose uncompressed twin is next to it (what a writer killed while
    compressing leaves) is superseded by the twin.
    """
    links = [p for p in bag_dir.iterdir() if p.is_symlink() and bag_storage_of(p)]
    top = [p for p in bag_dir.iterdir() if p.is_file() and not p.is_symlink()
           and bag_storage_of(p) and not p.name.startswith('.')]
    names = {p.name for p in top}
    superseded = [p for p in top if split_compressed_name(p)[1]
                  and split_compressed_name(p)[0] in names]
    top = [p for p in top if p not in superseded]
    unfinished = []
    for folder in bag_dir.iterdir():
        if folder.is_symlink() or not folder.is_dir() or folder.name.startswith('.'):
            continue
        for p in folder.iterdir():
            if p.is_symlink() and storage_of(p):
                links.append(p)
            elif p.is_file() and storage_of(p) and p.stem == folder.name:
                done = any(os.path.lexists(bag_dir / name)
                           for name in [p.name] + [f'{p.name}.{f}' for f in FORMATS])
                (superseded if done else unfinished).append(p)
    return top, unfinished, superseded, links


def _bag_compression(scans: list, previous: Compression) -> Compression:
    """Return the compression the files show.

    Compressed whole if any file is kept as `.zstd`; message compression if every payload
    is a zstd frame (CDR starts with 0x00, never with zstd's magic); no messages at all:
    what the previous metadata said.
    """
    if any(s.info.stored_as for s in scans):
        return Compression('file', 'zstd')
    total = sum(s.payloads.total for s in scans)
    framed = sum(s.payloads.framed for s in scans)
    if total and framed == total:
        return Compression('message', 'zstd')
    if previous.per_message and (framed or not total):
        return previous
    return NONE


def _merge_topics(scans: list, previous) -> list:
    """Collect the topics of every file, the previous metadata's record winning where it fits.

    The previous metadata's type name, serialization format, QoS and hash win where it
    recorded the same type (in any form rosbag2 reads: `pkg/Type` is `pkg/msg/Type`): the
    recorder knew the publishers' QoS better than the file may, and a format the metadata
    names is what rosbag2 plays by.
    """
    known = {t.name: t for t in previous.topics} if previous else {}
    topics = {}
    for scan in scans:
        for name, topic in scan.topics.items():
            old = known.get(name)
            if old is not None and same_type(old.msgtype, topic.msgtype):
                topic = TopicInfo(name, old.msgtype, old.offered_qos or topic.offered_qos,
                                  topic.msgdef, old.rihs01 or topic.rihs01,
                                  old.serialization_format or topic.serialization_format,
                                  topic.msgdef_encoding)
            topics.setdefault(name, topic)
    order = [t.name for t in previous.topics] if previous else []
    return sorted(topics.values(), key=lambda t: (order.index(t.name) if t.name in order
                                                  else len(order), t.name))


def repair_bag(bag_dir) -> RepairReport:
    """Write metadata.yaml of `bag_dir` for what its storage files hold (module doc)."""
    bag_dir = Path(bag_dir)
    if not bag_dir.is_dir():
        raise BagError(f'{bag_dir} is not a directory')
    if (bag_dir / 'metadata.yaml').is_symlink():
        raise RefusedBag(f'{bag_dir / "metadata.yaml"}: a symbolic link; not followed, not '
                         'repaired (nothing was changed)')
    top, unfinished, superseded, links = _candidates(bag_dir)
    if not (top or unfinished):
        raise BagError(f'{bag_dir} holds no .mcap or .db3 file (nor a .zstd one): nothing to '
                       'repair')
    storages = {bag_storage_of(p) for p in top + unfinished}
    if len(storages) > 1:
        raise BagError(f'{bag_dir} mixes mcap and sqlite3 files: not one bag')
    storage = storages.pop()
    try:
        previous = parse_metadata(read_metadata(bag_dir))
    except RefusedBag as exc:
        raise RefusedBag(f'{exc}; not repaired (nothing was changed)') from None
    except BagError:
        previous = None
    # A compression this tool cannot read would be lost from the metadata: refuse.
    try:
        previous_compression = NONE if previous is None else compression_of(
            previous.compression_mode, previous.compression_format, bag_dir / 'metadata.yaml')
    except BagError as exc:
        raise BagError(f'{exc}; not repaired (nothing was changed)') from None
    packed = previous_compression.per_file or any(split_compressed_name(p)[1] for p in top)
    order = [PurePath(f).name for f in previous.relative_file_paths] if previous else []

    def position(path):
        name = path.name
        return (order.index(name) if name in order else len(order),) + _file_index(path)

    def embed(scan, target):
        """Return what a rewritten file embeds: the metadata of that file.

        rosbag2's reader takes counts and times from the storage itself.
        """
        info = FileInfo(split_compressed_name(target)[0], scan.info.start_ns,
                        scan.info.end_ns, scan.info.message_count, dict(scan.info.topic_counts),
                        target.name if split_compressed_name(target)[1] else '')
        kept = (Compression('file', 'zstd') if packed else previous_compression
                if previous_compression.per_message else NONE)
        return embedded_metadata_text(compose_metadata(
            storage, [info], _merge_topics([scan], previous),
            previous.custom_data if previous else None, kept))

    reports, scans = [], []
    work_dir = Path(tempfile.mkdtemp(prefix='.repair-', dir=bag_dir))
    try:
        for path in sorted(top + unfinished, key=position):
            report, scan = _repair_file(path, bag_dir, storage, packed, work_dir, embed)
            reports.append(report)
            if scan is not None:
                scans.append(scan)
    finally:
        shutil.rmtree(work_dir, ignore_errors=True)
    for path in links:
        reports.append(FileReport(path.name if path.parent == bag_dir else
                                  f'{path.parent.name}/{path.name}', 'link', None,
                                  'a symbolic link: not followed, left as it is, not in '
                                  'metadata.yaml'))
    for path in superseded:
        if path.parent == bag_dir:
            note = (f'a compressed copy of {split_compressed_name(path)[0]}, which is next to '
                    'it uncompressed: left as it is, not in metadata.yaml')
        else:
            note = (f'an unfinished original of {path.name} (which is next to metadata.yaml): '
                    'left as it is')
        reports.append(FileReport(f'{path.parent.name}/{path.name}' if path.parent != bag_dir
                                  else path.name, 'superseded', None, note))

    compression = _bag_compression(scans, previous_compression)
    for report, scan in zip([r for r in reports if r.info is not None], scans):
        note = scan.payloads.note(compression.per_message)
        if note:
            report.note = f'{report.note}; {note}' if report.note else note
    files = [s.info for s in scans]
    counts = {}
    for f in files:
        for topic, n in f.topic_counts.items():
            counts[topic] = counts.get(topic, 0) + n
    if _healthy(previous, reports, files, counts, compression, previous_compression, scans):
        return RepairReport(bag_dir, reports, sum(counts.values()), previous.message_count,
                            compression=compression, unchanged=True)
    # facts the storage holds and the new metadata must keep: from metadata.yaml, else
    # from the metadata a storage file embeds (a lost or unreadable metadata.yaml)
    facts = previous or _embedded_facts(scans)
    meta = compose_metadata(storage, files, _merge_topics(scans, facts),
                            facts.custom_data if facts else None, compression,
                            distro=(facts.ros_distro if facts else '') or next(
                                (s.distro for s in scans if s.distro), None))
    backup = _keep_previous_metadata(bag_dir, metadata_text(meta))
    write_metadata(bag_dir, meta)
    report = RepairReport(bag_dir, reports, sum(f.message_count for f in files),
                          previous.message_count if previous else None, backup=backup,
                          compression=compression)
    if previous:
        for topic in sorted(set(counts) | set(previous.topic_counts)):
            if counts.get(topic, 0) != previous.topic_counts.get(topic, 0):
                report.count_notes.append(
                    f'{topic}: the files hold {counts.get(topic, 0)} messages, the previous '
                    f'metadata.yaml said {previous.topic_counts.get(topic, 0)}')
    return report


def _healthy(previous, reports, files, counts, compression, previous_compression,
             scans) -> bool:
    """Tell whether metadata.yaml already says what the files hold.

    True if every file present is intact and listed, every listed file present, the counts
    and the compression agree, and every topic of the files is in it (then `repair`
    changes nothing).
    """
    if previous is None or any(r.status != 'ok' for r in reports):
        return False
    listed = sorted(PurePath(p).name for p in previous.relative_file_paths)
    present = sorted(f.stored_as or f.path for f in files)
    topics = {t.name for t in previous.topics}
    return (listed == present and counts == {t: n for t, n in previous.topic_counts.items()
                                             if n or t in counts}
            and previous.message_count == sum(counts.values())
            and compression == previous_compression
            and all(set(s.topics) <= topics for s in scans))


def _embedded_facts(scans):
    """Return the metadata the first storage file embeds that parses, else None."""
    for scan in scans:
        if scan.embedded:
            try:
                return parse_metadata(scan.embedded, 'embedded metadata')
            except BagError:
                continue
    return None


def _repair_file(path: Path, bag_dir: Path, storage: str, packed: bool,
                 work_dir: Path, embed) -> tuple:
    """Scan one storage file of the bag (module doc); return (FileReport, _Scan or None).

    `packed`: the bag is compressed whole, so an unfinished file joins it compressed too.
    """
    in_place = path.parent == bag_dir
    compressed = bool(split_compressed_name(path)[1])
    target = bag_dir / (path.name + ('.zstd' if packed and not compressed and not in_place
                                     else ''))
    name = path.name if in_place else f'{path.parent.name}/{path.name}'
    readable, damage, why = path, '', ''
    if compressed:
        readable, damage = _decompressed(path, work_dir)
    try:
        if not damage:
            try:
                scan = _read_whole(readable, label=path)
            except BagError as exc:
                why = str(exc).split(': ', 1)[-1]
            else:
                if not in_place:
                    _place(path, target)
                _stored_as(scan.info, target)
                return FileReport(name, 'ok' if in_place else 'copied', scan.info), scan
        scan = _with_payloads(_salvage_mcap(readable) if storage == 'mcap'
                              else _salvage_sqlite3(readable, work_dir))
    finally:
        if compressed:                  # the decompressed copy: not needed any more
            readable.unlink(missing_ok=True)
    problem = damage or scan.problem or why
    if not scan.messages:
        return FileReport(name, 'unreadable', None, f'{problem}; nothing readable: left as it '
                                                    'is, not in metadata.yaml'), None
    if in_place:
        aside = f'; the original is kept as {_copy_aside(path, ".damaged")}'
    else:
        aside = f'; the original stays in {path.parent.name}/'
    _write_recovered(scan, target, storage, embed(scan, target), work_dir)
    _stored_as(scan.info, target)
    return FileReport(name, 'recovered', scan.info,
                      f'{problem}: recovered {scan.info.message_count} messages into '
                      f'{target.name}{aside}'), scan


def _stored_as(info: FileInfo, target: Path) -> None:
    """Name the file as the bag holds it.

    `files[].path` is the storage file's own name, `relative_file_paths` the `.zstd` one of
    a file compressed whole.
    """
    info.path, fmt = split_compressed_name(target)
    info.stored_as = target.name if fmt else ''


def _keep_previous_metadata(bag_dir: Path, new_text: str) -> str:
    """Copy metadata.yaml to metadata.yaml.bak[.N] unless it says what we write.

    The backup is created exclusively.
    """
    path = bag_dir / 'metadata.yaml'
    if not path.is_file():
        return ''
    try:
        with open_inside(path, 'metadata.yaml') as stream:
            if stream.read(METADATA_MAX_BYTES + 1) == new_text.encode('utf8'):
                return ''
    except OSError:
        pass
    return _copy_aside(path, '.bak')
