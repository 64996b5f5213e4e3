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

"""Hostile bags: a bag is data from a stranger, and no bag may turn a tool against its user.

Each test is a bag built to make a tool write, create or read outside the
bag (symbolic links at every name a tool writes, paths out of the bag), do
unbounded work (YAML alias bombs and tags, oversized metadata,
decompression bombs, forged zstd headers and chunk sizes), or change what a
bag means (repair rewriting facts); and what the tool must do instead: one
line, exit code 2 for a refusal, nothing outside the bag touched.
docs/bags.md lists them with their outcome.
"""

import os
import subprocess
import sqlite3
import time

import numpy as np
import pytest
import yaml

from actuator_bags.bag_format import RefusedBag, TopicInfo
from actuator_bags.bag_reader import Bag
from actuator_bags.bag_repair import repair_bag
from actuator_bags.bag_writer import SplitBagWriter
from actuator_bags.export import main as export_main
from actuator_bags.info import main as info_main
from actuator_bags.repair import main as repair_main

FLOAT64 = 'std_msgs/msg/Float64'


@pytest.fixture
def outside(tmp_path):
    """Make a folder beside the bag, standing for the user's files (e.g. ~/.bashrc)."""
    folder = tmp_path / 'outside'
    folder.mkdir()
    return folder


def run(main, args, capsys):
    """(exit code, stderr) of an executable's main in this process."""
    code = main([str(a) for a in args])
    err = capsys.readouterr().err
    assert 'Traceback' not in err
    return code, err


def meta_of(bag):
    return yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']


def set_meta(bag, change):
    data = yaml.safe_load((bag / 'metadata.yaml').read_text())
    change(data['rosbag2_bagfile_information'])
    (bag / 'metadata.yaml').write_text(yaml.safe_dump(data, sort_keys=False))


def storage_file(bag):
    return next(p for p in sorted(bag.iterdir()) if p.suffix in ('.mcap', '.db3'))


def one_refusal(code, err, *words):
    assert code == 2, err
    assert err.count('\n') == 1, err
    for word in words:
        assert word in err, err


# -- symbolic links at every name a tool writes --------------------------------------------------
def test_a_metadata_tmp_link_is_never_written_through(tmp_path, outside, float_bag, capsys):
    """It was: `repair` overwrote the link's target on every run, even of a healthy bag."""
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    victim = outside / 'bashrc'
    victim.write_text('mine')
    for name in ('metadata.yaml.tmp', '.metadata.yaml.tmp'):
        (bag / name).symlink_to(victim)
    assert run(repair_main, [bag], capsys)[0] == 0                  # healthy
    set_meta(bag, lambda m: m.update(message_count=99))            # now it must be rewritten
    assert run(repair_main, [bag], capsys)[0] == 0
    assert meta_of(bag)['message_count'] == 6
    assert victim.read_text() == 'mine' and (bag / 'metadata.yaml.tmp').is_symlink()


