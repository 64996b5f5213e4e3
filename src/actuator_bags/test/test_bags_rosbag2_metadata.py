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

"""The metadata a storage file embeds, read the way rosbag2 Jazzy reads it.

`MCAPStorage::read_metadata` and `SqliteStorage::read_metadata` (rosbag2
jazzy) load the embedded text with yaml-cpp and hand the root node to
`YAML::convert<rosbag2_storage::BagMetadata>::decode` (rosbag2_storage/yaml.hpp,
qos.cpp). `Rosbag2Decode` below makes the same reads, key by key and type by
type, with yaml-cpp's conversion rules: `as<std::string>` wants a scalar (a
plain `~`/`null`/empty value is a Null node, not a scalar); integers are read
by a stream with the base taken from the text (`0x..` hex, `0..` octal), the
whole text must be consumed, an unsigned type refuses a leading `-`; `bool`
is y/yes/true/on or n/no/false/off in one of three cases; a missing key is a
zombie node whose conversion throws; `std::vector` wants a sequence; a
`std::unordered_map<string, string>` iterates the node (a map of scalars, or
null). Fields are read by version as `decode` does. What the checker accepts
it returns as plain values, so the tests also compare the facts.
"""

import re
import sqlite3

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import StoragePlugin, Writer as RosbagsWriter
from rosbags.typesys import Stores, get_typestore

from actuator_bags.bag_format import TopicInfo, qos_from_values
from actuator_bags.bag_repair import repair_bag
from actuator_bags.bag_writer import SplitBagWriter
from actuator_bags.compression import Compression

STORE = get_typestore(Stores.ROS2_JAZZY)
FLOAT64 = 'std_msgs/msg/Float64'


class BadConversion(Exception):
    """What yaml-cpp throws (YAML::TypedBadConversion / InvalidNode)."""


_NULL_TEXT = {'', '~', 'null', 'Null', 'NULL'}
_BOOLS = (('y', 'n'), ('yes', 'no'), ('true', 'false'), ('on', 'off'))


class YNode:
    """A yaml-cpp Node over a PyYAML node graph; None is a zombie (a key that is missing)."""

    def __init__(self, node, where='root'):
        self.node, self.where = node, where

    @property
    def kind(self):
        n = self.node
        if n is None:
            return 'zombie'
        if isinstance(n, yaml.ScalarNode):
            return 'null' if n.style is None and n.value in _NULL_TEXT else 'scalar'
        return 'seq' if isinstance(n, yaml.SequenceNode) else 'map'

    def fail(self, what):
        raise BadConversion(f'{self.where}: bad conversion to {what} ({self.kind})')

    def __getitem__(self, key):
        if self.kind == 'map':
            for k, v in self.node.value:
                if isinstance(k, yaml.ScalarNode) and k.value == key:
                    return YNode(v, f'{self.where}.{key}')
        return YNode(None, f'{self.where}.{key}')

    def defined(self):
        return self.kind != 'zombie'

    def as_string(self):
        if self.kind != 'scalar':
            self.fail('std::string')
        return self.node.value

    def as_integer(self, bits, unsigned, what):
        if self.kind != 'scalar':
            self.fail(what)
        text = self.node.value
        if unsigned and text.startswith('-'):
            self.fail(what)
        match = re.match(r'[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)', text)
        if not match or text[match.end():].strip(' \t\n\r\f\v') != '':
            self.fail(what)
        digits = match.group(1)
        value = int(digits, 16 if digits[:2].lower() == '0x' else 8 if digits[0] == '0'
                    else 10)
        value = -value if text.startswith('-') else value
        low, high = (0, 2 ** bits - 1) if unsigned else (-2 ** (bits - 1), 2 ** (bits - 1) - 1)
        if not low <= value <= high:
            self.fail(what)
        return value

    def as_int(self):
        return self.as_integer(32, False, 'int')

    def as_uint64(self):
        return self.as_integer(64, True, 'uint64_t')

    def as_bool(self):
        if self.kind != 'scalar':
            self.fail('bool')
        text = self.node.value
        if not (text == text.lower() or text == text.upper()
                or text == text[:1].upper() + text[1:].lower()):
            self.fail('bool')
        for true, false in _BOOLS:
            if text.lower() in (true, false):
                return text.lower() == true
        self.fail('bool')

    def sequence(self):
        if self.kind != 'seq':
            self.fail('std::vector')
        return [YNode(v, f'{self.where}[{i}]') for i, v in enumerate(self.node.value)]

    def string_map(self):
        """convert<std::unordered_map<std::string, std::string>>::decode: iterate the node."""
        if self.kind == 'zombie':
            self.fail('std::unordered_map')
        if self.kind == 'seq':            # a sequence element has no `first`
            self.fail('std::unordered_map')
        if self.kind != 'map':
            return {}
        return {YNode(k, self.where).as_string(): YNode(v, self.where).as_string()
                for k, v in self.node.value}


