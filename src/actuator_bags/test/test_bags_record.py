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

"""Process-level tests of `record`: the real executable, stopped by SIGINT/SIGTERM/SIGKILL.

The publisher side counts what it published; a reliable publisher's
wait_for_all_acked() is the condition that the recorder's subscription holds
every message before the signal is sent. Images are published as the
project's camera publishes them (REP 2003: reliable, volatile, keep last 2),
so a recorder that fell two frames behind would lose one.
"""

import os
import re
import resource
import signal
import subprocess

import numpy as np
import pytest
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import Float64, String

from actuator_bags.bag_format import read_metadata
from actuator_bags.bag_reader import Bag
from actuator_bags.bag_repair import repair_bag
from actuator_ros_utils.executables import resolve_executable

pytestmark = pytest.mark.process

# Deep enough that a burst of test messages is never replaced in the writer's own history.
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
IMAGE_PUB = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)


def start_recorder(*args, preexec_fn=None):
    exe = resolve_executable('actuator_bags', 'record')
    return subprocess.Popen([exe, *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=preexec_fn)


def stop(proc, sig=signal.SIGINT, timeout_s=20.0):
    """Send `sig`, then collect the output as finish() does."""
    if proc.poll() is None:
        proc.send_signal(sig)
    return finish(proc, timeout_s)


def finish(proc, timeout_s=30.0):
    """Wait for a process that should exit by itself; kill it if it does not."""
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    return proc.returncode, out, err


def read_back(bag):
    """Map recorded topic -> [(timestamp, value)]: Float64 data, String text, Image frame_id."""
    from rclpy.serialization import deserialize_message
    classes = {'std_msgs/msg/Float64': (Float64, lambda m: m.data),
               'std_msgs/msg/String': (String, lambda m: m.data),
               'sensor_msgs/msg/Image': (Image, lambda m: int(m.header.frame_id))}
    out = {}
    with Bag(bag) as reader:
        for msg in reader.messages():
            cls, value = classes[msg.msgtype]
            out.setdefault(msg.topic, []).append(
                (msg.timestamp_ns, value(deserialize_message(msg.data, cls))))
    return out


def values(recorded, topic):
    return [v for _, v in recorded.get(topic, [])]


def frame(i, height=480, width=640):
    img = Image(height=height, width=width, encoding='rgb8', step=3 * width,
                data=bytes([i % 256]) * (height * 3 * width))
    img.header.frame_id = str(i)
    return img


@pytest.fixture
def publisher_node(ros_context):
    context, executor, spin_until = ros_context
    import rclpy
    node = rclpy.create_node('bags_test_publisher', context=context)
    executor.add_node(node)
    return node, spin_until


def recorder_subscription(node, topic):
    infos = [i for i in node.get_subscriptions_info_by_topic(topic)
             if i.node_name == 'recorder']
    return infos[0].qos_profile if infos else None


@pytest.mark.parametrize('storage, sig, compression', [
    ('mcap', signal.SIGINT, 'none'), ('sqlite3', signal.SIGTERM, 'none'),
    ('mcap', signal.SIGINT, 'message'), ('sqlite3', signal.SIGINT, 'file')])
def test_stopped_recording_has_every_message_with_qos_adapted(tmp_path, publisher_node,
                                                              storage, sig, compression):
    """Compressed too: zstd on every 640x480 frame in the recorder's callback loses none.

    In file mode the last file is compressed after the signal.
    """
    node, spin_until = publisher_node
    latched = node.create_publisher(String, 'test_rec/latched', LATCHED)
    latched.publish(String(data='set before the recorder started'))
    bag = tmp_path / 'bag'
    packing = [] if compression == 'none' else ['--compression-mode', compression,
                                                '--compression-format', 'zstd']
    proc = start_recorder('test_rec/value', 'test_rec/image', 'test_rec/latched',
                          'test_rec/best_effort', '-o', bag, '-s', storage, *packing)
    try:
        pub = node.create_publisher(Float64, 'test_rec/value', RELIABLE)
        img_pub = node.create_publisher(Image, 'test_rec/image', IMAGE_PUB)
        be_pub = node.create_publisher(Float64, 'test_rec/best_effort', BEST_EFFORT)
        pubs = (pub, img_pub, be_pub, latched)
        assert spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs), 20.0)
        published = np.arange(300) * 0.5
        for i, value in enumerate(published):
            pub.publish(Float64(data=float(value)))
            if i % 10 == 0:                           # 30 full frames at about 30 Hz
                img_pub.publish(frame(i // 10))
                be_pub.publish(Float64(data=float(i)))
                spin_until(lambda: False, 1 / 30)
        for p in (pub, img_pub, latched):
            assert p.wait_for_all_acked(Duration(seconds=10))
        reliability = {t: recorder_subscription(node, f'/test_rec/{t}').reliability
                       for t in ('value', 'image', 'best_effort', 'latched')}
        durability = recorder_subscription(node, '/test_rec/latched').durability
        code, out, err = stop(proc, sig)
    finally:
        stop(proc, signal.SIGKILL)
    assert code == 0, err
    recorded = read_back(bag)
    assert values(recorded, '/test_rec/value') == published.tolist()
    assert values(recorded, '/test_rec/image') == list(range(30))      # no frame lost
    assert values(recorded, '/test_rec/latched') == ['set before the recorder started']
    assert 0 < len(values(recorded, '/test_rec/best_effort')) <= 30
    # rosbag2's adaptation: best effort only where a publisher offers only that, transient
    # local where every publisher is
    assert reliability == {'value': ReliabilityPolicy.RELIABLE,
                           'image': ReliabilityPolicy.RELIABLE,
                           'best_effort': ReliabilityPolicy.BEST_EFFORT,
                           'latched': ReliabilityPolicy.RELIABLE}
    assert durability == DurabilityPolicy.TRANSIENT_LOCAL
    meta = read_metadata(bag)
    assert meta['message_count'] == sum(len(v) for v in recorded.values())
    assert meta['compression_mode'] == ('' if compression == 'none' else compression.upper())
    assert [p.endswith('.zstd') for p in meta['relative_file_paths']] == [compression == 'file']
    offered = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles'][0]
               for t in meta['topics_with_message_count']}
    assert offered['/test_rec/best_effort']['reliability'] == 'best_effort'
    assert offered['/test_rec/latched']['durability'] == 'transient_local'
    assert offered['/test_rec/image']['reliability'] == 'reliable'
    stamps = [s for s, _ in recorded['/test_rec/value']]
    assert stamps == sorted(stamps) and abs(stamps[0] * 1e-9 - node.get_clock().now(
    ).nanoseconds * 1e-9) < 60                                   # receive times, wall clock
    assert f'wrote {meta["message_count"]} messages' in out


def test_killed_recording_is_readable_to_its_last_finished_file_and_repaired(
        tmp_path, publisher_node):
    node, spin_until = publisher_node
    bag = tmp_path / 'bag'
    proc = start_recorder('test_kill/value', '-o', bag, '-d', '0.3', '--flush-period-s', '0.2')
    try:
        pub = node.create_publisher(Float64, 'test_kill/value', RELIABLE)
        assert spin_until(lambda: pub.get_subscription_count() > 0, 20.0)
        sent = []

        def two_files_done():     # the recorder has finished at least two files
            try:
                return len(read_metadata(bag)['relative_file_paths']) >= 2
            except Exception:  # noqa: BLE001 - metadata may be mid-rename
                return False
        i = 0
        while not two_files_done() and i < 3000:
            pub.publish(Float64(data=float(i)))
            sent.append(float(i))
            i += 1
            spin_until(lambda: False, 0.005)
        assert two_files_done(), 'the recorder never finished a file'
        assert pub.wait_for_all_acked(Duration(seconds=10))
        code, _out, _err = stop(proc, signal.SIGKILL)
    finally:
        stop(proc, signal.SIGKILL)
    assert code == -signal.SIGKILL
    finished = values(read_back(bag), '/test_kill/value')     # readable without any repair
    assert len(finished) == read_metadata(bag)['message_count'] > 0
    assert finished == sent[:len(finished)]
    report = repair_bag(bag)
    repaired = values(read_back(bag), '/test_kill/value')
    assert repaired == sent[:len(repaired)] and len(repaired) >= len(finished)
    assert report.message_count == len(repaired)


def test_regex_excluded_types_and_image_decimation(tmp_path, publisher_node):
    node, spin_until = publisher_node
    bag = tmp_path / 'bag'
    proc = start_recorder('--regex', '^/test_rx/', '--image-decimation', '3',
                          '--exclude-topic-types', 'std_msgs/msg/String', '-o', bag)
    try:
        wanted = node.create_publisher(Float64, 'test_rx/value', RELIABLE)
        other = node.create_publisher(Float64, 'test_other/value', RELIABLE)
        text = node.create_publisher(String, 'test_rx/text', RELIABLE)
        images = node.create_publisher(Image, 'test_rx/image', RELIABLE)
        assert spin_until(lambda: wanted.get_subscription_count() > 0
                          and images.get_subscription_count() > 0, 20.0)
        for i in range(10):
            wanted.publish(Float64(data=float(i)))
            other.publish(Float64(data=float(i)))
            text.publish(String(data=str(i)))
            images.publish(frame(i, 2, 2))
        assert wanted.wait_for_all_acked(Duration(seconds=10))
        assert images.wait_for_all_acked(Duration(seconds=10))
        assert text.get_subscription_count() == 0 and other.get_subscription_count() == 0
        code, out, err = stop(proc)
    finally:
        stop(proc, signal.SIGKILL)
    assert code == 0, err
    recorded = read_back(bag)
    assert set(recorded) == {'/test_rx/value', '/test_rx/image'}
    assert values(recorded, '/test_rx/value') == [float(i) for i in range(10)]
    assert values(recorded, '/test_rx/image') == [0, 3, 6, 9]
    assert '/test_rx/image: 4 of 10 received' in out


def test_use_sim_time_stamps_messages_with_clock_time(tmp_path, publisher_node):
    from rosgraph_msgs.msg import Clock
    node, spin_until = publisher_node
    bag = tmp_path / 'bag'
    log = tmp_path / 'recorder.log'          # its log, read while it runs
    with log.open('w') as stream:
        proc = subprocess.Popen([resolve_executable('actuator_bags', 'record'),
                                 'test_sim/value', '-o', str(bag), '--use-sim-time'],
                                stdout=subprocess.PIPE, stderr=stream, text=True)
    try:
        pub = node.create_publisher(Float64, 'test_sim/value', RELIABLE)
        clock = node.create_publisher(Clock, '/clock', QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE))
        assert spin_until(lambda: pub.get_subscription_count() > 0
                          and clock.get_subscription_count() > 0, 20.0)
        for _ in range(3):                            # no /clock yet: not written
            pub.publish(Float64(data=-1.0))
        assert pub.wait_for_all_acked(Duration(seconds=10))
        tick = Clock()
        tick.clock.sec = 100                          # the simulation stands at 100 s
        node.create_timer(0.02, lambda: clock.publish(tick))
        assert spin_until(lambda: 'Time from /clock: 100.000 s' in log.read_text(), 20.0), \
            log.read_text()
        for i in range(5):
            pub.publish(Float64(data=float(i)))
        assert pub.wait_for_all_acked(Duration(seconds=10))
        code, out, _ = stop(proc)
    finally:
        stop(proc, signal.SIGKILL)
    err = log.read_text()
    assert code == 0, err
    # The three sent before the /clock: acknowledged is not yet taken by the recorder's
    # callback, and on a loaded machine it may take some only after the clock arrived (then
    # they are written, at the clock's time). Those it took before are not written and
    # counted in its summary; nothing is written at time 0.
    early = re.search(r'(\d+) arrived before the first /clock and were not written', out)
    not_written = int(early.group(1)) if early else 0
    assert 0 <= not_written <= 3, out
    assert read_back(bag)['/test_sim/value'] == [(100 * 10**9, -1.0)] * (3 - not_written) + [
        (100 * 10**9, float(i)) for i in range(5)]