@pytest.mark.parametrize('name', ['metadata.yaml.bak', 'bag_0.mcap.damaged'])
def test_a_dangling_link_at_a_backup_name_creates_nothing_outside(tmp_path, outside,
                                                                  float_bag, name, capsys):
    """It was: a dangling `metadata.yaml.bak` (or `.damaged`) link created its target."""
    bag = tmp_path / 'bag'
    _many_chunks(bag)
    target = outside / 'created'
    (bag / name).symlink_to(target)
    set_meta(bag, lambda m: m.update(message_count=99))            # a backup is due
    path = storage_file(bag)
    path.write_bytes(path.read_bytes()[:path.stat().st_size * 2 // 3])   # cut: set aside
    code, _err = run(repair_main, [bag], capsys)
    assert code == 0 and not os.path.lexists(target)
    assert (bag / f'{name}.1').is_file()                          # the next free name


def test_a_damaged_storage_file_that_is_a_link_is_not_followed(tmp_path, outside, float_bag,
                                                                capsys):
    """It was: the recovered contents were written into the file the link points to."""
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(400, 0.001), max_size_bytes=8000)
    path = sorted(p for p in bag.iterdir() if p.suffix == '.mcap')[-1]
    real = outside / 'real.mcap'
    real.write_bytes(path.read_bytes()[:path.stat().st_size // 2])
    before = real.read_bytes()
    path.unlink()
    path.symlink_to(real)
    code = repair_main([str(bag)])
    out = capsys.readouterr().out
    assert code == 0 and real.read_bytes() == before and path.is_symlink()
    assert f'{path.name}: a symbolic link: not followed' in out
    assert path.name not in meta_of(bag)['relative_file_paths']


@pytest.mark.parametrize('tool', [info_main, export_main, repair_main],
                         ids=['info', 'export', 'repair'])
def test_metadata_yaml_that_is_a_link_is_refused(tmp_path, outside, float_bag, tool, capsys):
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    (bag / 'metadata.yaml').rename(outside / 'metadata.yaml')
    (bag / 'metadata.yaml').symlink_to(outside / 'metadata.yaml')
    args = [bag] + (['--out', tmp_path / 'x.csv'] if tool is export_main else [])
    one_refusal(*run(tool, args, capsys), 'metadata.yaml: a symbolic link')


def test_a_listed_storage_file_that_is_a_link_is_refused(tmp_path, outside, float_bag,
                                                          capsys):
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    path = storage_file(bag)
    path.rename(outside / path.name)
    path.symlink_to(outside / path.name)
    one_refusal(*run(info_main, [bag], capsys), 'a symbolic link; not followed')
    with pytest.raises(RefusedBag):
        Bag(bag)


@pytest.mark.parametrize('listed', ['ABSOLUTE', '../outside/stolen.mcap'])
@pytest.mark.parametrize('tool', [info_main, export_main], ids=['info', 'export'])
def test_storage_paths_that_leave_the_bag_are_refused(tmp_path, outside, float_bag, listed,
                                                      tool, capsys):
    """It was: info, play and export read the file outside the bag."""
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    stolen = outside / 'stolen.mcap'
    storage_file(bag).rename(stolen)
    listed = str(stolen) if listed == 'ABSOLUTE' else listed
    set_meta(bag, lambda m: m.update(relative_file_paths=[listed]))
    args = [bag] + (['--out', tmp_path / 'x.csv'] if tool is export_main else [])
    one_refusal(*run(tool, args, capsys), 'leaves the bag directory; refused', repr(listed))
    with pytest.raises(RefusedBag, match='leaves the bag'):
        Bag(bag)                                 # what play opens


def test_an_unfinished_folder_that_is_a_link_is_not_read(tmp_path, outside, float_bag,
                                                          capsys):
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    elsewhere = outside / 'bag_7'
    elsewhere.mkdir()
    other = tmp_path / 'other'
    float_bag(other, np.full(5, 0.01))
    storage_file(other).rename(elsewhere / 'bag_7.mcap')
    (bag / 'bag_7').symlink_to(elsewhere, target_is_directory=True)
    assert run(repair_main, [bag], capsys)[0] == 0
    assert not (bag / 'bag_7.mcap').exists() and meta_of(bag)['relative_file_paths'] == [
        'bag_0.mcap']


# -- YAML bombs and tags, sizes ------------------------------------------------------------------
ALIAS_BOMB = ''.join([
    'rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n',
    '  a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x", "x"]\n',
    *[f'  a{i}: &a{i} [*a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, '
      f'*a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}]\n' for i in range(1, 9)],
    '  relative_file_paths: *a8\n'])


def run_exe(name, *args, timeout_s=20):
    from actuator_ros_utils.executables import resolve_executable
    return subprocess.run([resolve_executable('actuator_bags', name), *map(str, args)],
                          capture_output=True, text=True, timeout=timeout_s,
                          stdin=subprocess.DEVNULL)


@pytest.mark.process
@pytest.mark.parametrize('tool', ['info', 'export', 'repair', 'play'])
def test_an_alias_bomb_is_refused_at_once(tmp_path, float_bag, tool):
    """Every tool refuses an alias bomb at once, in one line, without a traceback.

    The bomb: 10^9 file names in 1 kB of YAML.
    """
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    (bag / 'metadata.yaml').write_text(ALIAS_BOMB)
    t0 = time.monotonic()
    result = run_exe(tool, bag, *(['--out', tmp_path / 'x.csv'] if tool == 'export' else []))
    took = time.monotonic() - t0
    lines = [line for line in result.stderr.splitlines() if line.startswith(f'{tool}: ')]
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and 'YAML alias at line' in lines[0], result.stderr
    assert 'Traceback' not in result.stderr and took < 15.0


@pytest.mark.parametrize('tool', [info_main, export_main, repair_main],
                         ids=['info', 'export', 'repair'])
def test_an_alias_bomb_is_refused_in_process(tmp_path, float_bag, tool, capsys):
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    (bag / 'metadata.yaml').write_text(ALIAS_BOMB)
    before = (bag / 'metadata.yaml').read_bytes()
    args = [bag] + (['--out', tmp_path / 'x.csv'] if tool is export_main else [])
    one_refusal(*run(tool, args, capsys), 'aliases are not accepted')
    assert (bag / 'metadata.yaml').read_bytes() == before


def test_a_python_tag_is_one_line(tmp_path, float_bag, capsys):
    """It was a 4-line error."""
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    text = (bag / 'metadata.yaml').read_text().replace(
        'storage_identifier: mcap', 'storage_identifier: !!python/object/apply:os.system [id]')
    (bag / 'metadata.yaml').write_text(text)
    one_refusal(*run(info_main, [bag], capsys), "YAML tag", 'python/object/apply:os.system')


def test_oversized_metadata_is_refused(tmp_path, float_bag, capsys):
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    with (bag / 'metadata.yaml').open('a') as stream:
        stream.write(('# ' + 'x' * 1022 + '\n') * (17 * 1024))   # 17 MiB of comment
    one_refusal(*run(info_main, [bag], capsys), 'larger than 16 MiB')


# -- decompression bombs -------------------------------------------------------------------------
def _zstd_bomb(path, size):
    import zstandard
    compressor = zstandard.ZstdCompressor(level=1)
    with path.open('wb') as out, compressor.stream_writer(out, size=size) as writer:
        block = b'\0' * (1 << 20)
        for _ in range(size >> 20):
            writer.write(block)


@pytest.mark.parametrize('tool', [info_main, export_main, repair_main],
                         ids=['info', 'export', 'repair'])
def test_a_file_compression_bomb_is_refused(tmp_path, float_bag, tool, capsys):
    """Every tool refuses a file compression bomb at the limit (64 MiB floor, 1024:1).

    Here 128 MiB of zeros in a few kB.
    """
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    storage_file(bag).unlink()
    _zstd_bomb(bag / 'bag_0.mcap.zstd', 128 << 20)
    assert (bag / 'bag_0.mcap.zstd').stat().st_size < 64 << 10
    set_meta(bag, lambda m: m.update(relative_file_paths=['bag_0.mcap.zstd'],
                                     compression_format='zstd', compression_mode='FILE'))
    args = [bag] + (['--out', tmp_path / 'x.csv'] if tool is export_main else [])
    if tool is info_main:             # info prints the metadata, then the warning line
        assert info_main([str(bag)]) == 2
        out = capsys.readouterr().out
        assert out.count('decompression bomb') == 1 and 'Traceback' not in out
    else:
        one_refusal(*run(tool, args, capsys), 'decompression bomb', 'bag_0.mcap.zstd')
    assert not [p for p in tmp_path.rglob('*') if p.is_file() and p.stat().st_size > 65 << 20]


def _forged_frame(content_size):
    """Return a zstd frame header claiming `content_size` bytes, then one empty raw block."""
    return (b'\x28\xb5\x2f\xfd' + bytes([0xE0]) + content_size.to_bytes(8, 'little')
            + b'\x01\x00\x00')


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_a_forged_frame_header_is_refused_not_a_memory_error(tmp_path, storage, capsys):
    """A frame header that claims 2^40 bytes for a 16-byte message is refused in one line.

    No MemoryError, no traceback.
    """
    bag = tmp_path / 'bag'
    writer = SplitBagWriter(bag, storage)
    writer.open()
    writer.add_topic(TopicInfo('/a', FLOAT64))
    writer.write('/a', 10, _forged_frame(1 << 40))
    writer.close()
    set_meta(bag, lambda m: m.update(compression_format='zstd', compression_mode='MESSAGE'))
    with pytest.raises(RefusedBag, match='decompression bomb'), Bag(bag) as opened:
        list(opened.messages())
    one_refusal(*run(export_main, [bag, '--out', tmp_path / 'x.csv'], capsys),
                'the message on /a at 10 ns', 'decompression bomb')
    one_refusal(*run(repair_main, [bag], capsys), 'decompression bomb')


def test_a_forged_chunk_size_is_refused(tmp_path, float_bag, capsys):
    """An mcap chunk index claiming 2^40 uncompressed bytes for a small chunk."""
    from mcap.reader import make_reader
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    path = storage_file(bag)
    data = bytearray(path.read_bytes())
    with path.open('rb') as stream:
        index = make_reader(stream).get_summary().chunk_indexes[0]
    # the chunk index record: opcode 0x08, length, then start/end time, chunk offset,
    # chunk length, the message index offsets map, message index length, compression,
    # compressed size, uncompressed size (the last 8 bytes of the record)
    at = data.rindex(index.uncompressed_size.to_bytes(8, 'little'))
    assert at > index.chunk_start_offset + index.chunk_length      # in the summary
    data[at:at + 8] = (1 << 40).to_bytes(8, 'little')
    path.write_bytes(bytes(data))
    one_refusal(*run(export_main, [bag, '--out', tmp_path / 'x.csv'], capsys),
                'decompression bomb')


# -- lies in lengths, corrupt chunks -------------------------------------------------------------
def _many_chunks(bag, storage='mcap', n=40):
    writer = SplitBagWriter(bag, storage)
    writer.open()
    writer.add_topic(TopicInfo('/a', FLOAT64))
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    for i in range(n):
        writer.write('/a', 1000 + i, store.serialize_cdr(store.types[FLOAT64](data=float(i)),
                                                         FLOAT64))
        writer.flush()                       # one chunk per message
    writer.close()


def test_one_corrupt_chunk_loses_only_its_messages(tmp_path, capsys):
    """One flipped byte in a chunk loses only that chunk's messages.

    The chunk fails its CRC and is skipped; every other chunk is read, and repair keeps the
    file.
    """
    from mcap.reader import make_reader
    bag = tmp_path / 'bag'
    _many_chunks(bag)
    path = storage_file(bag)
    with path.open('rb') as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    chunk = chunks[10]
    data = bytearray(path.read_bytes())
    data[chunk.chunk_start_offset + chunk.chunk_length - 3] ^= 0xFF   # in its records
    path.write_bytes(bytes(data))
    report = repair_bag(bag)
    assert report.message_count == 39, report.summary()
    assert '1 damaged chunk(s) skipped' in report.summary()
    assert (bag / 'bag_0.mcap.damaged').read_bytes() == bytes(data)
    with Bag(bag) as opened:
        stamps = [m.timestamp_ns for m in opened.messages()]
    assert stamps == [1000 + i for i in range(40) if i != 10]


# (regressions: these two held already at the start, kept so they stay so)
def test_a_forged_record_length_ends_the_scan_without_a_memory_error(tmp_path, capsys):
    bag = tmp_path / 'bag'
    _many_chunks(bag, n=10)
    path = storage_file(bag)
    data = bytearray(path.read_bytes())
    # the header record right after the 8-byte magic: opcode 0x01, then its length
    data[9:17] = (3 << 30).to_bytes(8, 'little')
    path.write_bytes(bytes(data))
    code, err = run(repair_main, [bag], capsys)
    assert 'MemoryError' not in err and code in (0, 1)


def test_counts_that_lie_are_warnings_and_play_reads_what_is_there(tmp_path, float_bag,
                                                                   capsys):
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01))
    set_meta(bag, lambda m: m.update(message_count=10 ** 15))
    assert run(info_main, [bag], capsys)[0] == 0
    with Bag(bag) as opened:
        assert sum(1 for _ in opened.messages()) == 6


# -- repair never changes meaning ----------------------------------------------------------------
def test_a_healthy_bag_is_left_byte_for_byte(tmp_path, float_bag, capsys):
    """A healthy bag is left byte for byte by repair.

    Also a sqlite3 bag whose topics use `wrong_format`: it keeps that format (play would
    otherwise publish the bytes as CDR).
    """
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(5, 0.01), storage='sqlite3')
    set_meta(bag, lambda m: m['topics_with_message_count'][0]['topic_metadata'].update(
        serialization_format='wrong_format'))
    before = {p.name: p.read_bytes() for p in bag.iterdir()}
    code = repair_main([str(bag)])
    out = capsys.readouterr().out
    assert code == 0 and 'healthy, nothing changed' in out
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == before


