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

"""Compressed bags, as `ros2 bag record --compression-mode message|file` writes them.

Read: the two compressed bags the real rosbag2 wrote among its test
resources (test/data/rosbag2_compressed_bags, copies only; sqlite3, split,
one per mode). Written: both modes x both storages with SplitBagWriter and
read back with this package's reader, rosbags' reader (an independent
implementation of rosbag2's compression) and, for mcap, the `mcap` library.
Then what the tools do with damaged compressed data, an unknown format, and
a recording killed in file mode.
"""

import hashlib
import pathlib
import shutil
import sqlite3
import tempfile

import numpy as np
import pytest
import yaml
import zstandard
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from actuator_bags.bag_format import BagError, TopicInfo, qos_from_values, read_metadata
from actuator_bags.bag_reader import Bag, bag_summary, decoded_messages
from actuator_bags.bag_repair import repair_bag
from actuator_bags.bag_writer import SplitBagWriter
from actuator_bags.compression import (NONE, Compression, CorruptData, MessageCodec,
                                       compression_of, decompress_file, split_compressed_name)
from actuator_bags.export import main as export_main
from actuator_bags.info import main as info_main
from actuator_bags.player import PlayOptions
from actuator_bags.repair import main as repair_main

HERE = pathlib.Path(__file__).resolve().parent
ROSBAG2 = HERE / 'data' / 'rosbag2_compressed_bags'
ROSBAG2_BAGS = ['file_compression', 'message_compression']
STORE = get_typestore(Stores.ROS2_JAZZY)
FLOAT64, STRING = 'std_msgs/msg/Float64', 'std_msgs/msg/String'
T0_NS = 1_700_000_000_000_000_000
RELIABLE = qos_from_values(1, 10, 1, 2)
MODES = [('mcap', 'message'), ('mcap', 'file'), ('sqlite3', 'message'), ('sqlite3', 'file')]


def digest(root):
    """{relative path: sha256} of every file under root."""
    root = pathlib.Path(root)
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob('*')) if p.is_file()}


def storage_digest(root):
    return {k: v for k, v in digest(root).items() if not k.startswith('metadata.yaml')}


def target_counts(name):
    """Per-topic counts of the metadata rosbag2's reindex test expects (plain YAML)."""
    meta = yaml.safe_load((ROSBAG2 / 'target_metadata' / name / 'metadata.yaml').read_text())
    return {t['topic_metadata']['name']: t['message_count']
            for t in meta['rosbag2_bagfile_information']['topics_with_message_count']}


@pytest.fixture
def rosbag2_bag(tmp_path):
    """Give copy(name, with_metadata=True) -> a private copy of one of rosbag2's compressed bags.

    Its files as rosbag2 ships them, plus the target metadata.yaml if asked.
    """
    def copy(name, with_metadata=True):
        target = tmp_path / name
        shutil.copytree(ROSBAG2 / name, target)
        if with_metadata:
            shutil.copy2(ROSBAG2 / 'target_metadata' / name / 'metadata.yaml', target)
        return target
    return copy


@pytest.fixture
def scratch_root(tmp_path, monkeypatch):
    """$TMPDIR of the reader, to see that decompressed copies go there and go away."""
    root = tmp_path / 'tmpdir'
    root.mkdir()
    monkeypatch.setattr(tempfile, 'tempdir', str(root))
    return root


def string_msg(text):
    return STORE.serialize_cdr(STORE.types[STRING](data=text), STRING)


def float_msg(value):
    return STORE.serialize_cdr(STORE.types[FLOAT64](data=float(value)), FLOAT64)


def write_compressed(path, storage, mode, n=40, flush_every=0, payload=float_msg,
                     **writer_args):
    """Write a bag of n messages on /a 0.1 s apart, compressed `mode`; return the payloads.

    Split every 1 s unless told; mode 'none': not compressed.
    """
    writer = SplitBagWriter(path, storage, compression=Compression(mode, 'zstd'),
                            **{'max_duration_s': 1.0, **writer_args})
    writer.open()
    writer.add_topic(TopicInfo('/a', FLOAT64 if payload is float_msg else STRING,
                               (RELIABLE,)))
    written = []
    for i in range(n):
        data = payload(i)
        writer.write('/a', T0_NS + i * 100_000_000, data)
        written.append(data)
        if flush_every and (i + 1) % flush_every == 0:
            writer.flush()
    writer.close()
    return written


