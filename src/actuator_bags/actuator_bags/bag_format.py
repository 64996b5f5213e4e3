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

"""rosbag2 bag layout shared by every bag tool (no rclpy).

A bag is a directory holding `metadata.yaml` and one or more storage files
(`<bag>_<i>.mcap` or `<bag>_<i>.db3`, the names `ros2 bag record` gives its
splits). Metadata is written in rosbag2 format version 9, the version Jazzy's
rosbag2 (0.26) writes and reads: `offered_qos_profiles` is a YAML list of
dicts with lower-case policy names, every topic has a `type_description_hash`
(RIHS01), and `files` lists each storage file with its own start, duration
and message count. Bags of versions 4 to 9 are read (`parse_metadata`).

While a split is being written it lives in `<bag>/<bag>_<i>/<bag>_<i>.<ext>`;
when it is finished it is moved up next to `metadata.yaml` and the metadata
is rewritten, so a bag killed outright is readable up to its last finished
file and `repair` finds the unfinished one.
"""

from __future__ import annotations

import errno
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path, PurePath

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
import yaml
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos

#: rosbag2 metadata version written (Jazzy writes and reads 9).
BAG_VERSION = 9
STORAGE_EXTENSIONS = {'mcap': '.mcap', 'sqlite3': '.db3'}
IMAGE_TYPES = frozenset({'sensor_msgs/msg/Image', 'sensor_msgs/msg/CompressedImage'})
#: what rcl appends to a service name for its introspection (service event) topic.
SERVICE_EVENT_SUFFIX = '/_service_event'


#: the largest metadata.yaml read [bytes] (rosbag2's are a few kB; one per topic and file).
METADATA_MAX_BYTES = 16 * 1024 * 1024
#: the deepest nesting of YAML collections read (metadata.yaml needs 5).
YAML_MAX_DEPTH = 32
#: decompression limits: output may exceed MAX_RATIO x input only up to the floor, and
#: never the absolute limit (a message; a file compressed whole). rosbag2's zstd level 1
#: gives 1.8x on a noisy camera frame, about 280x on a bag of flat simulated frames.
MAX_RATIO = 1024
MESSAGE_FLOOR_BYTES, MESSAGE_MAX_BYTES = 16 << 20, 1 << 30
FILE_FLOOR_BYTES, FILE_MAX_BYTES = 64 << 20, 64 << 30


def output_limit(input_bytes: int, floor: int, absolute: int) -> int:
    """Return the most bytes `input_bytes` of zstd may decompress to here."""
    return min(absolute, max(floor, MAX_RATIO * input_bytes))


class BagError(RuntimeError):
    """A bag cannot be created, written, read or repaired; the message says why."""

    exit_code = 1


class RefusedBag(BagError):
    """Refuse a bag that would lead a tool outside it or into unbounded work.

    Outside: a path leaving the bag, a symbolic link; unbounded work: YAML aliases, sizes,
    decompression bombs. Refused in one line, exit code 2.
    """

    exit_code = 2


@dataclass(frozen=True)
class TopicInfo:
    """One recorded topic: name, type, offered QoS, definition and type hash."""

    name: str
    msgtype: str
    offered_qos: tuple = ()
    msgdef: str = ''
    rihs01: str = ''
    serialization_format: str = 'cdr'
    msgdef_encoding: str = 'ros2msg'


@dataclass
class FileInfo:
    """One storage file of a bag: name relative to the bag and what it holds.

    `stored_as` is the name on disk when it differs from the storage file's own
    name: `<path>.zstd` for a file compressed whole (`relative_file_paths`
    lists that name, `files[].path` the storage file's, as rosbag2 writes).
    """

    path: str
    start_ns: int = 0
    end_ns: int = 0
    message_count: int = 0
    topic_counts: dict = field(default_factory=dict)
    stored_as: str = ''

    def add(self, topic: str, timestamp_ns: int) -> None:
        if self.message_count == 0:
            self.start_ns = self.end_ns = timestamp_ns
        else:
            self.start_ns = min(self.start_ns, timestamp_ns)
            self.end_ns = max(self.end_ns, timestamp_ns)
        self.message_count += 1
        self.topic_counts[topic] = self.topic_counts.get(topic, 0) + 1


@dataclass(frozen=True)
class BagMetadata:
    """What metadata.yaml says, normalised over metadata versions 4 to 9."""

    version: int
    storage: str
    relative_file_paths: tuple
    start_ns: int
    duration_ns: int
    message_count: int
    topics: tuple            # TopicInfo, in the order of the file
    topic_counts: dict       # topic name -> message count
    files: tuple = ()        # FileInfo (version >= 5), else empty
    ros_distro: str = ''
    compression_format: str = ''
    compression_mode: str = ''
    custom_data: dict | None = None