def test_rebuilt_metadata_keeps_every_fact(tmp_path, float_bag, capsys):
    """A bag that must be rebuilt (a file not listed) keeps what its metadata recorded.

    Formats, type names as written (`pkg/Type`), QoS, hashes, custom data, distro and
    compression are kept.
    """
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(30, 0.01), storage='sqlite3', max_size_bytes=600,
              custom_data={'operator': 'me'})
    original = meta_of(bag)
    assert len(original['relative_file_paths']) > 2

    def lie(m):
        topic = m['topics_with_message_count'][0]['topic_metadata']
        topic.update(serialization_format='wrong_format', type='std_msgs/Float64')
        m.update(ros_distro='rolling', relative_file_paths=m['relative_file_paths'][:-1])
    set_meta(bag, lie)
    report = repair_bag(bag)
    assert not report.unchanged
    meta = meta_of(bag)
    topic = meta['topics_with_message_count'][0]['topic_metadata']
    assert topic['serialization_format'] == 'wrong_format'
    assert topic['type'] == 'std_msgs/Float64'
    was = original['topics_with_message_count'][0]['topic_metadata']
    assert topic['offered_qos_profiles'] == was['offered_qos_profiles']
    assert topic['type_description_hash'] == was['type_description_hash']
    assert meta['custom_data'] == {'operator': 'me'} and meta['ros_distro'] == 'rolling'
    assert meta['relative_file_paths'] == original['relative_file_paths']


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_a_lost_metadata_yaml_is_rebuilt_from_what_the_files_embed(tmp_path, float_bag,
                                                                   storage, monkeypatch):
    bag = tmp_path / 'bag'
    monkeypatch.setenv('ROS_DISTRO', 'kilted')
    float_bag(bag, np.full(5, 0.01), storage=storage, custom_data={'run': '7'})
    (bag / 'metadata.yaml').unlink()
    monkeypatch.setenv('ROS_DISTRO', 'jazzy')
    repair_bag(bag)
    meta = meta_of(bag)
    assert meta['custom_data'] == {'run': '7'} and meta['ros_distro'] == 'kilted'