def load(text):
    """YAML::Load: the root node (an empty document is a Null node)."""
    root = yaml.compose(text, Loader=yaml.SafeLoader)
    return YNode(root if root is not None else yaml.ScalarNode('tag:yaml.org,2002:null', ''))


def decode_rmw_time(node):
    return node['sec'].as_uint64(), node['nsec'].as_uint64()


def decode_qos(node):
    """convert<rclcpp::QoS>::decode: the history as int (version 8 form) or string (9)."""
    history = node['history']
    if history.kind == 'zombie':
        raise BadConversion(f'{history.where}: invalid node')
    try:
        value = history.as_int()
        v8 = 0 <= value <= 3
    except BadConversion:
        v8 = False
    if v8:
        keep_last = value == 1
        policies = [node[k].as_int() for k in ('reliability', 'durability', 'liveliness')]
    else:
        keep_last = history.as_string() == 'keep_last'
        policies = [node[k].as_string() for k in ('reliability', 'durability', 'liveliness')]
    return {'history': value if v8 else history.as_string(),
            'depth': node['depth'].as_int() if keep_last else None,
            'reliability': policies[0], 'durability': policies[1], 'liveliness': policies[2],
            'deadline': decode_rmw_time(node['deadline']),
            'lifespan': decode_rmw_time(node['lifespan']),
            'lease': decode_rmw_time(node['liveliness_lease_duration']),
            'avoid_ros_namespace_conventions':
                node['avoid_ros_namespace_conventions'].as_bool()}


def decode_qos_vector(node):
    if not node.defined():
        node.fail('std::vector<rclcpp::QoS>')
    return [decode_qos(q) for q in node.sequence()]


def qos_string(text):
    """rosbag2_storage::to_rclcpp_qos_vector: '' is no profile, else a YAML list."""
    return [] if text == '' else decode_qos_vector(load(text))


def decode_topic(node, version):
    if not node.defined():
        node.fail('TopicMetadata')
    topic = {'name': node['name'].as_string(), 'type': node['type'].as_string(),
             'serialization_format': node['serialization_format'].as_string()}
    if version >= 9:
        topic['qos'] = decode_qos_vector(node['offered_qos_profiles'])
    elif version >= 4:
        topic['qos'] = qos_string(node['offered_qos_profiles'].as_string())
    topic['type_description_hash'] = (node['type_description_hash'].as_string()
                                      if version >= 7 else '')
    return topic


def decode_bag_metadata(root):
    """convert<BagMetadata>::decode, field by field in its order."""
    meta = {'version': root['version'].as_int()}
    version = meta['version']
    meta['storage_identifier'] = root['storage_identifier'].as_string()
    meta['duration'] = root['duration']['nanoseconds'].as_uint64()
    meta['starting_time'] = root['starting_time']['nanoseconds_since_epoch'].as_uint64()
    meta['message_count'] = root['message_count'].as_uint64()
    topics = root['topics_with_message_count']
    if not topics.defined():
        topics.fail('std::vector<TopicInformation>')
    meta['topics'] = [(decode_topic(t['topic_metadata'], version),
                       t['message_count'].as_uint64()) for t in topics.sequence()]
    meta['relative_file_paths'] = [p.as_string() for p in
                                   root['relative_file_paths'].sequence()]
    if version >= 3:
        meta['compression_format'] = root['compression_format'].as_string()
        meta['compression_mode'] = root['compression_mode'].as_string()
    if version >= 5:
        meta['files'] = [{'path': f['path'].as_string(),
                          'starting_time': f['starting_time']['nanoseconds_since_epoch']
                          .as_uint64(),
                          'duration': f['duration']['nanoseconds'].as_uint64(),
                          'message_count': f['message_count'].as_uint64()}
                         for f in root['files'].sequence()]
    if version >= 6:
        meta['custom_data'] = root['custom_data'].string_map()
    if version >= 8:
        meta['ros_distro'] = root['ros_distro'].as_string()
    return meta


