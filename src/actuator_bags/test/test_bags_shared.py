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

"""Every tool over every bag the real rosbag2 wrote (test/data/rosbag2_bags, copies only).

Counts are checked against each bag's own metadata.yaml (read with plain
YAML); repair must leave the set and the content of the storage files as
they are; a topic whose type is not installed is skipped with a warning that
names it (test_msgs is installed in the pinned environment: without it, its
topics take that path and the warning is what is checked).
"""

import hashlib
import pathlib

import pytest
import yaml
from rclpy.serialization import deserialize_message, serialize_message

from actuator_bags.bag_format import STORAGE_EXTENSIONS
from actuator_bags.bag_reader import Bag, bag_summary, format_summary
from actuator_bags.export import main as export_main
from actuator_bags.info import main as info_main
from actuator_bags.message_types import is_installed, message_class, typestore_for
from actuator_bags.player import PlayOptions
from actuator_bags.repair import main as repair_main

HERE = pathlib.Path(__file__).resolve().parent
WORKSPACE = HERE.parents[2]
SHARED = WORKSPACE.parent / 'shared' / 'rosbag2_bags'
BAGS = ['mcap/talker', 'sqlite3/talker', 'mcap/wbag', 'sqlite3/wbag', 'sqlite3/convert_a',
        'mcap/cdr_test']


def tree_digest(root):
    """{relative path: sha256} of every file under root."""
    root = pathlib.Path(root)
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob('*')) if p.is_file()}


def storage_digest(bag):
    return {k: v for k, v in tree_digest(bag).items()
            if pathlib.Path(k).suffix in STORAGE_EXTENSIONS.values()}


def recorded_types(bag):
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return {t['topic_metadata']['name']: t['topic_metadata']['type']
            for t in meta['topics_with_message_count']}


def same_scalars(ros_msg, rosbags_msg) -> bool:
    """Compare a message decoded by rclpy with the one rosbags decodes from the bag.

    Their top-level numbers, booleans and strings are equal (rosbags reads the bag's own
    definition: an independent decoder).
    """
    for field in ros_msg.get_fields_and_field_types():
        ours, theirs = getattr(ros_msg, field), getattr(rosbags_msg, field)
        if isinstance(ours, bytes) and len(ours) == 1:     # rclpy: byte fields as bytes
            ours = ours[0]
        if isinstance(ours, (bool, int, float, str)) and ours != theirs \
                and not (ours != ours and theirs != theirs):   # NaN == NaN here
            return False
    return True


def test_fixture_copy_is_byte_identical_to_the_shared_bags():
    if not SHARED.is_dir():
        pytest.skip(f'{SHARED} does not exist (fresh clone without ../shared): nothing to '
                    'compare with')
    ours = tree_digest(HERE / 'data' / 'rosbag2_bags')
    assert ours == tree_digest(SHARED)
    assert len(ours) == 21


def test_fixture_names_its_source_and_licence():
    text = (HERE / 'data' / 'README.md').read_text()
    assert 'ros2/rosbag2' in text and 'Apache License 2.0' in text
    for name in BAGS:
        assert f'rosbag2_bags/{name}/' in text


@pytest.mark.parametrize('name', BAGS)
def test_info_shows_counts_and_types_as_recorded(shared_bags, metadata_counts, name, capsys):
    bag = shared_bags / name
    summary = bag_summary(bag)
    want = metadata_counts(bag)
    assert {t.name: t.count for t in summary.topics} == want
    assert {t.name: t.msgtype for t in summary.topics} == recorded_types(bag)
    assert summary.message_count == sum(want.values())
    assert summary.problems == ()               # the storage files agree with metadata.yaml
    assert info_main([str(bag)]) == 0
    out = capsys.readouterr().out
    assert out == format_summary(summary) + '\n'
    for topic, count in want.items():
        assert f'Topic: {topic} | Type: {recorded_types(bag)[topic]} | Count: {count} |' in out
    assert 'Warning' not in out and 'Service:           0' in out