def test_a_db3_without_embedded_metadata_takes_its_schema_tables_distro(tmp_path, float_bag,
                                                                        monkeypatch):
    bag = tmp_path / 'bag'
    monkeypatch.setenv('ROS_DISTRO', 'kilted')
    float_bag(bag, np.full(5, 0.01), storage='sqlite3')
    conn = sqlite3.connect(storage_file(bag))
    conn.execute('DELETE FROM metadata')
    conn.commit()
    conn.close()
    (bag / 'metadata.yaml').unlink()
    monkeypatch.setenv('ROS_DISTRO', 'jazzy')
    repair_bag(bag)
    assert meta_of(bag)['ros_distro'] == 'kilted'


# -- export --------------------------------------------------------------------------------------
def test_export_neutralises_cells_a_spreadsheet_would_execute(tmp_path, float_bag, capsys):
    """It was: a topic named `=HYPERLINK(...)` went into the CSV header as it is."""
    bag = tmp_path / 'bag'
    evil = '/=HYPERLINK("http://x/?"&A1)'
    float_bag(bag, np.full(3, 0.01), topics=('/a', evil, '/@b', '/-c', '/+d'))
    assert export_main([str(bag), '--out', str(tmp_path / 'x.csv')]) == 0
    import csv
    with (tmp_path / 'x.csv').open() as stream:
        rows = list(csv.reader(stream))
    for cell in rows[0]:
        assert cell[:1] not in ('=', '+', '-', '@', '\t', '\r'), rows[0]
    assert any(cell.startswith("'=HYPERLINK") or cell.startswith('/=HYPERLINK')
               for cell in rows[0])
    assert all(float(v) >= 0 for row in rows[1:] for v in row if v)


