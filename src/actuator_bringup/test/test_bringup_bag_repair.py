"""`repair`: rebuild metadata.yaml of a bag whose writer never closed (pure)."""

import shutil

import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from actuator_bringup.bag_format import BagError, TopicInfo, qos_from_values, read_metadata
from actuator_bringup.bag_repair import repair_bag
from actuator_bringup.bag_writer import SplitBagWriter

STORE = get_typestore(Stores.ROS2_JAZZY)
FLOAT64 = 'std_msgs/msg/Float64'
T0_NS = 1_700_000_000_000_000_000


def values_in(bag):
    with AnyReader([bag]) as reader:
        return [reader.deserialize(d, c.msgtype).data for c, _, d in reader.messages()]


def unfinished_bag(path, storage, n, flush_at):
    """Writes n messages split every 1 s (10 per file), flushes after message flush_at,
    and abandons the writer as a SIGKILL would (no close)."""
    writer = SplitBagWriter(path, storage, max_duration_s=1.0)
    writer.open()
    writer.add_topic(TopicInfo('/angle', FLOAT64, (qos_from_values(1, 10, 1, 2),)))
    for i in range(n):
        data = STORE.serialize_cdr(STORE.types[FLOAT64](data=float(i)), FLOAT64)
        writer.write('/angle', T0_NS + i * 100_000_000, data)
        if i == flush_at:
            writer.flush()
    return writer


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_unfinished_bag_is_readable_up_to_last_finished_file_then_repaired(tmp_path, storage):
    bag = tmp_path / 'bag'
    writer = unfinished_bag(bag, storage, n=35, flush_at=32)
    # Before repair: metadata.yaml lists the three finished files (30 messages).
    assert values_in(bag) == [float(i) for i in range(30)]
    report = repair_bag(bag)
    # The unfinished file held 33..34 only in memory: 30 + 3 recovered (flushed at 32).
    assert report.message_count == 33
    assert [name for name, _count, _why in report.recovered] == [f'bag_3{writer.extension}']
    assert values_in(bag) == [float(i) for i in range(33)]
    meta = read_metadata(bag)
    assert meta['message_count'] == 33
    assert [f['message_count'] for f in meta['files']] == [10, 10, 10, 3]
    assert meta['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles'][0][
        'reliability'] == 'reliable'
    assert not [p for p in bag.iterdir() if p.is_dir()]


def test_truncated_mcap_keeps_its_complete_chunks(tmp_path):
    bag = tmp_path / 'bag'
    writer = unfinished_bag(bag, 'mcap', n=4, flush_at=3)   # one file, chunk 1 = 0..3
    part = bag / 'bag_0' / 'bag_0.mcap'
    first_chunk_end = part.stat().st_size
    for i in range(4, 8):
        writer.write('/angle', T0_NS + i * 100_000_000,
                     STORE.serialize_cdr(STORE.types[FLOAT64](data=float(i)), FLOAT64))
    writer.flush()                                          # chunk 2 = 4..7
    with part.open('r+b') as stream:                        # cut in the middle of chunk 2
        stream.truncate((first_chunk_end + part.stat().st_size) // 2)
    report = repair_bag(bag)
    assert report.message_count == 4
    assert 'truncated' in report.recovered[0][2]
    assert values_in(bag) == [0.0, 1.0, 2.0, 3.0]


def test_nothing_recoverable_is_dropped_and_said(tmp_path):
    bag = tmp_path / 'bag'
    writer = unfinished_bag(bag, 'mcap', n=15, flush_at=99)  # file 1 never flushed
    writer._writer.storage.bio.flush()
    part = bag / 'bag_1' / 'bag_1.mcap'
    with part.open('r+b') as stream:
        stream.truncate(5)                                   # not even a full magic
    report = repair_bag(bag)
    assert report.message_count == 10
    assert report.dropped and report.dropped[0][0] == 'bag_1.mcap'
    assert 'no message recoverable' in report.summary()
    assert values_in(bag) == [float(i) for i in range(10)]


def test_finished_bag_repairs_to_the_same_metadata(tmp_path):
    bag = tmp_path / 'bag'
    writer = unfinished_bag(bag, 'mcap', n=25, flush_at=99)
    writer.close()
    before = read_metadata(bag)
    repair_bag(bag)
    after = read_metadata(bag)
    for key in ('relative_file_paths', 'message_count', 'starting_time', 'duration', 'files',
                'topics_with_message_count'):
        assert after[key] == before[key], key


def test_repair_of_a_directory_without_storage_files_is_an_error(tmp_path):
    with pytest.raises(BagError, match='nothing to repair'):
        repair_bag(tmp_path)
    with pytest.raises(BagError, match='not a directory'):
        repair_bag(tmp_path / 'missing')


def test_missing_metadata_is_rebuilt(tmp_path):
    bag = tmp_path / 'bag'
    unfinished_bag(bag, 'sqlite3', n=12, flush_at=99).close()
    (bag / 'metadata.yaml').unlink()
    with pytest.raises(BagError, match='no metadata.yaml'):
        read_metadata(bag)
    copy = tmp_path / 'copy'
    shutil.copytree(bag, copy)
    assert repair_bag(copy).message_count == 12
    assert values_in(copy) == [float(i) for i in range(12)]