# -- pure: modes, formats, codecs ------------------------------------------------------------
@pytest.mark.parametrize('mode, fmt, want', [
    ('', '', NONE), ('none', 'zstd', NONE), ('NONE', '', NONE),
    ('MESSAGE', 'zstd', Compression('message', 'zstd')),      # as rosbag2 writes it
    ('message', 'zstd', Compression('message', 'zstd')),      # as rosbags writes it
    ('File', 'ZSTD', Compression('file', 'zstd')),
])
def test_compression_as_metadata_names_it(mode, fmt, want):
    assert compression_of(mode, fmt, 'm.yaml') == want


@pytest.mark.parametrize('mode, fmt, message', [
    ('MESSAGE', 'lz4', "m.yaml: compression format 'lz4' is not supported"),
    ('FILE', '', "m.yaml: compression format '' is not supported"),
    ('CHUNK', 'zstd', "m.yaml: unknown compression_mode 'chunk'"),
])
def test_an_unknown_compression_is_one_clear_line(mode, fmt, message):
    with pytest.raises(BagError) as info:
        compression_of(mode, fmt, 'm.yaml')
    assert str(info.value).startswith(message) and '\n' not in str(info.value)


def test_metadata_fields_are_written_as_rosbag2_writes_them():
    assert Compression('message', 'zstd').metadata_fields() == {
        'compression_format': 'zstd', 'compression_mode': 'MESSAGE'}
    assert NONE.metadata_fields() == {'compression_format': '', 'compression_mode': ''}
    assert split_compressed_name('b_0.mcap.zstd') == ('b_0.mcap', 'zstd')
    assert split_compressed_name('b_0.db3') == ('b_0.db3', '')
    assert split_compressed_name('notes.zstd') == ('notes.zstd', '')


def test_message_codec_round_trip_and_frames_rosbag2_wrote():
    codec = MessageCodec()
    data = float_msg(1.25)
    frame = codec.compress(data)
    assert frame[:4] == b'\x28\xb5\x2f\xfd' and codec.decompress(frame) == data
    params = zstandard.get_frame_parameters(frame)
    assert params.content_size == len(data) and params.has_checksum
    # a payload rosbag2's zstd plugin wrote (no checksum, content size in the header)
    db3 = ROSBAG2 / 'message_compression' / 'message_compression_0.db3'
    conn = sqlite3.connect(f'file:{db3}?mode=ro&immutable=1', uri=True)
    try:
        blob = conn.execute("SELECT data FROM messages JOIN topics ON topics.id = topic_id "
                            "WHERE topics.name = '/topic' ORDER BY timestamp LIMIT 1"
                            ).fetchone()[0]
    finally:
        conn.close()
    text = STORE.deserialize_cdr(codec.decompress(blob), STRING).data
    assert text.startswith('Hello, world! ')


@pytest.mark.parametrize('damage, reason', [
    (lambda f: f[:-5], 'zstd:'),                                     # cut off
    (lambda f: f[:-6] + bytes([f[-6] ^ 0xFF]) + f[-5:], 'zstd:'),    # flipped (checksum)
    (lambda f: b'\x00\x01\x00\x00' + f[4:], 'not a zstd frame'),      # plain CDR
])
def test_a_corrupt_payload_is_a_clear_error(damage, reason):
    codec = MessageCodec()
    frame = codec.compress(string_msg('x' * 300))
    with pytest.raises(CorruptData, match=reason):
        codec.decompress(damage(frame))


def test_a_cut_off_compressed_file_keeps_what_decompressed(tmp_path):
    original = np.random.default_rng(1).bytes(3 << 20)
    src = tmp_path / 'a.bin.zstd'
    src.write_bytes(zstandard.ZstdCompressor(level=1).compress(original))
    cut = tmp_path / 'cut.zstd'
    cut.write_bytes(src.read_bytes()[:2 << 20])
    assert decompress_file(src, tmp_path / 'whole') == len(original)
    assert (tmp_path / 'whole').read_bytes() == original
    with pytest.raises(CorruptData, match='cut off'):
        decompress_file(cut, tmp_path / 'part')
    part = (tmp_path / 'part').read_bytes()
    assert 0 < len(part) < len(original) and original.startswith(part)