# -- play ----------------------------------------------------------------------------------------
def _values(received, topic):
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64
    return [deserialize_message(d, Float64).data for _, d in received[topic]]


@pytest.mark.node
def test_an_invalid_topic_name_is_skipped_in_one_line_and_the_rest_plays(tmp_path, float_bag,
                                                                         play_here):
    """It was: a traceback, and none of the other topics played."""
    from actuator_bags.player import PlayOptions
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(4, 0.01), topics=('/a', '/9 bad name'))
    result, received, player = play_here(PlayOptions(str(bag)))
    assert list(player.publishers) == ['/a'] and _values(received, '/a') == [0, 1, 2, 3, 4]
    assert list(result.skipped) == ['/9 bad name']
    line = [w for w in result.warnings if '/9 bad name' in w]
    assert len(line) == 1 and 'not a valid ROS topic name' in line[0] and '\n' not in line[0]


@pytest.mark.node
def test_types_named_without_msg_play(tmp_path, float_bag, play_here):
    """It was: `test_msgs/BasicTypes` refused as "not a ROS 2 type name"."""
    from actuator_bags.player import PlayOptions
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(3, 0.01), types={'/a': 'std_msgs/Float64'})
    result, received, _player = play_here(PlayOptions(str(bag)))
    assert result.published == {'/a': 4} and _values(received, '/a') == [0, 1, 2, 3]


