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

"""Bag round trips (pure, no ROS graph): write with SplitBagWriter, read back three ways.

Every storage is written into tmp_path, split by duration, then read back with
this package's reader, rosbags' AnyReader and (mcap) the independent `mcap` +
`mcap-ros2-support` readers; counts, values and timestamps must match what
was written, metadata.yaml must agree with the files, and the files must
carry what Jazzy's storage plugins write. A write that fails (file size
limit, full disk) must leave a bag whose metadata.yaml matches its files.
"""

import json
import os
import sqlite3
import subprocess
import sys

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from actuator_bags.bag_format import BagError, TopicInfo, qos_from_values, read_metadata
from actuator_bags.bag_reader import Bag, bag_summary, format_summary, raw_messages
from actuator_bags.bag_writer import SplitBagWriter

STORE = get_typestore(Stores.ROS2_JAZZY)
FLOAT64 = 'std_msgs/msg/Float64'
IMAGE = 'sensor_msgs/msg/Image'
T0_NS = 1_700_000_000_000_000_000
RELIABLE = qos_from_values(1, 10, 1, 2)       # keep last 10, reliable, volatile
BEST_EFFORT = qos_from_values(1, 5, 2, 2)


def float_msg(value):
    return STORE.serialize_cdr(STORE.types[FLOAT64](data=float(value)), FLOAT64)


def image_msg(i):
    Header = STORE.types['std_msgs/msg/Header']
    Time = STORE.types['builtin_interfaces/msg/Time']
    data = np.full(8 * 6 * 3, i % 256, dtype=np.uint8)
    msg = STORE.types[IMAGE](header=Header(stamp=Time(sec=i, nanosec=7), frame_id='cam'),
                             height=6, width=8, encoding='rgb8', is_bigendian=0, step=24,
                             data=data)
    return STORE.serialize_cdr(msg, IMAGE)


def write_bag(path, storage, n=45, period_ns=100_000_000, max_duration_s=1.0):
    """Write n Float64 messages on /angle, an image every 3rd step; returns what was written."""
    writer = SplitBagWriter(path, storage, max_duration_s=max_duration_s)
    writer.open()
    writer.add_topic(TopicInfo('/angle', FLOAT64, (RELIABLE,)))
    writer.add_topic(TopicInfo('/camera/image_raw', IMAGE, (BEST_EFFORT,)))
    written = []
    for i in range(n):
        stamp = T0_NS + i * period_ns
        writer.write('/angle', stamp, float_msg(0.1 * i))
        written.append(('/angle', stamp, 0.1 * i))
        if i % 3 == 0:
            writer.write('/camera/image_raw', stamp + 1, image_msg(i))
            written.append(('/camera/image_raw', stamp + 1, i))
    writer.close()
    return written


def expected_split_counts(written, max_duration_ns):
    """Count messages per file by the rule: a new file when a stamp is >= max after the first."""
    counts, start = [], None
    for _topic, stamp, _value in written:
        if start is None or stamp - start >= max_duration_ns:
            counts.append(0)
            start = stamp
        counts[-1] += 1
    return counts


def decoded(msgtype, data):
    msg = STORE.deserialize_cdr(data, msgtype)
    return msg.data if msgtype == FLOAT64 else int(msg.header.stamp.sec)


def read_ours(path):
    with Bag(path) as bag:
        return [(m.topic, m.timestamp_ns, decoded(m.msgtype, m.data)) for m in bag.messages()]


def read_rosbags(path):
    with AnyReader([path]) as reader:
        return [(c.topic, stamp, decoded(c.msgtype, data)) for c, stamp, data in
                reader.messages()]


def read_mcap_library(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out = []
    for file in read_metadata(path)['relative_file_paths']:
        with open(path / file, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()], validate_crcs=True)
            for _schema, channel, message, msg in reader.iter_decoded_messages(
                    log_time_order=True):
                value = msg.data if channel.topic == '/angle' else int(msg.header.stamp.sec)
                out.append((channel.topic, message.log_time, value))
    return out


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_round_trip_split_bag_reads_back_with_three_readers(tmp_path, storage):
    bag = tmp_path / 'bag'
    written = write_bag(bag, storage)
    assert read_ours(bag) == written
    assert read_rosbags(bag) == written
    if storage == 'mcap':
        assert read_mcap_library(bag) == written
    meta = read_metadata(bag)
    ext = '.mcap' if storage == 'mcap' else '.db3'
    assert meta['version'] == 9 and meta['storage_identifier'] == storage
    assert meta['ros_distro'] == (os.environ.get('ROS_DISTRO') or 'jazzy')
    assert meta['relative_file_paths'] == [f'bag_{i}{ext}' for i in range(5)]  # 4.4 s / 1 s
    assert [f['message_count'] for f in meta['files']] == expected_split_counts(written, 1e9)
    assert sum(f['message_count'] for f in meta['files']) == meta['message_count'] == 60
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    assert counts == {'/angle': 45, '/camera/image_raw': 15}
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
           for t in meta['topics_with_message_count']}
    assert qos['/angle'][0]['reliability'] == 'reliable'
    assert qos['/camera/image_raw'][0]['reliability'] == 'best_effort'
    hashes = [t['topic_metadata']['type_description_hash']
              for t in meta['topics_with_message_count']]
    assert hashes[0] == STORE.hash_rihs01(FLOAT64) and hashes[0].startswith('RIHS01_')
    assert meta['starting_time']['nanoseconds_since_epoch'] == T0_NS
    assert meta['duration']['nanoseconds'] == 44 * 100_000_000   # last: /angle at i=44
    assert not [p for p in bag.iterdir() if p.is_dir()], 'no split directory left behind'