def full_type_name(msgtype: str) -> str:
    """Return a type name as rosbag2's typesupport lookup reads it.

    `pkg/Type` is `pkg/msg/Type` (rosbag2_cpp's extract_type_identifier), every other
    form is left as it is.
    """
    parts = str(msgtype).split('/')
    return f'{parts[0]}/msg/{parts[1]}' if len(parts) == 2 and all(parts) else str(msgtype)


def same_type(a: str, b: str) -> bool:
    return full_type_name(a) == full_type_name(b)


def storage_extension(storage: str) -> str:
    try:
        return STORAGE_EXTENSIONS[storage]
    except KeyError:
        raise BagError(f"unknown storage '{storage}': use one of "
                       f'{", ".join(STORAGE_EXTENSIONS)}') from None


def storage_of(path) -> str | None:
    """Storage id of a storage file by its extension ('mcap', 'sqlite3'), else None."""
    suffix = Path(path).suffix
    return next((s for s, ext in STORAGE_EXTENSIONS.items() if ext == suffix), None)


def split_name(bag_dir: Path, index: int) -> str:
    """Stem of the index-th storage file, as `ros2 bag record` names splits."""
    return f'{Path(bag_dir).name}_{index}'


def ros_distro() -> str:
    """Return the distro written into metadata: $ROS_DISTRO, `jazzy` when unset (pip wheels)."""
    return os.environ.get('ROS_DISTRO') or 'jazzy'


# -- QoS -------------------------------------------------------------------------------------
def qos_from_values(history: int, depth: int, reliability: int, durability: int,
                    deadline_ns: int = 0, lifespan_ns: int = 0, liveliness: int = 1,
                    lease_ns: int = 0, avoid_ros_namespace_conventions: bool = False) -> Qos:
    """Build a rosbags Qos from rmw enum values (rclpy's QoSProfile fields), durations in ns."""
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


def parse_offered_qos(value) -> list:
    """Parse offered_qos_profiles into a list of rosbags Qos.

    The input is the v9 list, or the YAML string of v4-v8 and of storage files; [] when
    empty or unreadable (QoS is advisory). A string is parsed with bounded work
    (load_yaml) before rosbags normalises the profiles.
    """
    if not value:
        return []
    try:
        if isinstance(value, (str, bytes)):
            value = load_yaml(value, 'offered_qos_profiles')
        return parse_qos(value)
    except Exception:  # noqa: BLE001 - a malformed profile must not make a bag unreadable
        return []


def dump_yaml(data) -> str:
    """Dump block-style YAML with keys in the given order, one line per scalar.

    The long RIHS01 hashes stay on their key's line, as rosbag2 writes them.
    """
    return yaml.safe_dump(data, default_flow_style=False, sort_keys=False, width=4096)


def offered_qos_yaml(profiles) -> str:
    """Return the offered QoS as the YAML string Jazzy stores next to each topic in a file.

    That is mcap channel metadata `offered_qos_profiles`, sqlite3
    `topics.offered_qos_profiles`.
    """
    profiles = list(profiles)
    return dump_yaml(dump_qos_v9(profiles)).rstrip('\n') if profiles else ''


# -- service events (`ros2 bag info` lists them apart) --------------------------------------
def is_service_event_topic(name: str, msgtype: str) -> bool:
    """rosbag2's rule: name ends in /_service_event, type is `pkg/srv/Name_Event`."""
    return (len(name) > len(SERVICE_EVENT_SUFFIX) and name.endswith(SERVICE_EVENT_SUFFIX)
            and '/srv/' in msgtype and msgtype.endswith('_Event')
            and len(msgtype) > len('_Event'))


def service_of_event_topic(name: str, msgtype: str) -> tuple:
    """(service name, service type) of a service event topic."""
    return name[:-len(SERVICE_EVENT_SUFFIX)], msgtype[:-len('_Event')]


# -- metadata.yaml ---------------------------------------------------------------------------
def compose_metadata(storage: str, files: list, topics: list,
                     custom_data: dict | None = None, compression=None,
                     distro: str | None = None) -> dict:
    """Return the `rosbag2_bagfile_information` dict for these files and topics.

    Keys are in the order rosbag2 Jazzy writes them; `compression` a
    compression.Compression (None: not compressed); `distro` the ROS distro (None: this
    one's).
    """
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
        **(compression.metadata_fields() if compression is not None
           else {'compression_format': '', 'compression_mode': ''}),
        'relative_file_paths': [f.stored_as or f.path for f in files],
        'files': [
            {'path': f.path,
             'starting_time': {'nanoseconds_since_epoch': f.start_ns},
             'duration': {'nanoseconds': max(0, f.end_ns - f.start_ns)},
             'message_count': f.message_count}
            for f in files],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': ros_distro() if distro is None else distro,
    }


