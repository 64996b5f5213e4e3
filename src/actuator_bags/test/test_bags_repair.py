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

"""`repair`/`reindex`: metadata.yaml from what the files hold, never destroying a file (pure).

A writer abandoned without close() is what SIGKILL leaves: the finished
files next to metadata.yaml, the open one unfinished in its own folder.
Files that open must come out byte for byte unchanged; damaged ones are
copied aside before their readable part is written as a complete file.
"""

import hashlib
import shutil

import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from actuator_bags.bag_format import BagError, TopicInfo, qos_from_values, read_metadata
from actuator_bags.bag_reader import Bag
from actuator_bags.bag_repair import repair_bag
from actuator_bags.bag_writer import SplitBagWriter

STORE = get_typestore(Stores.ROS2_JAZZY)
FLOAT64 = 'std_msgs/msg/Float64'
T0_NS = 1_700_000_000_000_000_000


def values_in(bag):
    """Values read through metadata.yaml with an independent reader (rosbags)."""
    with AnyReader([bag]) as reader:
        return [reader.deserialize(d, c.msgtype).data for c, _, d in reader.messages()]


def digests(bag):
    return {str(p.relative_to(bag)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(bag.rglob('*')) if p.is_file() and p.name != 'metadata.yaml'}


def unfinished_bag(path, storage, n, flush_at):
    """Write n messages split every 1 s (10 per file), flush after message flush_at.

    Then abandon the writer as a SIGKILL would (no close).
    """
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
    ext = writer.extension
    # Before repair: metadata.yaml lists the three finished files (30 messages).
    assert values_in(bag) == [float(i) for i in range(30)]
    if storage == 'sqlite3':      # a SIGKILL leaves the open transaction's journal behind
        assert (bag / 'bag_3' / f'bag_3{ext}-journal').exists()
    before = digests(bag)
    report = repair_bag(bag)
    # The unfinished file held 33..34 only in memory: 30 + 3 recovered (flushed at 32).
    assert report.message_count == 33
    assert [r.name for r in report.recovered] == [f'bag_3/bag_3{ext}']
    assert values_in(bag) == [float(i) for i in range(33)]
    meta = read_metadata(bag)
    assert meta['message_count'] == 33
    assert [f['message_count'] for f in meta['files']] == [10, 10, 10, 3]
    assert meta['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles'][0][
        'reliability'] == 'reliable'
    after = digests(bag)
    assert {k: after[k] for k in before} == before       # nothing that was there changed
    assert set(after) - set(before) == {f'bag_3{ext}', 'metadata.yaml.bak'}   # all that is new
    assert [p.name for p in bag.iterdir() if p.is_dir()] == ['bag_3']   # the original
    again = repair_bag(bag)                                # idempotent
    assert again.message_count == 33 and not again.recovered
    assert 'superseded' in [r.status for r in again.files] and digests(bag) == after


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
    assert 'cut off or damaged after 4 messages' in report.recovered[0].note
    assert values_in(bag) == [0.0, 1.0, 2.0, 3.0]


def test_a_damaged_finished_file_is_copied_aside_then_its_readable_part_kept(tmp_path):
    bag = tmp_path / 'bag'
    unfinished_bag(bag, 'mcap', n=25, flush_at=99).close()   # files of 10, 10, 5
    damaged = bag / 'bag_1.mcap'
    original = damaged.read_bytes()
    with damaged.open('r+b') as stream:
        stream.truncate(len(original) - 40)                   # footer gone
    cut = damaged.read_bytes()
    healthy = {n: (bag / n).read_bytes() for n in ('bag_0.mcap', 'bag_2.mcap')}
    report = repair_bag(bag)
    assert (bag / 'bag_1.mcap.damaged').read_bytes() == cut   # the copy aside
    assert {n: (bag / n).read_bytes() for n in healthy} == healthy
    assert report.message_count == 25 and values_in(bag) == [float(i) for i in range(25)]
    assert 'the original is kept as bag_1.mcap.damaged' in report.summary()
    assert not [p for p in bag.iterdir() if p.name.startswith('.')], 'no temporary left'


def test_nothing_recoverable_is_left_as_it_is_and_said(tmp_path):
    bag = tmp_path / 'bag'
    unfinished_bag(bag, 'mcap', n=15, flush_at=99)          # file 1 never flushed
    part = bag / 'bag_1' / 'bag_1.mcap'
    with part.open('r+b') as stream:
        stream.truncate(5)                                   # not even a full magic
    cut = part.read_bytes()
    report = repair_bag(bag)
    assert report.message_count == 10
    assert [r.name for r in report.dropped] == ['bag_1/bag_1.mcap']
    assert 'nothing readable: left as it is' in report.summary()
    assert part.read_bytes() == cut
    assert values_in(bag) == [float(i) for i in range(10)]


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_finished_bag_repairs_to_the_same_metadata(tmp_path, storage):
    bag = tmp_path / 'bag'
    writer = unfinished_bag(bag, storage, n=25, flush_at=99)
    writer.close()
    before, files = read_metadata(bag), digests(bag)
    report = repair_bag(bag)
    assert read_metadata(bag) == before and digests(bag) == files
    assert report.backup == '' and [r.status for r in report.files] == ['ok'] * 3


def test_counts_that_disagree_with_the_old_metadata_are_reported(tmp_path):
    bag = tmp_path / 'bag'
    unfinished_bag(bag, 'sqlite3', n=12, flush_at=99).close()
    path = bag / 'metadata.yaml'
    old = path.read_text()
    path.write_text(old.replace('message_count: 12\n', 'message_count: 13\n'))
    report = repair_bag(bag)
    assert '/angle: the files hold 12 messages, the previous metadata.yaml said 13' \
        in report.summary()
    assert report.backup == 'metadata.yaml.bak'
    assert (bag / 'metadata.yaml.bak').read_text() != old
    assert read_metadata(bag)['message_count'] == 12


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
    with Bag(copy) as reader:
        assert reader.topics['/angle'].rihs01 == STORE.hash_rihs01(FLOAT64)


def test_reindex_is_repair_by_another_name(tmp_path, capsys):
    from actuator_bags.repair import reindex_main
    bag = tmp_path / 'bag'
    unfinished_bag(bag, 'mcap', n=3, flush_at=99).close()
    assert reindex_main([str(bag)]) == 0
    assert 'bag_0.mcap: ok, 3 messages (unchanged)' in capsys.readouterr().out
    assert reindex_main([str(tmp_path / 'nope')]) == 1
    assert capsys.readouterr().err == f'reindex: {tmp_path / "nope"} is not a directory\n'