# -- the bags rosbag2 wrote ------------------------------------------------------------------
#: git blob ids of the files in ros2/rosbag2 `humble` (test/data/README.md): copied unchanged.
ROSBAG2_BLOBS = {
    'file_compression/file_compression_0.db3.zstd': '47efd7e928e485da8014ebc9c3ee696e5dcfe2a5',
    'file_compression/file_compression_1.db3.zstd': '46a9604a27debe33529e351e620ea77e45224f4d',
    'file_compression/file_compression_2.db3.zstd': 'f901849587b13805c045f4a1caf3760a984e79ac',
    'file_compression/file_compression_3.db3.zstd': '53c962965d0b9dae453426c265af925eb3538f46',
    'message_compression/message_compression_0.db3': 'cb496d68a3a31c2965e53bf6cbd5738b67719d2e',
    'message_compression/message_compression_1.db3': 'fe3aba22e7ff7ed45aedbf1be9a2fe08ca6a4f9c',
    'message_compression/message_compression_2.db3': '11a87eb30c0f47398c50b9cdc30c06ac15b9da80',
    'message_compression/message_compression_3.db3': '9b189dfa134be5ea501d81e28b8c103401e29ae0',
    'target_metadata/file_compression/metadata.yaml': '764e22a4c1057ac1acb9701ce78d6e771f0e0611',
    'target_metadata/message_compression/metadata.yaml':
        '147265e2c70c18ae8bfe284f5abb1b4fce93c1f0',
}


def test_the_compressed_fixtures_are_rosbag2s_files_unchanged_with_source_and_licence():
    def blob(data):
        return hashlib.sha1(b'blob %d\0' % len(data) + data).hexdigest()
    assert {str(p.relative_to(ROSBAG2)): blob(p.read_bytes())
            for p in sorted(ROSBAG2.rglob('*')) if p.is_file()} == ROSBAG2_BLOBS
    text = (HERE / 'data' / 'README.md').read_text()
    assert 'ros2/rosbag2' in text and 'Apache License 2.0' in text
    for name in ROSBAG2_BAGS:
        assert f'rosbag2_compressed_bags/{name}/' in text


@pytest.mark.parametrize('name', ROSBAG2_BAGS)
def test_rosbag2s_compressed_bags_read_every_message(rosbag2_bag, scratch_root, name):
    bag_dir = rosbag2_bag(name)
    before = digest(bag_dir)
    counts, numbers = {}, []
    with Bag(bag_dir) as bag:
        assert bag.compression == Compression(name.split('_')[0], 'zstd')
        for msg in bag.messages():
            counts[msg.topic] = counts.get(msg.topic, 0) + 1
            if msg.topic == '/topic':
                text = STORE.deserialize_cdr(msg.data, STRING).data
                assert text.startswith('Hello, world! ')
                numbers.append(int(text.rsplit(' ', 1)[1]))
        # file mode: decompressed copies under $TMPDIR only, never beside the bag
        assert (name == 'file_compression') == bool(list(scratch_root.rglob('*.db3')))
    assert counts == {t: n for t, n in target_counts(name).items() if n}
    assert numbers == list(range(numbers[0], numbers[0] + len(numbers)))   # none lost
    assert digest(bag_dir) == before and not list(scratch_root.iterdir())   # cleaned up


@pytest.mark.parametrize('name', ROSBAG2_BAGS)
def test_info_on_rosbag2s_compressed_bags(rosbag2_bag, name, capsys):
    bag_dir = rosbag2_bag(name)
    summary = bag_summary(bag_dir)
    assert summary.problems == ()                 # every file's own count checked
    assert {t.name: t.count for t in summary.topics} == target_counts(name)
    assert info_main([str(bag_dir)]) == 0
    out = capsys.readouterr().out
    assert f'Compression:       zstd, {name.split("_")[0]} mode' in out
    assert 'Warning' not in out
    assert export_main([str(bag_dir), '--out', str(bag_dir.parent / 'x.csv')]) == 1
    assert 'has no topic to export' in capsys.readouterr().err     # only String and Log