def rosbag2_decode(text):
    return decode_bag_metadata(load(text))


# -- what a storage file embeds ------------------------------------------------------------
def embedded_texts(path):
    """(embedded metadata texts, QoS strings of the topics) as rosbag2's plugins read them."""
    path = str(path)
    if path.endswith('.mcap'):
        with open(path, 'rb') as stream:
            reader = make_reader(stream)
            texts = [m.metadata['serialized_metadata'] for m in reader.iter_metadata()
                     if m.name == 'rosbag2' and m.metadata.get('serialized_metadata')]
            qos = [c.metadata.get('offered_qos_profiles', '')
                   for c in reader.get_summary().channels.values()]
        return texts, qos
    conn = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
    try:
        rows = conn.execute('SELECT metadata_version, metadata FROM metadata '
                            'ORDER BY id').fetchall()
        qos = [r[0] for r in conn.execute('SELECT offered_qos_profiles FROM topics')]
    finally:
        conn.close()
    for version, text in rows:
        assert version == yaml.safe_load(text)['version']
    return [r[1] for r in rows], qos


def _record(bag, storage, compression=None, split=False):
    writer = SplitBagWriter(bag, storage, max_size_bytes=600 if split else None,
                            custom_data={'operator': 'me', 'number': '7', 'empty': ''},
                            compression=compression or Compression())
    writer.open()
    qos = (qos_from_values(1, 10, 1, 2), qos_from_values(2, 0, 2, 1, deadline_ns=5))
    writer.add_topic(TopicInfo('/a', FLOAT64, qos))
    writer.add_topic(TopicInfo('/b', FLOAT64))
    msg = STORE.serialize_cdr(STORE.types[FLOAT64](data=1.5), FLOAT64)
    for i in range(40):
        writer.write('/a' if i % 3 else '/b', 1_700_000_000_000_000_000 + i * 1000, msg)
        if i % 2:
            writer.flush()          # mcap: a chunk per two messages (a cut loses one chunk)
    writer.close()
    return bag


CASES = [('mcap', None, False), ('sqlite3', None, False), ('mcap', None, True),
         ('sqlite3', None, True), ('mcap', Compression('file', 'zstd'), True),
         ('sqlite3', Compression('message', 'zstd'), True)]


def _storage_files(bag, scratch):
    """Return the storage files of a bag, those compressed whole decompressed into scratch."""
    from actuator_bags.compression import decompress_file, split_compressed_name
    files = []
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    for name in meta['relative_file_paths']:
        plain, fmt = split_compressed_name(name)
        if fmt:
            scratch.mkdir(exist_ok=True)
            decompress_file(bag / name, scratch / plain)
            files.append(scratch / plain)
        else:
            files.append(bag / name)
    return files, meta


@pytest.mark.parametrize('storage,compression,split', CASES,
                         ids=[f'{s}-{c.mode if c else "none"}-{"split" if p else "one"}'
                              for s, c, p in CASES])