@pytest.mark.node
@pytest.mark.parametrize('lie', ['starting_time_0', 'stamp_years_later'])
def test_play_does_not_wait_silently_on_lying_times(tmp_path, float_bag, play_here, lie):
    """Play says in one line that it ignores a `starting_time` far from the first message.

    Such as `starting_time: 0` or one stamp years later: playback does not wait for it.
    """
    from actuator_bags.player import PlayOptions
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(4, 0.01))
    if lie == 'starting_time_0':
        set_meta(bag, lambda m: m['starting_time'].update(nanoseconds_since_epoch=0))
    else:
        writer_bag = tmp_path / 'bag2'
        offsets = float_bag(writer_bag, np.array([0.01, 0.01, 0.01, 10 * 365 * 86400.0]))
        assert offsets[-1] > 1e8
        set_meta(writer_bag, lambda m: m.update(duration={'nanoseconds': 30_000_000}))
        bag = writer_bag
    t0 = time.monotonic()
    result, received, _player = play_here(PlayOptions(str(bag)), timeout_s=20)
    assert time.monotonic() - t0 < 20
    assert result.published == {'/a': 5} and len(received['/a']) == 5
    said = [w for w in result.warnings if 'starting_time' in w or 'after the end' in w]
    assert len(said) == 1, result.warnings