def test_metadata_keys_are_in_rosbag2s_order(tmp_path):
    write_bag(tmp_path / 'bag', 'mcap', n=3)
    text = (tmp_path / 'bag' / 'metadata.yaml').read_text()
    keys = [line.split(':')[0].strip() for line in text.splitlines()
            if line.startswith('  ') and line[2] not in ' -']
    assert keys == ['version', 'storage_identifier', 'duration', 'starting_time',
                    'message_count', 'topics_with_message_count', 'compression_format',
                    'compression_mode', 'relative_file_paths', 'files', 'custom_data',
                    'ros_distro']
    profile = yaml.safe_load(text)['rosbag2_bagfile_information'][
        'topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles'][0]
    assert list(profile) == ['history', 'depth', 'reliability', 'durability', 'deadline',
                             'lifespan', 'liveliness', 'liveliness_lease_duration',
                             'avoid_ros_namespace_conventions']


def test_mcap_file_carries_what_jazzy_writes(tmp_path):
    from mcap.reader import make_reader
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader
    write_bag(tmp_path / 'bag', 'mcap', n=3)
    with open(tmp_path / 'bag' / 'bag_0.mcap', 'rb') as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        angle = channels['/angle']
        assert angle.message_encoding == 'cdr'
        assert angle.metadata['topic_type_hash'] == STORE.hash_rihs01(FLOAT64)
        qos = yaml.safe_load(angle.metadata['offered_qos_profiles'])
        assert qos[0]['reliability'] == 'reliable' and qos[0]['history'] == 'keep_last'
        schema = summary.schemas[angle.schema_id]
        assert (schema.name, schema.encoding) == (FLOAT64, 'ros2msg')
        assert schema.data.decode() == STORE.generate_msgdef(FLOAT64, ros_version=2)[0]
        record = next(m for m in reader.iter_metadata() if m.name == 'rosbag2')
        inner = yaml.safe_load(record.metadata['serialized_metadata'])
        assert inner['version'] == 9 and inner['relative_file_paths'] == ['bag_0.mcap']
    with open(tmp_path / 'bag' / 'bag_0.mcap', 'rb') as stream:   # damage is detectable
        chunks = [r for r in StreamReader(stream, emit_chunks=True).records
                  if isinstance(r, Chunk)]
    assert chunks and all(c.uncompressed_crc != 0 for c in chunks)


def test_sqlite3_file_has_rosbag2s_schema(tmp_path):
    write_bag(tmp_path / 'bag', 'sqlite3', n=3)
    conn = sqlite3.connect(tmp_path / 'bag' / 'bag_0.db3')
    try:
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        assert tables == {'schema', 'metadata', 'topics', 'message_definitions', 'messages'}
        assert conn.execute('SELECT schema_version, ros_distro FROM schema').fetchone() == (
            4, os.environ.get('ROS_DISTRO') or 'jazzy')
        name, qos, rihs = conn.execute("SELECT name, offered_qos_profiles, "
                                       "type_description_hash FROM topics WHERE id = 1").fetchone()
        assert name == '/angle' and rihs == STORE.hash_rihs01(FLOAT64)
        assert yaml.safe_load(qos)[0]['reliability'] == 'reliable'
        assert conn.execute('SELECT count(*) FROM metadata').fetchone() == (1,)
    finally:
        conn.close()