def metadata_text(info: dict) -> str:
    """metadata.yaml's text: the map under its `rosbag2_bagfile_information` key."""
    return dump_yaml({'rosbag2_bagfile_information': info})


def embedded_metadata_text(info: dict) -> str:
    """Return the metadata as a storage file embeds it.

    That is the mcap `rosbag2` metadata record's `serialized_metadata` and the sqlite3
    `metadata` table: the bare map, as rosbag2's `YAML::convert<BagMetadata>::encode`
    writes it and `decode` reads it (`version` first, no `rosbag2_bagfile_information`
    key).
    """
    return dump_yaml(info)


# -- files inside the bag ---------------------------------------------------------------------
def write_inside(target: Path, fill) -> None:
    """Create `target` (in the bag directory) as a new file written by `fill(stream)`.

    The file is a temporary one created exclusively beside it (O_EXCL, a name nobody can
    foresee), then renamed over `target` (a symbolic link there is replaced, never
    followed). The temporary file is removed if anything fails.
    """
    target = Path(target)
    fd, tmp = tempfile.mkstemp(prefix=f'.{target.name}.', suffix='.tmp', dir=target.parent)
    try:
        os.fchmod(fd, 0o644)            # as an ordinary new file (mkstemp makes it 0600)
        with os.fdopen(fd, 'wb') as stream:
            fill(stream)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def create_exclusive(folder: Path, names) -> tuple:
    """Create the first name in `names` that does not exist in `folder`; return (path, stream).

    The file is created exclusively (O_CREAT|O_EXCL: a symbolic link of that name, even a
    dangling one, counts as existing and is never followed) and opened binary.
    """
    for name in names:
        path = Path(folder) / name
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW, 0o644)
        except FileExistsError:
            continue
        return path, os.fdopen(fd, 'wb')
    raise BagError(f'{folder}: no free name for a copy')


_NOFOLLOW = getattr(os, 'O_NOFOLLOW', 0)


def open_inside(path: Path, what='file'):
    """Open a file of the bag for reading, refusing a symbolic link (RefusedBag)."""
    path = Path(path)
    if path.is_symlink():
        raise RefusedBag(f'{path}: a symbolic link; not followed (a {what} must be in the bag '
                         'itself)')
    try:
        return open(os.open(path, os.O_RDONLY | _NOFOLLOW), 'rb')
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise RefusedBag(f'{path}: a symbolic link; not followed') from None
        raise


def inside(bag_dir: Path, relative, what='storage file') -> Path:
    """Return the path a name from metadata.yaml gives inside the bag.

    RefusedBag if it leaves the bag (absolute, `..`, empty) or passes a symbolic link.
    """
    text = str(relative)
    pure = PurePath(text)
    if not text or pure.is_absolute() or '..' in pure.parts or '\0' in text:
        raise RefusedBag(f"{Path(bag_dir) / 'metadata.yaml'}: {what} path {text!r} leaves the "
                         'bag directory; refused')
    path = Path(bag_dir)
    for part in pure.parts:
        path = path / part
        if path.is_symlink():
            raise RefusedBag(f'{path}: a symbolic link; not followed (a {what} must be in the '
                             'bag itself)')
    return path


def write_metadata(bag_dir: Path, info: dict) -> Path:
    """Write `metadata.yaml` atomically (exclusive temporary file, then rename)."""
    path = Path(bag_dir) / 'metadata.yaml'
    try:
        write_inside(path, lambda out: out.write(metadata_text(info).encode('utf8')))
    except OSError as exc:
        raise BagError(f'cannot write {path}: {exc.strerror or exc}') from exc
    return path


# -- YAML with bounded work ---------------------------------------------------------------------
class _BoundedLoader(yaml.SafeLoader):
    """Load YAML as PyYAML's safe loader does, without aliases and with nesting capped.

    Aliases are refused (an alias bomb costs exponential work), as are tags beyond
    YAML's own.
    """

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            raise RefusedBag(f'YAML alias at line {mark.line + 1}: aliases are not accepted '
                             '(rosbag2 writes none)')
        self._depth = getattr(self, '_depth', 0) + 1
        try:
            if self._depth > YAML_MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise RefusedBag(f'YAML nested deeper than {YAML_MAX_DEPTH} at line '
                                 f'{mark.line + 1}')
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _refuse_tag(loader, node):
    raise RefusedBag(f'YAML tag {node.tag!r} at line {node.start_mark.line + 1} is not '
                     'accepted (plain YAML only)')