@pytest.mark.parametrize('with_metadata', [True, False])
@pytest.mark.parametrize('name', ROSBAG2_BAGS)
def test_repair_of_rosbag2s_compressed_bags_keeps_files_and_compression(
        rosbag2_bag, name, with_metadata, capsys):
    """Without metadata.yaml the compression is found in the files.

    That is how rosbag2's own reindex test ships them: `.zstd` names, or payloads that are
    all zstd frames.
    """
    bag_dir = rosbag2_bag(name, with_metadata)
    before = storage_digest(bag_dir)
    given = (bag_dir / 'metadata.yaml').read_bytes() if with_metadata else None
    assert repair_main([str(bag_dir)]) == 0
    out = capsys.readouterr().out
    assert storage_digest(bag_dir) == before                       # same set, same bytes
    assert out.count('(unchanged)') == 4 and 'recovered' not in out
    if with_metadata:          # rosbag2's own metadata says what the files hold: healthy
        assert 'healthy, nothing changed' in out
        assert (bag_dir / 'metadata.yaml').read_bytes() == given
        assert not list(bag_dir.glob('metadata.yaml.*'))
        return
    meta = read_metadata(bag_dir)
    mode = name.split('_')[0]
    assert (meta['compression_mode'], meta['compression_format']) == (mode.upper(), 'zstd')
    assert {t['topic_metadata']['name']: t['message_count']
            for t in meta['topics_with_message_count']} == target_counts(name)
    assert meta['relative_file_paths'] == sorted(before)
    assert [f['path'] for f in meta['files']] == [split_compressed_name(p)[0]
                                                   for p in sorted(before)]
    assert not [p for p in bag_dir.iterdir() if p.is_dir()]
    text = (bag_dir / 'metadata.yaml').read_text()
    assert repair_bag(bag_dir).message_count == sum(target_counts(name).values())
    assert (bag_dir / 'metadata.yaml').read_text() == text          # again: the same
    with Bag(bag_dir) as bag:
        assert sum(1 for _ in bag.messages()) == sum(target_counts(name).values())


# -- written here: both modes, both storages -------------------------------------------------
@pytest.mark.parametrize('storage, mode', MODES)
def test_round_trip_reads_back_with_three_readers(tmp_path, scratch_root, storage, mode):
    bag_dir = tmp_path / 'bag'
    written = write_compressed(bag_dir, storage, mode)
    ext = {'mcap': '.mcap', 'sqlite3': '.db3'}[storage]
    names = [f'bag_{i}{ext}' for i in range(4)]
    meta = read_metadata(bag_dir)
    assert (meta['compression_mode'], meta['compression_format']) == (mode.upper(), 'zstd')
    stored = [n + '.zstd' for n in names] if mode == 'file' else names
    assert meta['relative_file_paths'] == stored
    assert [f['path'] for f in meta['files']] == names          # rosbag2: the storage name
    assert sorted(p.name for p in bag_dir.iterdir()) == sorted(stored + ['metadata.yaml'])
    with Bag(bag_dir) as bag:                                    # this package
        assert [m.data for m in bag.messages()] == written
    with AnyReader([bag_dir], default_typestore=STORE) as reader:   # rosbags
        assert [reader.deserialize(d, c.msgtype).data for c, _, d in reader.messages()] \
            == [float(i) for i in range(40)]
    assert not list(scratch_root.iterdir())
    codec = MessageCodec()
    for name in stored:
        path = bag_dir / name
        if mode == 'file':                     # one zstd stream holding a whole storage file
            plain = tmp_path / name[:-5]
            decompress_file(path, plain)
            path = plain
        if storage == 'mcap':                  # the mcap library reads the container
            with path.open('rb') as stream:
                reader = make_reader(stream, validate_crcs=True)
                datas = [m.data for _s, c, m in reader.iter_messages()]
                assert reader.get_summary().schemas and \
                    [c.message_encoding for c in reader.get_summary().channels.values()] == ['cdr']
        else:
            conn = sqlite3.connect(f'file:{path}?mode=ro&immutable=1', uri=True)
            datas = [row[0] for row in conn.execute('SELECT data FROM messages ORDER BY id')]
            conn.close()
        assert len(datas) == 10
        if mode == 'message':                  # each payload one zstd frame of the CDR bytes
            assert all(codec.decompress(d) in written for d in datas)
        else:
            assert all(bytes(d) in written for d in datas)