def test_a_full_disk_stops_the_sqlite3_recorder_with_one_line(tmp_path, publisher_node):
    """The recorder's files may not grow beyond 20 MB: what it wrote must match metadata.

    The limit is RLIMIT_FSIZE, above the 16 MB shared-memory segment of the Fast DDS
    profile.
    """
    limit = 20 * 2**20

    def limited():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    node, spin_until = publisher_node
    bag = tmp_path / 'bag'
    proc = start_recorder('test_full/image', '-o', bag, '-s', 'sqlite3',
                          '--flush-period-s', '0.1', preexec_fn=limited)
    try:
        pub = node.create_publisher(Image, 'test_full/image', RELIABLE)
        assert spin_until(lambda: pub.get_subscription_count() > 0, 20.0)
        i = 0
        while proc.poll() is None and i < 400:          # 400 x 120 kB = 48 MB at most
            pub.publish(frame(i, 200, 200))
            i += 1
            spin_until(lambda: proc.poll() is not None, 0.01)
        code, out, err = finish(proc)
    finally:
        stop(proc, signal.SIGKILL)
    assert code == 1, err
    lines = [line for line in err.splitlines() if line.startswith('record:')]
    assert len(lines) == 1 and 'Traceback' not in err
    assert lines[0].startswith(f'record: ERROR cannot write {bag / "bag_0" / "bag_0.db3"}: ')
    assert ': recording stopped; ' in lines[0]
    meta = read_metadata(bag)
    frames = values(read_back(bag), '/test_full/image')
    assert len(frames) == meta['message_count'] > 0 and frames == list(range(len(frames)))
    assert f'{len(frames)} messages are in the files metadata.yaml lists' in lines[0]