# -- the shared rosbag2 bags after repair --------------------------------------------------------
@pytest.mark.node
@pytest.mark.parametrize('name', ['mcap/talker', 'sqlite3/talker', 'mcap/wbag',
                                  'sqlite3/wbag', 'sqlite3/convert_a', 'mcap/cdr_test'])
def test_rosbag2_bags_play_every_message_after_repair_without_metadata(
        bag_copy, metadata_counts, play_here, name):
    """A metadata.yaml removed and rebuilt by repair plays every message.

    The counts are those rosbag2's metadata.yaml said.
    """
    from actuator_bags.message_types import is_installed
    from actuator_bags.player import PlayOptions
    bag = bag_copy(name)
    want = metadata_counts(bag)
    types = {t['topic_metadata']['name']: t['topic_metadata']['type']
             for t in meta_of(bag)['topics_with_message_count']}
    (bag / 'metadata.yaml').unlink()
    repair_bag(bag)
    assert {t: n for t, n in metadata_counts(bag).items() if n} == {
        t: n for t, n in want.items() if n}
    rate = 50.0 if name.endswith('talker') else 1.0
    result, received, _player = play_here(PlayOptions(str(bag), rate=rate))
    assert result.error is None
    playable = {t: n for t, n in want.items() if n and is_installed(types[t])}
    assert result.published == playable
    assert {t: len(r) for t, r in received.items() if r} == playable



# -- a write that fails ----------------------------------------------------------------------
def _failing_sqlite3_writer(bag, journal_bytes):
    """Write a sqlite3 bag whose second write fails with a full disk, leaving a journal.

    The journal holds these bytes and lies beside the open file (what SQLite leaves when
    the disk fills).
    """
    import errno
    writer = SplitBagWriter(bag, 'sqlite3')
    writer.open()
    writer.add_topic(TopicInfo('/a', FLOAT64))
    writer.write('/a', 1, b'\0\1\0\0' + bytes(8))
    writer.flush()
    journal = bag / 'bag_0' / 'bag_0.db3-journal'

    def full(*_args):
        journal.write_bytes(journal_bytes)
        raise OSError(errno.ENOSPC, 'No space left on device')
    writer._writer.write = full
    return writer


def test_a_full_disk_leaves_no_journal_outside_the_file_list(tmp_path):
    """A full disk leaves no journal outside the file list.

    The empty journal SQLite leaves is removed, and the db3 joins the bag (listed) with its
    committed rows.
    """
    from actuator_bags.bag_format import BagError
    bag = tmp_path / 'bag'
    writer = _failing_sqlite3_writer(bag, b'')
    with pytest.raises(BagError, match='disk full'):
        writer.write('/a', 2, b'\0\1\0\0' + bytes(8))
    assert meta_of(bag)['relative_file_paths'] == ['bag_0.db3']
    assert meta_of(bag)['message_count'] == 1 and writer.lost == 1
    assert sorted(p.name for p in bag.iterdir()) == ['bag_0.db3', 'metadata.yaml']


def test_a_journal_sqlite_needs_stays_with_its_file_for_repair(tmp_path):
    from actuator_bags.bag_format import BagError
    bag = tmp_path / 'bag'
    writer = _failing_sqlite3_writer(bag, b'\xd9\xd5\x05\xf9\x20\xa1\x63\xd7' + bytes(504))
    with pytest.raises(BagError, match='disk full'):
        writer.write('/a', 2, b'\0\1\0\0' + bytes(8))
    split = bag / 'bag_0' / 'bag_0.db3'
    assert meta_of(bag)['relative_file_paths'] == [] and writer.unfinished == split
    assert split.with_name('bag_0.db3-journal').is_file()
    assert repair_bag(bag).message_count == 1