def test_message_mode_size_split_counts_compressed_bytes(tmp_path):
    """As rosbag2 splits by the storage file's size: what is stored, compressed."""
    def text(i):
        return string_msg('a' * 20_000 + str(i))
    for mode in ('none', 'message'):
        write_compressed(tmp_path / mode, 'mcap', mode, n=20, payload=text,
                         max_duration_s=None, max_size_bytes=100_000)
    assert len(read_metadata(tmp_path / 'none')['relative_file_paths']) == 4
    assert len(read_metadata(tmp_path / 'message')['relative_file_paths']) == 1


@pytest.mark.node
@pytest.mark.parametrize('storage, mode', [('mcap', 'message'), ('sqlite3', 'file')])
def test_play_publishes_the_decompressed_messages(tmp_path, play_here, storage, mode):
    written = write_compressed(tmp_path / 'bag', storage, mode, n=20)
    result, received, _player = play_here(PlayOptions(str(tmp_path / 'bag'), rate=10.0))
    assert result.error is None and result.published == {'/a': 20}
    assert [d for _, d in received['/a']] == written


def test_export_reads_a_compressed_bag_like_a_plain_one(tmp_path, float_bag):
    float_bag(tmp_path / 'plain', np.full(9, 0.1))
    float_bag(tmp_path / 'packed', np.full(9, 0.1), compression=Compression('message', 'zstd'))
    for name in ('plain', 'packed'):
        assert export_main([str(tmp_path / name), '--out', str(tmp_path / f'{name}.csv')]) == 0
    assert (tmp_path / 'packed.csv').read_text() == (tmp_path / 'plain.csv').read_text()
    assert [v.data for _t, _s, v in decoded_messages(tmp_path / 'packed')] == \
        [float(i) for i in range(10)]


# -- damage, unknown formats, killed recordings ----------------------------------------------
def test_a_corrupt_message_payload_stops_reading_with_one_line_and_repair_reports_it(
        tmp_path, capsys):
    bag_dir = tmp_path / 'bag'
    write_compressed(bag_dir, 'sqlite3', 'message', n=10, max_duration_s=None)
    db3 = bag_dir / 'bag_0.db3'
    conn = sqlite3.connect(db3)
    blob = bytearray(conn.execute('SELECT data FROM messages WHERE id = 4').fetchone()[0])
    blob[-6] ^= 0xFF
    conn.execute('UPDATE messages SET data = ? WHERE id = 4', (bytes(blob),))
    conn.commit()
    conn.close()
    with Bag(bag_dir) as bag, pytest.raises(BagError) as info:
        list(bag.messages())
    message = str(info.value)
    assert message.startswith(f'{db3}: the message on /a at {T0_NS + 300_000_000} ns does '
                              'not decompress (zstd:') and '\n' not in message
    assert export_main([str(bag_dir), '--out', str(tmp_path / 'x.csv')]) == 1
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'does not decompress' in err and 'Traceback' not in err
    before = storage_digest(bag_dir)
    report = repair_bag(bag_dir)                         # the file opens: left as it is
    assert storage_digest(bag_dir) == before and report.message_count == 10
    line = report.files[0].line()
    assert 'ok, 10 messages (unchanged); 1 compressed message(s) do not decompress' in line
    assert read_metadata(bag_dir)['compression_mode'] == 'MESSAGE'


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_a_cut_off_compressed_file_is_one_line_and_repair_keeps_its_readable_part(
        tmp_path, storage, capsys):
    """Random 20 kB strings (incompressible), an mcap chunk (or sqlite3 commit) per 5."""
    rng = np.random.default_rng(7)
    texts = [rng.bytes(10_000).hex() for _ in range(40)]
    bag_dir = tmp_path / 'bag'
    written = write_compressed(bag_dir, storage, 'file', n=40, flush_every=5,
                               payload=lambda i: string_msg(texts[i]), max_duration_s=None)
    path = bag_dir / f'bag_0{".mcap" if storage == "mcap" else ".db3"}.zstd'
    original = path.read_bytes()
    path.write_bytes(original[:int(len(original) * 0.7)])
    with pytest.raises(BagError) as info:
        Bag(bag_dir)
    assert str(info.value).startswith(f'{path}: damaged compressed file (zstd: cut off')
    assert info_main([str(bag_dir)]) == 0
    assert f'Warning: {path}: damaged compressed file' in capsys.readouterr().out
    cut = path.read_bytes()
    report = repair_bag(bag_dir)
    assert (bag_dir / (path.name + '.damaged')).read_bytes() == cut    # copied aside first
    recovered = report.recovered[0].info.message_count
    assert 0 < recovered < 40 and report.compression == Compression('file', 'zstd')
    assert 'damaged compressed file' in report.files[0].line()
    meta = read_metadata(bag_dir)
    assert meta['relative_file_paths'] == [path.name] and meta['message_count'] == recovered
    with Bag(bag_dir) as bag:                      # recovered, compressed whole again
        assert [m.data for m in bag.messages()] == written[:recovered]