_BoundedLoader.add_constructor(None, _refuse_tag)


def load_yaml(text: str, where):
    """Parse YAML text with bounded work.

    RefusedBag (aliases, tags, depth) or BagError (not YAML) in one line naming `where`.
    """
    try:
        return yaml.load(text, Loader=_BoundedLoader)  # noqa: S506 - a SafeLoader subclass
    except RefusedBag as exc:
        raise RefusedBag(f'{where}: {exc}') from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        at = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        raise BagError(f'{where}: not YAML ({getattr(exc, "problem", None) or exc}{at})') \
            from None


def read_metadata(bag_dir: Path) -> dict:
    """Return the `rosbag2_bagfile_information` dict of a bag.

    BagError if missing or broken, RefusedBag if metadata.yaml is a symbolic link, too
    large or a YAML bomb.
    """
    path = Path(bag_dir) / 'metadata.yaml'
    if not Path(bag_dir).is_dir():
        raise BagError(f'{bag_dir} is not a bag: no such directory')
    try:
        with open_inside(path, 'metadata.yaml') as stream:
            data = stream.read(METADATA_MAX_BYTES + 1)
    except FileNotFoundError:
        raise BagError(f'{bag_dir} is not a bag: no metadata.yaml '
                       '(an unfinished recording? try `repair`)') from None
    except OSError as exc:
        raise BagError(f'cannot read {path}: {exc.strerror or exc}') from exc
    if len(data) > METADATA_MAX_BYTES:
        raise RefusedBag(f'{path}: larger than {METADATA_MAX_BYTES // 2**20} MiB; refused')
    try:
        text = data.decode('utf8')
    except UnicodeDecodeError as exc:
        raise BagError(f'cannot read {path}: not UTF-8 text ({exc.reason})') from None
    info = load_yaml(text, path)
    if not isinstance(info, dict) or not isinstance(info.get('rosbag2_bagfile_information'),
                                                    dict):
        raise BagError(f'{path}: not rosbag2 metadata (no rosbag2_bagfile_information map)')
    return info['rosbag2_bagfile_information']


def parse_metadata(meta: dict, where='metadata.yaml') -> BagMetadata:
    """Normalise a `rosbag2_bagfile_information` dict of version 4 to 9."""
    try:
        topics, counts = [], {}
        for entry in meta.get('topics_with_message_count') or []:
            tm = entry['topic_metadata']
            topics.append(TopicInfo(
                str(tm['name']), str(tm['type']),
                tuple(parse_offered_qos(tm.get('offered_qos_profiles'))), '',
                tm.get('type_description_hash') or '', tm.get('serialization_format') or 'cdr'))
            counts[str(tm['name'])] = counts.get(str(tm['name']), 0) + int(entry['message_count'])
        files = tuple(
            FileInfo(str(f['path']), int(f['starting_time']['nanoseconds_since_epoch']),
                     int(f['starting_time']['nanoseconds_since_epoch'])
                     + int(f['duration']['nanoseconds']), int(f['message_count']))
            for f in meta.get('files') or [])
        return BagMetadata(
            int(meta.get('version', 0)), str(meta.get('storage_identifier') or ''),
            tuple(str(p) for p in meta.get('relative_file_paths') or []),
            int(meta['starting_time']['nanoseconds_since_epoch']),
            int(meta['duration']['nanoseconds']), int(meta['message_count']),
            tuple(topics), counts, files, str(meta.get('ros_distro') or ''),
            str(meta.get('compression_format') or ''), str(meta.get('compression_mode') or ''),
            meta.get('custom_data') or None)
    except (KeyError, TypeError, ValueError) as exc:
        raise BagError(f'{where}: not rosbag2 metadata ({type(exc).__name__}: {exc})') from exc


def resolve_file(bag_dir: Path, relative: str) -> Path:
    """Return the path of a storage file named by metadata.

    The name is relative to the bag, or (older rosbag2, which wrote `<bag>/<file>`) the
    file's name alone; RefusedBag for a path that leaves the bag or a symbolic link
    (`inside`).
    """
    path = inside(bag_dir, relative)
    return path if path.exists() else inside(bag_dir, PurePath(str(relative)).name)