def test_recorded_bag_embeds_metadata_rosbag2_decodes(tmp_path, storage, compression, split):
    bag = _record(tmp_path / 'bag', storage, compression, split)
    files, meta = _storage_files(bag, tmp_path / 'unpacked')
    assert len(files) > (1 if split else 0)
    for path in files:
        texts, qos = embedded_texts(path)
        assert texts, f'{path.name}: no embedded metadata'
        for text in texts:
            got = rosbag2_decode(text)
            assert got['version'] == 9 and got['storage_identifier'] == storage
            assert got['custom_data'] == {'operator': 'me', 'number': '7', 'empty': ''}
            assert got['ros_distro'] == meta['ros_distro']
            assert path.name in [f['path'] for f in got['files']]
            assert got['compression_mode'] == meta['compression_mode']
            a = next(t for t, _n in got['topics'] if t['name'] == '/a')
            assert [q['history'] for q in a['qos']] == ['keep_last', 'keep_all']
            assert a['qos'][0]['depth'] == 10 and a['qos'][1]['deadline'] == (0, 5)
            assert a['type_description_hash'] == STORE.hash_rihs01(FLOAT64)
        for text in qos:                       # each topic's QoS string, read by version 9
            assert isinstance(qos_string(text), list)
    # metadata.yaml itself: MetadataIo::read_metadata decodes the map under its key
    rosbag2_decode(yaml.safe_dump(meta))


@pytest.mark.parametrize('storage,packed', [('mcap', False), ('sqlite3', False),
                                            ('mcap', True)],
                         ids=['mcap', 'sqlite3', 'mcap-file-compressed'])