def test_refuses_to_overwrite_and_reports_unwritable_paths(tmp_path):
    existing = tmp_path / 'existing'
    existing.mkdir()
    (existing / 'keep.txt').write_text('mine')
    code, _out, err = finish(start_recorder('a', '-o', existing))
    assert code == 1 and 'exists already' in err
    assert os.listdir(existing) == ['keep.txt']
    blocker = tmp_path / 'file'
    blocker.write_text('')
    code, _out, err = finish(start_recorder('a', '-o', blocker / 'bag'))
    assert code == 1 and 'cannot create bag directory' in err


@pytest.mark.parametrize('args, message', [
    (['-o', 'x'], 'name topics, or use --all or --regex'),
    (['a', '-d', '-1'], '-d/--max-bag-duration: -1 is not in the valid range (>= 0.0)'),
    (['a', '-b', '1e6'], "-b/--max-bag-size: '1e6' is not a valid integer"),
    (['a', '--image-decimation', '0'], '--image-decimation: 0 is not in the valid range'),
    (['-e', '(', 'a'], "-e/--regex: '(' is not a valid regular expression"),
    (['a', '--exclude-regex', 'x'], 'need --all or --regex'),
    (['a', '--custom-data', 'novalue'], "'novalue' is not of the form KEY=VALUE"),
    (['a', '--compression-format', 'zstd'],
     'cannot specify --compression-format without --compression-mode file or message'),
    (['a', '--compression-mode', 'file'], '--compression-mode file needs --compression-format '
                                          'zstd'),
    (['a', '--compression-mode', 'chunk'], "argument --compression-mode: invalid choice: "
                                           "'chunk'"),
    (['a', '--compression-mode', 'message', '--compression-format', 'lz4'],
     "argument --compression-format: invalid choice: 'lz4'"),
])
def test_flags_are_checked_before_anything_starts(args, message, tmp_path, capsys,
                                                  monkeypatch):
    from actuator_bags.record import main
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_info:
        main(args)
    assert exit_info.value.code == 2 and message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_flags_map_onto_the_options():
    from actuator_bags.record import build_parser, options_from_args
    opts = options_from_args(build_parser().parse_args(
        ['a', '--topics', 'b', '-o', 'out', '-s', 'sqlite3', '-d', '2.5', '-b', '1000',
         '--use-sim-time', '--exclude-images', '--custom-data', 'run=1', 'who=me',
         '-p', '50', '--node-name', 'rec2']))
    assert opts.topics == ('a', 'b') and opts.output == 'out' and opts.storage == 'sqlite3'
    assert (opts.max_bag_duration_s, opts.max_bag_size) == (2.5, 1000) and opts.use_sim_time
    assert set(opts.exclude_topic_types) == {'sensor_msgs/msg/Image',
                                             'sensor_msgs/msg/CompressedImage'}
    assert opts.custom_data == {'run': '1', 'who': 'me'}
    assert (opts.polling_interval_ms, opts.node_name) == (50, 'rec2')
    assert opts.compression().compressed is False
    packed = options_from_args(build_parser().parse_args(
        ['a', '--compression-mode', 'message', '--compression-format', 'zstd']))
    assert (packed.compression().mode, packed.compression().format) == ('message', 'zstd')