def test_an_unknown_compression_format_is_one_line_everywhere(tmp_path, float_bag, capsys):
    bag_dir = tmp_path / 'bag'
    write_compressed(bag_dir, 'mcap', 'message', n=5)
    path = bag_dir / 'metadata.yaml'
    path.write_text(path.read_text().replace('compression_format: zstd',
                                             'compression_format: lz4'))
    before = digest(bag_dir)
    with pytest.raises(BagError, match=r"metadata.yaml: compression format 'lz4' is not "
                                       'supported'):
        Bag(bag_dir)
    assert export_main([str(bag_dir), '--out', str(tmp_path / 'x.csv')]) == 1
    assert info_main([str(bag_dir)]) == 0              # metadata shown, files not checked
    assert repair_main([str(bag_dir)]) == 1             # would drop the compression: refused
    out, err = capsys.readouterr()
    assert 'Compression:       lz4, message mode' in out
    assert "Warning: " in out and 'the storage files were not checked' in out
    assert err.count('\n') == 2 and "'lz4' is not supported" in err and 'Traceback' not in err
    assert digest(bag_dir) == before


def test_a_recording_killed_in_file_mode_is_repaired_compressed(tmp_path):
    """SIGKILL: the finished files are .zstd next to metadata.yaml, the open one plain.

    The open one stays in its folder up to the last flush; repair adds it compressed like
    the others.
    """
    bag_dir = tmp_path / 'bag'
    writer = SplitBagWriter(bag_dir, 'sqlite3', max_duration_s=1.0,
                            compression=Compression('file', 'zstd'))
    writer.open()
    writer.add_topic(TopicInfo('/a', FLOAT64, (RELIABLE,)))
    for i in range(25):
        writer.write('/a', T0_NS + i * 100_000_000, float_msg(i))
        if i == 22:
            writer.flush()
    # abandoned: no close()
    with Bag(bag_dir) as bag:
        assert len(list(bag.messages())) == 20
    before = storage_digest(bag_dir)
    report = repair_bag(bag_dir)
    assert [r.name for r in report.recovered] == ['bag_2/bag_2.db3']
    assert report.message_count == 23
    after = storage_digest(bag_dir)
    assert {k: after[k] for k in before} == before
    assert set(after) - set(before) == {'bag_2.db3.zstd'}
    assert read_metadata(bag_dir)['relative_file_paths'] == [
        'bag_0.db3.zstd', 'bag_1.db3.zstd', 'bag_2.db3.zstd']
    with AnyReader([bag_dir], default_typestore=STORE) as reader:
        assert [reader.deserialize(d, c.msgtype).data for c, _, d in reader.messages()] == \
            [float(i) for i in range(23)]