def test_raw_messages_and_summary(tmp_path):
    bag = tmp_path / 'bag'
    written = write_bag(bag, 'mcap', n=10)
    raw = list(raw_messages(bag, topics={'/angle'}))
    assert [m.timestamp_ns for m in raw] == [s for t, s, _ in written if t == '/angle']
    assert raw[3].data == bytes(float_msg(0.1 * 3))
    summary = bag_summary(bag)
    assert summary.message_count == 14 and summary.size_bytes > 0 and not summary.problems
    assert {t.name: t.count for t in summary.topics} == {'/angle': 10, '/camera/image_raw': 4}
    text = format_summary(summary)
    assert 'Topic: /angle | Type: std_msgs/msg/Float64 | Count: 10' in text
    assert 'Storage id:        mcap' in text and 'ROS Distro:        ' in text


def test_info_reports_counts_the_files_disagree_with(tmp_path, capsys):
    from actuator_bags.info import main as info_main
    bag = tmp_path / 'bag'
    write_bag(bag, 'sqlite3', n=6)
    path = bag / 'metadata.yaml'
    path.write_text(path.read_text().replace('message_count: 6\n', 'message_count: 7\n', 1))
    assert info_main([str(bag)]) == 0
    out = capsys.readouterr().out
    assert 'Warning: /angle: the storage files hold 6 messages, metadata.yaml says 7' in out


def test_service_event_topics_are_listed_as_services(tmp_path):
    writer = SplitBagWriter(tmp_path / 'bag', 'mcap')
    writer.open()
    writer.add_topic(TopicInfo('/a', FLOAT64, (RELIABLE,)))
    writer.add_topic(TopicInfo('/set_mode/_service_event', 'std_srvs/srv/SetBool_Event',
                               (RELIABLE,), 'bool data', 'RIHS01_' + '0' * 64))
    writer.write('/a', T0_NS, float_msg(1.0))
    for k in range(2):
        writer.write('/set_mode/_service_event', T0_NS + k, b'\x00\x01\x00\x00')
    writer.close()
    text = format_summary(bag_summary(tmp_path / 'bag'))
    assert 'Messages:          1\n' in text
    assert 'Topic: /a |' in text and 'Topic: /set_mode' not in text
    assert 'Service:           1\n' in text
    assert ('Service information: Service: /set_mode | Type: std_srvs/srv/SetBool | '
            'Event Count: 2 | Serialization Format: cdr') in text


def test_refuses_to_overwrite_an_existing_bag(tmp_path):
    bag = tmp_path / 'bag'
    write_bag(bag, 'mcap', n=3)
    before = sorted(p.name for p in bag.iterdir())
    with pytest.raises(BagError, match='exists already'):
        SplitBagWriter(bag, 'mcap').open()
    assert sorted(p.name for p in bag.iterdir()) == before


def test_unwritable_path_is_a_clear_error(tmp_path):
    blocker = tmp_path / 'a_file'
    blocker.write_text('not a directory')
    with pytest.raises(BagError, match='cannot create bag directory'):
        SplitBagWriter(blocker / 'bag', 'mcap').open()


# A child process writes a bag whose files may not grow beyond LIMIT bytes (RLIMIT_FSIZE,
# SIGXFSZ ignored so that write() fails with EFBIG): 100 small messages fill bag_0, which
# is split off after 1 s of stamps; then 4 kB messages fill bag_1 past the limit. Flushed
# every 20 messages (what `record` does every second).
LIMIT = 120_000
_CHILD = r'''
import json, resource, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
from rosbags.typesys import Stores, get_typestore
from actuator_bags.bag_format import BagError, TopicInfo
from actuator_bags.bag_writer import SplitBagWriter
store = get_typestore(Stores.ROS2_JAZZY)
writer = SplitBagWriter(sys.argv[1], sys.argv[2], max_duration_s=1.0)
writer.open()
writer.add_topic(TopicInfo('/s', 'std_msgs/msg/String'))
try:
    for i in range(100000):
        text = str(i).ljust(100 if i < 100 else 4000, '.')
        writer.write('/s', {t0} + i * 10_000_000,
                     store.serialize_cdr(store.types['std_msgs/msg/String'](data=text),
                                         'std_msgs/msg/String'))
        if i % 20 == 19:
            writer.flush()
except BagError as exc:
    print(json.dumps({{'error': str(exc), 'written': i + 1, 'count': writer.message_count,
                      'lost': writer.lost}}))
    writer.close()
    sys.exit(3)
'''


def read_strings(bag):
    with Bag(bag) as reader:
        return [int(STORE.deserialize_cdr(m.data, m.msgtype).data.rstrip('.'))
                for m in reader.messages()]