def test_repaired_bag_embeds_metadata_rosbag2_decodes(tmp_path, storage, packed):
    """A file `repair` rewrites embeds the bare map too.

    Such as a cut-off last split, compressed again in file mode.
    """
    from actuator_bags.compression import compress_file, decompress_file
    bag = _record(tmp_path / 'bag', storage, Compression('file', 'zstd') if packed else None,
                  split=True)
    ext = '.mcap' if storage == 'mcap' else '.db3'
    last = sorted(bag.glob(f'*{ext}.zstd' if packed else f'*{ext}'))[-1]
    if packed:                             # the storage file inside, damaged, compressed
        plain = tmp_path / last.name[:-5]
        decompress_file(last, plain)
    else:
        plain = last
    data = plain.read_bytes()
    if storage == 'mcap':
        plain.write_bytes(data[:len(data) * 2 // 3])            # no footer
    else:                                  # a journal left beside it: not closed
        last.with_name(last.name + '-journal').write_bytes(b'\0' * 512)
    if packed:
        last.unlink()
        compress_file(plain, last)
    report = repair_bag(bag)
    assert [r.status for r in report.files].count('recovered') == 1, report.summary()
    if packed:
        last_plain = tmp_path / 'unpacked' / plain.name
        last_plain.parent.mkdir()
        decompress_file(last, last_plain)
        last = last_plain
    texts, _qos = embedded_texts(last)
    assert texts
    for text in texts:
        got = rosbag2_decode(text)
        assert got['version'] == 9 and last.name in [f['path'] for f in got['files']]


def test_the_checker_refuses_the_old_embedded_form(tmp_path):
    """The whole metadata.yaml document embedded (the earlier form) is read too.

    yaml-cpp reads `node["version"]` of the root, which has only
    `rosbag2_bagfile_information`.
    """
    bag = _record(tmp_path / 'bag', 'mcap')
    text = embedded_texts(next(bag.glob('*.mcap')))[0][0]
    old = yaml.safe_dump({'rosbag2_bagfile_information': yaml.safe_load(text)},
                         sort_keys=False)
    with pytest.raises(BadConversion, match='root.version'):
        rosbag2_decode(old)


@pytest.mark.parametrize('change,where', [
    (lambda m: m.update(custom_data={'k': None}), 'custom_data'),
    (lambda m: m.update(compression_mode=None), 'compression_mode'),
    (lambda m: m.update(relative_file_paths=None), 'relative_file_paths'),
    (lambda m: m.pop('ros_distro'), 'ros_distro'),
    (lambda m: m['duration'].update(nanoseconds=-1), 'nanoseconds'),
    (lambda m: m.update(message_count=1.5), 'message_count'),
    (lambda m: m['topics_with_message_count'][0]['topic_metadata'].pop(
        'type_description_hash'), 'type_description_hash'),
    (lambda m: m['topics_with_message_count'][0]['topic_metadata'][
        'offered_qos_profiles'][0].update(avoid_ros_namespace_conventions='maybe'),
     'avoid_ros_namespace_conventions'),
    (lambda m: m['topics_with_message_count'][0]['topic_metadata'].update(
        offered_qos_profiles='- history: 1'), 'offered_qos_profiles'),
    (lambda m: m['files'][0].pop('starting_time'), 'starting_time'),
])
def test_the_checker_refuses_what_yaml_cpp_refuses(tmp_path, change, where):
    bag = _record(tmp_path / 'bag', 'sqlite3')
    meta = yaml.safe_load(embedded_texts(next(bag.glob('*.db3')))[0][0])
    rosbag2_decode(yaml.safe_dump(meta))
    change(meta)
    with pytest.raises(BadConversion, match=where):
        rosbag2_decode(yaml.safe_dump(meta))


def test_the_checker_reads_integers_as_yaml_cpp():
    assert load('0x10').as_uint64() == 16 and load('010').as_uint64() == 8
    for text in ('-1', '09', '1.0', '1 2', 'true', '18446744073709551616'):
        with pytest.raises(BadConversion):
            load(text).as_uint64()
    assert load('Yes').as_bool() and not load('OFF').as_bool()
    with pytest.raises(BadConversion):
        load('yEs').as_bool()


def test_the_checker_accepts_what_rosbag2_and_rosbags_write(shared_bags, tmp_path):
    """rosbag2's own metadata.yaml and rosbags' embedded text decode the same way.

    rosbag2's versions 4, 5, 7: MetadataIo::read_metadata decodes the map under its key
    with the same decode; rosbags' writer is an independent implementation. The rosbag2
    bags in the test data embed none (written before rosbag2 embedded metadata: no
    `rosbag2` mcap record, no sqlite3 metadata table).
    """
    seen = set()
    for path in sorted(shared_bags.rglob('metadata.yaml')):
        info = yaml.safe_load(path.read_text())['rosbag2_bagfile_information']
        got = rosbag2_decode(yaml.safe_dump(info))
        seen.add(got['version'])
        assert got['message_count'] == info['message_count']
        for storage_file in path.parent.iterdir():
            if storage_file.suffix in ('.mcap', '.db3'):
                if storage_file.suffix == '.db3':
                    tables = {r[0] for r in sqlite3.connect(storage_file).execute(
                        "SELECT name FROM sqlite_master WHERE type='table'")}
                    if 'metadata' not in tables:
                        continue
                for text in embedded_texts(storage_file)[0]:
                    rosbag2_decode(text)
    assert seen == {4, 5, 7}
    for storage in (StoragePlugin.MCAP, StoragePlugin.SQLITE3):
        bag = tmp_path / f'rosbags_{storage.name}'
        with RosbagsWriter(bag, version=9, storage_plugin=storage) as writer:
            conn = writer.add_connection('/a', FLOAT64, typestore=STORE)
            writer.write(conn, 5, STORE.serialize_cdr(STORE.types[FLOAT64](data=1.0),
                                                      FLOAT64))
        (texts, _qos), = [embedded_texts(p) for p in bag.iterdir()
                          if p.suffix in ('.mcap', '.db3')]
        assert rosbag2_decode(texts[-1])['version'] == 9



def test_the_committed_reference_bag_embeds_metadata_rosbag2_decodes():
    """bags/reference_paper (recorded by the experiment runner) opens in rosbag2 Jazzy."""
    import pathlib
    bag = pathlib.Path(__file__).resolve().parents[3] / 'bags' / 'reference_paper'
    if not bag.is_dir():
        pytest.skip('no workspace bags/ here (an installed package test)')
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    for name in meta['relative_file_paths']:
        texts, _qos = embedded_texts(bag / name)
        assert texts, f'{name}: no embedded metadata'
        for text in texts:
            got = rosbag2_decode(text)
            assert got['version'] == meta['version'] and name in [f['path'] for f in got['files']]
            assert {t['name'] for t, _n in got['topics']} == {
                t['topic_metadata']['name'] for t in meta['topics_with_message_count']}