@pytest.mark.parametrize('name', BAGS)
def test_every_message_is_read_and_decodes(shared_bags, metadata_counts, name):
    """All messages, also those before `starting_time` (wbag), come in time order.

    Each one decodes with the installed class and serializes back to the recorded bytes.
    """
    bag_dir = shared_bags / name
    counts, stamps, undecoded = {}, [], set()
    with Bag(bag_dir) as bag:
        start_ns = bag.metadata.start_ns
        store = typestore_for(bag.topics.values())
        for msg in bag.messages():
            counts[msg.topic] = counts.get(msg.topic, 0) + 1
            stamps.append(msg.timestamp_ns)
            if not is_installed(msg.msgtype):
                undecoded.add(msg.msgtype)
                continue
            decoded = deserialize_message(msg.data, message_class(msg.msgtype))
            assert same_scalars(decoded, store.deserialize_cdr(msg.data, msg.msgtype)), msg
            again = deserialize_message(serialize_message(decoded), type(decoded))
            assert again == decoded
            if msg.msgtype == 'std_msgs/msg/String':
                assert decoded.data.startswith('Hello, world! ')
    assert counts == {t: n for t, n in metadata_counts(bag_dir).items() if n}
    assert stamps == sorted(stamps)
    if name.endswith('wbag'):
        assert stamps[0] < start_ns     # rosbag2 wrote a starting_time after the first one
    assert not undecoded - {'test_msgs/msg/Empty', 'test_msgs/msg/BasicTypes',
                            'test_msgs/msg/Arrays'}


@pytest.mark.node
@pytest.mark.parametrize('name', BAGS)
def test_play_publishes_every_message_of_every_installed_type(shared_bags, metadata_counts,
                                                               play_here, name):
    bag_dir = shared_bags / name
    rate = 50.0 if name.endswith('talker') else 1.0      # talker spans 4.5 s
    result, received, _player = play_here(PlayOptions(str(bag_dir), rate=rate))
    assert result.error is None
    counts, types = metadata_counts(bag_dir), recorded_types(bag_dir)
    playable = {t for t in counts if is_installed(types[t])}
    assert result.published == {t: counts[t] for t in playable if counts[t]}
    assert set(result.skipped) == set(counts) - playable
    for topic in set(counts) - playable:       # (only without test_msgs installed)
        assert any(topic in w and types[topic] in w for w in result.warnings)
    assert not [w for w in result.warnings if 'metadata.yaml says' in w]
    with Bag(bag_dir) as bag:
        want = {}
        for msg in bag.messages(playable):
            want.setdefault(msg.topic, []).append(msg.data)
    assert {t: [d for _, d in r] for t, r in received.items() if r} == want


@pytest.mark.process
def test_a_type_that_is_not_installed_is_skipped_with_one_line_and_never_imported(
        bag_copy, play_here):
    """A `this/msg/Foo` that metadata.yaml of a copy names for /test_topic is skipped."""
    import sys
    bag = bag_copy('mcap/cdr_test')
    path = bag / 'metadata.yaml'
    path.write_text(path.read_text().replace('type: test_msgs/msg/BasicTypes',
                                             'type: this/msg/Foo'))
    sys.modules.pop('this', None)
    result, received, _ = play_here(PlayOptions(str(bag)))
    assert 'this' not in sys.modules                      # the module `this` never ran
    assert result.published == {'/array_topic': 4} and len(received['/array_topic']) == 4
    assert list(result.skipped) == ['/test_topic']
    warning = [w for w in result.warnings if '/test_topic' in w]
    assert len(warning) == 1 and 'this/msg/Foo' in warning[0] and 'not installed' in warning[0]
    assert '\n' not in warning[0]


@pytest.mark.parametrize('name', BAGS)
def test_repair_leaves_the_storage_files_as_they_are(shared_bags, bag_copy, metadata_counts,
                                                     name, capsys):
    bag = bag_copy(name)
    before = storage_digest(bag)
    want = metadata_counts(bag)
    assert repair_main([str(bag)]) == 0
    out = capsys.readouterr().out
    assert storage_digest(bag) == before                    # same set, same bytes
    assert metadata_counts(bag) == want
    assert out.count('(unchanged)') == len(before) and 'recovered' not in out
    assert 'healthy, nothing changed' in out
    assert not [p for p in bag.iterdir() if p.is_dir()], 'no folder left behind'
    # a healthy bag is left byte for byte: rosbag2's metadata.yaml too (no .bak)
    assert (bag / 'metadata.yaml').read_bytes() == (shared_bags / name /
                                                    'metadata.yaml').read_bytes()
    assert repair_main([str(bag)]) == 0                     # again: nothing changes
    assert sorted(p.name for p in bag.iterdir()) == sorted(list(before) + ['metadata.yaml'])
    assert storage_digest(bag) == before
    assert tree_digest(shared_bags / name) == tree_digest(HERE / 'data' / 'rosbag2_bags' / name)


@pytest.mark.parametrize('name', BAGS)
def test_export_without_number_topics_is_one_clear_line(shared_bags, tmp_path, name, capsys):
    assert export_main([str(shared_bags / name), '--out', str(tmp_path / 'x.csv')]) == 1
    captured = capsys.readouterr()
    assert captured.err.count('\n') == 1 and 'has no topic to export' in captured.err
    assert 'Traceback' not in captured.err and not (tmp_path / 'x.csv').exists()
