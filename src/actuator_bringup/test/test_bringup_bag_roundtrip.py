"""Bag round trips (pure, no ROS graph): write with SplitBagWriter, read back three ways.

Every storage is written into tmp_path, split by duration, then read back with
rosbags' AnyReader and (for mcap) with the independent `mcap` +
`mcap-ros2-support` readers; counts, values and timestamps must match what
was written, and metadata.yaml must agree with the files.
"""

import errno

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from actuator_bringup.bag_format import BagError, TopicInfo, qos_from_values, read_metadata
from actuator_bringup.bag_reader import bag_summary, format_summary, raw_messages
from actuator_bringup.bag_writer import SplitBagWriter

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
    """n Float64 messages on /angle and one image every 3rd step; returns what was written."""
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
    """Counts per file of the rule: a new file when a stamp is >= max after the file's first."""
    counts, start = [], None
    for _topic, stamp, _value in written:
        if start is None or stamp - start >= max_duration_ns:
            counts.append(0)
            start = stamp
        counts[-1] += 1
    return counts


def read_rosbags(path):
    out = []
    with AnyReader([path]) as reader:
        for conn, stamp, data in reader.messages():
            msg = reader.deserialize(data, conn.msgtype)
            value = msg.data if conn.msgtype == FLOAT64 else int(msg.header.stamp.sec)
            out.append((conn.topic, stamp, value))
    return out


def read_mcap_library(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out = []
    for file in read_metadata(path)['relative_file_paths']:
        with open(path / file, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for _schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=True):
                value = msg.data if channel.topic == '/angle' else int(msg.header.stamp.sec)
                out.append((channel.topic, message.log_time, value))
    return out


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_round_trip_split_bag_reads_back_with_rosbags(tmp_path, storage):
    bag = tmp_path / 'bag'
    written = write_bag(bag, storage)
    read = read_rosbags(bag)
    assert len(read) == len(written) == 60
    assert [(t, s) for t, s, _ in read] == [(t, s) for t, s, _ in written]
    np.testing.assert_allclose([v for _, _, v in read], [v for _, _, v in written], rtol=0,
                               atol=0)
    meta = read_metadata(bag)
    ext = '.mcap' if storage == 'mcap' else '.db3'
    assert meta['version'] == 9 and meta['storage_identifier'] == storage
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
    assert meta['duration']['nanoseconds'] == 44 * 100_000_000 - 0  # last: /angle at i=44
    assert not [p for p in bag.iterdir() if p.is_dir()], 'no split directory left behind'


def test_round_trip_mcap_reads_back_with_the_mcap_library(tmp_path):
    bag = tmp_path / 'bag'
    written = write_bag(bag, 'mcap')
    assert read_mcap_library(bag) == written


def test_raw_messages_and_summary(tmp_path):
    bag = tmp_path / 'bag'
    written = write_bag(bag, 'mcap', n=10)
    raw = list(raw_messages(bag, topics={'/angle'}))
    assert [m.timestamp_ns for m in raw] == [s for t, s, _ in written if t == '/angle']
    assert raw[3].data == bytes(float_msg(0.1 * 3))
    summary = bag_summary(bag)
    assert summary.message_count == 14 and summary.size_bytes > 0
    assert {t.name: t.count for t in summary.topics} == {'/angle': 10, '/camera/image_raw': 4}
    text = format_summary(summary)
    assert 'Topic: /angle | Type: std_msgs/msg/Float64 | Count: 10' in text
    assert 'Storage id:        mcap' in text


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


def test_full_disk_is_an_error_not_a_silent_loss(tmp_path, monkeypatch):
    writer = SplitBagWriter(tmp_path / 'bag', 'mcap')
    writer.open()
    writer.add_topic(TopicInfo('/angle', FLOAT64, (RELIABLE,)))
    writer.write('/angle', T0_NS, float_msg(1.0))

    def no_space(*_args):
        raise OSError(errno.ENOSPC, 'No space left on device')
    monkeypatch.setattr(writer._writer, 'write', no_space)
    with pytest.raises(BagError, match='disk full'):
        writer.write('/angle', T0_NS + 1, float_msg(2.0))
    assert writer.message_count == 1


def test_bad_split_limits_and_unknown_topic(tmp_path):
    with pytest.raises(BagError, match='max_duration_s'):
        SplitBagWriter(tmp_path / 'a', 'mcap', max_duration_s=0)
    with pytest.raises(BagError, match='unknown storage'):
        SplitBagWriter(tmp_path / 'a', 'rosbag1')
    writer = SplitBagWriter(tmp_path / 'b', 'mcap')
    writer.open()
    with pytest.raises(BagError, match='was not added'):
        writer.write('/nope', T0_NS, b'')
    with pytest.raises(BagError, match='unknown'):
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


def test_info_and_repair_commands(tmp_path, capsys):
    from actuator_bringup.info import main as info_main
    from actuator_bringup.repair import main as repair_main
    bag = tmp_path / 'bag'
    write_bag(bag, 'sqlite3', n=6)
    assert info_main([str(bag)]) == 0
    out = capsys.readouterr().out
    assert 'Storage id:        sqlite3' in out and 'Count: 6' in out
    assert info_main([str(tmp_path / 'nope')]) == 1
    assert 'no metadata.yaml' in capsys.readouterr().err
    assert repair_main([str(bag)]) == 0
    assert '8 messages' in capsys.readouterr().out


@pytest.mark.parametrize('offered, want', [
    ([RELIABLE], {'reliability': 1, 'durability': 2, 'depth': 10}),
    ([RELIABLE, BEST_EFFORT], {'reliability': 2, 'durability': 2, 'depth': 10}),
    ([qos_from_values(1, 1, 1, 1)], {'reliability': 1, 'durability': 1, 'depth': 1}),
    ([qos_from_values(3, 0, 1, 2)], {'reliability': 1, 'durability': 2, 'depth': 10}),
    ([], {'reliability': 2, 'durability': 2, 'depth': 10}),
])
def test_playback_qos_follows_the_recorded_publishers(offered, want):
    from actuator_bringup.bag_format import playback_qos
    got = playback_qos(offered)
    assert {k: got[k] for k in want} == want and got['history'] == 1