@pytest.mark.process
@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_a_file_size_limit_stops_the_bag_with_one_line_and_consistent_metadata(tmp_path,
                                                                                storage):
    from actuator_bags.bag_repair import repair_bag
    bag = tmp_path / 'bag'
    child = subprocess.run([sys.executable, '-c', _CHILD.format(limit=LIMIT, t0=T0_NS),
                            str(bag), storage], capture_output=True, text=True, timeout=120)
    assert child.returncode == 3, child.stderr
    report = json.loads(child.stdout)
    reason = ('file size limit reached while writing ' if storage == 'mcap' else
              'cannot write ')                  # SQLite says "disk I/O error" for EFBIG
    assert report['error'].startswith(reason + str(bag / 'bag_1' / 'bag_1'))
    assert report['error'].endswith(': recording stopped') and 'Traceback' not in child.stderr
    meta = read_metadata(bag)
    values = read_strings(bag)                 # what the files listed in metadata.yaml hold
    assert len(values) == meta['message_count'] == report['count']
    assert values == list(range(len(values)))
    assert meta['files'][0]['message_count'] == 100
    assert report['count'] + report['lost'] == report['written']
    if storage == 'sqlite3':                   # the failed file's committed rows are kept
        assert len(meta['files']) == 2 and 100 < report['count'] <= report['written']
    else:                                      # the unfinished mcap waits for repair
        assert len(meta['files']) == 1 and report['count'] == 100
        assert (bag / 'bag_1' / 'bag_1.mcap').is_file()
        repaired = repair_bag(bag)
        assert repaired.message_count > 100
        assert read_strings(bag) == list(range(repaired.message_count))


def test_a_full_disk_leaves_metadata_that_matches_the_files(tmp_path):
    """A real ENOSPC: a 256 kB tmpfs (needs root and mount; skipped otherwise)."""
    mnt = tmp_path / 'small'
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=256k', 'tmpfs',
                                            str(mnt)], capture_output=True).returncode != 0:
        pytest.skip('cannot mount a small tmpfs here (needs root): the file size limit '
                    'test covers the same path')
    try:
        writer = SplitBagWriter(mnt / 'bag', 'sqlite3', max_duration_s=1.0)
        writer.open()
        writer.add_topic(TopicInfo('/a', FLOAT64, (RELIABLE,)))
        with pytest.raises(BagError, match='^disk full while writing .*: recording stopped'):
            for i in range(100000):
                writer.write('/a', T0_NS + i * 50_000_000, bytes(float_msg(i)) + bytes(2000))
                if i % 10 == 9:
                    writer.flush()
        writer.close()
        with Bag(mnt / 'bag') as bag:
            count = sum(1 for _ in bag.messages())
        assert count == read_metadata(mnt / 'bag')['message_count'] > 0
    finally:
        if subprocess.run(['umount', str(mnt)], capture_output=True).returncode:
            subprocess.run(['umount', '-l', str(mnt)], check=False)


def test_bad_split_limits_and_unknown_topic(tmp_path):
    with pytest.raises(BagError, match='max_duration_s'):
        SplitBagWriter(tmp_path / 'a', 'mcap', max_duration_s=0)
    with pytest.raises(BagError, match='unknown storage'):
        SplitBagWriter(tmp_path / 'a', 'rosbag1')
    writer = SplitBagWriter(tmp_path / 'b', 'mcap')
    writer.open()
    with pytest.raises(BagError, match='was not added'):
        writer.write('/nope', T0_NS, b'')
    with pytest.raises(BagError, match="'no_such_pkg/msg/Thing' is not installed|no definition"):
        writer.add_topic(TopicInfo('/x', 'no_such_pkg/msg/Thing'))
    writer.close()


def test_size_split(tmp_path):
    bag = tmp_path / 'bag'
    writer = SplitBagWriter(bag, 'mcap', max_size_bytes=2000)
    writer.open()
    writer.add_topic(TopicInfo('/angle', FLOAT64, (RELIABLE,)))
    for i in range(200):
        writer.write('/angle', T0_NS + i, float_msg(i))
    files = writer.close()
    assert len(files) >= 4
    assert sum(f.message_count for f in files) == 200
    assert [m[2] for m in read_rosbags(bag)] == [float(i) for i in range(200)]


def test_a_type_only_installed_as_a_msg_file_is_described(tmp_path):
    """test_msgs is not among rosbags' Jazzy types: its definition comes from installed files.

    The installed .msg files, with the types it uses.
    """
    from actuator_bags.message_types import is_installed
    if not is_installed('test_msgs/msg/Arrays'):
        pytest.skip('test_msgs is not installed here')
    writer = SplitBagWriter(tmp_path / 'bag', 'mcap')
    writer.open()
    writer.add_topic(TopicInfo('/arrays', 'test_msgs/msg/Arrays'))
    writer.close()
    topic = Bag(tmp_path / 'bag').topics['/arrays']
    assert topic.rihs01.startswith('RIHS01_') and 'float64[3] float64_values' in topic.msgdef
    assert 'MSG: test_msgs/BasicTypes' in topic.msgdef
