"""Process-level tests of `record`: the real executable, stopped by SIGINT/SIGTERM/SIGKILL.

The publisher side counts what it published; a reliable publisher's
wait_for_all_acked() is the condition that the recorder's subscription holds
every message before the signal is sent.
"""

import os
import signal
import subprocess

import numpy as np
import pytest
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import Image
from std_msgs.msg import Float64

from actuator_bringup.bag_format import read_metadata
from actuator_bringup.bag_repair import repair_bag
from actuator_bringup.executables import resolve_executable

# Deep enough that a burst of test messages is never replaced in the writer's own history.
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def start_recorder(*args):
    exe = resolve_executable('actuator_bringup', 'record')
    return subprocess.Popen([exe, *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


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


def read_values(bag):
    out = {}
    with AnyReader([bag]) as reader:
        for conn, _stamp, data in reader.messages():
            msg = reader.deserialize(data, conn.msgtype)
            value = msg.data if conn.msgtype == 'std_msgs/msg/Float64' \
                else int(msg.header.frame_id)
            out.setdefault(conn.topic, []).append(value)
    return out


@pytest.fixture
def publisher_node(ros_context):
    context, executor, spin_until = ros_context
    import rclpy
    node = rclpy.create_node('bringup_test_publisher', context=context)
    executor.add_node(node)
    return node, spin_until


def publish_floats(pub, values):
    for value in values:
        pub.publish(Float64(data=float(value)))


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_stopped_recording_has_every_published_message(tmp_path, publisher_node, sig):
    node, spin_until = publisher_node
    bag = tmp_path / 'bag'
    proc = start_recorder('test_rec/value', 'test_rec/image', '-o', bag)
    try:
        pub = node.create_publisher(Float64, 'test_rec/value', RELIABLE)
        img_pub = node.create_publisher(Image, 'test_rec/image', RELIABLE)
        assert spin_until(lambda: pub.get_subscription_count() > 0
                          and img_pub.get_subscription_count() > 0, 20.0), 'no recorder'
        published = np.arange(400) * 0.5
        frames = 0
        for i, value in enumerate(published):
            pub.publish(Float64(data=float(value)))
            if i % 20 == 0:
                img = Image(height=48, width=64, encoding='rgb8', step=192,
                            data=bytes([i % 256]) * (48 * 192))
                img.header.frame_id = str(frames)
                img_pub.publish(img)
                frames += 1
        assert pub.wait_for_all_acked(Duration(seconds=10))
        assert img_pub.wait_for_all_acked(Duration(seconds=10))
        code, out, err = stop(proc, sig)
    finally:
        stop(proc, signal.SIGKILL)
    assert code == 0, err
    values = read_values(bag)
    assert values['/test_rec/value'] == published.tolist()
    assert values['/test_rec/image'] == list(range(frames))
    assert read_metadata(bag)['message_count'] == len(published) + frames
    assert 'wrote 420 messages' in out


def test_killed_recording_is_readable_to_its_last_finished_file_and_repaired(
        tmp_path, publisher_node, wait):
    node, spin_until = publisher_node
    bag = tmp_path / 'bag'
    proc = start_recorder('test_kill/value', '-o', bag, '--max-duration-s', '0.3',
                          '--flush-period-s', '0.2')
    try:
        pub = node.create_publisher(Float64, 'test_kill/value', RELIABLE)
        assert spin_until(lambda: pub.get_subscription_count() > 0, 20.0)
        sent = []
        # Publish until the recorder has finished at least two files (metadata lists them).
        def two_files_done():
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
    finished = read_values(bag)['/test_kill/value']       # readable without any repair
    assert len(finished) == read_metadata(bag)['message_count'] > 0
    assert finished == sent[:len(finished)]
    report = repair_bag(bag)
    repaired = read_values(bag)['/test_kill/value']
    assert repaired == sent[:len(repaired)] and len(repaired) >= len(finished)
    assert report.message_count == len(repaired)


def test_regex_selects_topics_and_images_are_decimated(tmp_path, publisher_node):
    node, spin_until = publisher_node
    bag = tmp_path / 'bag'
    proc = start_recorder('--regex', '^/test_rx/', '--image-decimation', '3', '-o', bag)
    try:
        wanted = node.create_publisher(Float64, 'test_rx/value', RELIABLE)
        other = node.create_publisher(Float64, 'test_other/value', RELIABLE)
        images = node.create_publisher(Image, 'test_rx/image', RELIABLE)
        assert spin_until(lambda: wanted.get_subscription_count() > 0
                          and images.get_subscription_count() > 0, 20.0)
        for i in range(10):
            wanted.publish(Float64(data=float(i)))
            other.publish(Float64(data=float(i)))
            img = Image(height=2, width=2, encoding='rgb8', step=6, data=bytes(12))
            img.header.frame_id = str(i)
            images.publish(img)
        assert wanted.wait_for_all_acked(Duration(seconds=10))
        assert images.wait_for_all_acked(Duration(seconds=10))
        code, out, err = stop(proc)
    finally:
        stop(proc, signal.SIGKILL)
    assert code == 0, err
    values = read_values(bag)
    assert set(values) == {'/test_rx/value', '/test_rx/image'}
    assert values['/test_rx/value'] == [float(i) for i in range(10)]
    assert values['/test_rx/image'] == [0, 3, 6, 9]
    assert '/test_rx/image: 4 of 10 received' in out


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


def test_help_answers_without_ros():
    exe = resolve_executable('actuator_bringup', 'record')
    result = subprocess.run([exe, '--help'], capture_output=True, text=True, timeout=30)
    assert result.returncode == 0 and '--max-duration-s' in result.stdout
