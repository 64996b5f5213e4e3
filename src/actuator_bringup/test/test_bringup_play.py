"""`play`: order and timing of replay, measured on a subscriber; pure timing rules.

Measured: the spacing between consecutive receptions on a subscriber in this
test process versus the spacing of the recorded timestamps. On a loaded
2-core machine single wake-ups can be late by more than 5 ms, so the test
asserts robust statistics: the median spacing error and the 80th
percentile within 5 ms, the whole span within 5 % + 20 ms, and the order exact.
"""

import subprocess
import time

import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import Float64

from actuator_bringup.bag_format import TopicInfo, qos_from_values
from actuator_bringup.bag_writer import SplitBagWriter
from actuator_bringup.executables import resolve_executable
from actuator_bringup.playback import DeadlineClock, PlaybackTiming

STORE = get_typestore(Stores.ROS2_JAZZY)
FLOAT64 = 'std_msgs/msg/Float64'
T0_NS = 1_700_000_000_000_000_000


def make_bag(path, spacing_s, topic='/play_test/value', extra_topic=None):
    writer = SplitBagWriter(path, 'mcap')
    writer.open()
    writer.add_topic(TopicInfo(topic, FLOAT64, (qos_from_values(1, 10, 1, 2),)))
    if extra_topic:
        writer.add_topic(TopicInfo(extra_topic, FLOAT64, (qos_from_values(1, 10, 1, 2),)))
    stamps = T0_NS + np.round(np.concatenate([[0.0], np.cumsum(spacing_s)]) * 1e9).astype(int)
    for i, stamp in enumerate(stamps):
        data = STORE.serialize_cdr(STORE.types[FLOAT64](data=float(i)), FLOAT64)
        writer.write(topic, int(stamp), data)
        if extra_topic:
            writer.write(extra_topic, int(stamp) + 1, data)
    writer.close()
    return (stamps - stamps[0]) * 1e-9


def play_and_receive(ros_context, bag, topic, *args, expected):
    context, executor, spin_until = ros_context
    import rclpy
    node = rclpy.create_node('play_test_sub', context=context)
    executor.add_node(node)
    received = []
    node.create_subscription(Float64, topic,
                             lambda m: received.append((time.monotonic(), m.data)),
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    exe = resolve_executable('actuator_bringup', 'play')
    proc = subprocess.Popen([exe, str(bag), '--wait-for-subscribers', '20', *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        spin_until(lambda: len(received) >= expected or proc.poll() is not None, 40.0)
        spin_until(lambda: len(received) >= expected, 3.0)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    return received, out


@pytest.mark.parametrize('rate', [1.0, 2.0])
def test_replay_keeps_order_and_spacing(tmp_path, ros_context, rate):
    rng = np.random.default_rng(3)
    spacing = rng.uniform(0.02, 0.08, size=39)              # 40 messages over ~2 s
    offsets = make_bag(tmp_path / 'bag', spacing)
    received, out = play_and_receive(ros_context, tmp_path / 'bag', '/play_test/value',
                                     '--rate', rate, expected=40)
    assert [v for _, v in received] == [float(i) for i in range(40)]
    assert 'published 40 messages' in out
    got = np.diff([t for t, _ in received])
    want = np.diff(offsets) / rate
    error_ms = np.abs(got - want) * 1e3
    print(f'rate {rate}: spacing error median {np.median(error_ms):.2f} ms, '
          f'p80 {np.percentile(error_ms, 80):.2f} ms, max {error_ms.max():.2f} ms')
    assert np.median(error_ms) < 5.0, error_ms
    assert np.percentile(error_ms, 80) < 5.0, error_ms
    span = received[-1][0] - received[0][0]
    assert abs(span - offsets[-1] / rate) < 0.05 * offsets[-1] / rate + 0.02


def test_topics_and_start_offset_select_what_is_played(tmp_path, ros_context):
    make_bag(tmp_path / 'bag', np.full(19, 0.05), extra_topic='/play_test/other')
    # 20 messages 50 ms apart: from 0.5 s on, messages 10..19 remain.
    received, out = play_and_receive(ros_context, tmp_path / 'bag', '/play_test/value',
                                     '--topics', '/play_test/value', '--start-offset', 0.5,
                                     expected=10)
    assert [v for _, v in received] == [float(i) for i in range(10, 20)]
    assert 'published 10 messages' in out


def test_unknown_topic_and_missing_bag_are_errors(tmp_path):
    make_bag(tmp_path / 'bag', np.full(3, 0.01))
    exe = resolve_executable('actuator_bringup', 'play')
    result = subprocess.run([exe, str(tmp_path / 'bag'), '--topics', '/nope'],
                            capture_output=True, text=True, timeout=30)
    assert result.returncode == 1 and 'not in the bag' in result.stderr
    result = subprocess.run([exe, str(tmp_path / 'missing')], capture_output=True, text=True,
                            timeout=30)
    assert result.returncode == 1 and 'no metadata.yaml' in result.stderr


@pytest.mark.parametrize('offset_s, rate, stamp_s, due', [
    (0.0, 1.0, 1.5, 1.5), (0.0, 2.0, 1.5, 0.75), (1.0, 1.0, 1.5, 0.5),
    (1.0, 0.5, 1.5, 1.0), (1.0, 1.0, 0.5, None)])
def test_playback_timing(offset_s, rate, stamp_s, due):
    timing = PlaybackTiming(bag_start_ns=10**18, start_offset_s=offset_s, rate=rate)
    got = timing.due_s(10**18 + int(stamp_s * 1e9))
    assert got == pytest.approx(due) if due is not None else got is None


def test_playback_timing_rejects_bad_values():
    with pytest.raises(ValueError, match='rate'):
        PlaybackTiming(0, rate=0.0)
    with pytest.raises(ValueError, match='offset'):
        PlaybackTiming(0, start_offset_s=-1.0)


def test_deadline_clock_does_not_accumulate_delays():
    now = [0.0]
    sleeps = []

    def sleep(dt):
        sleeps.append(dt)
        now[0] += dt + 0.004          # every sleep overshoots by 4 ms

    clock = DeadlineClock(clock=lambda: now[0], sleep=sleep)
    clock.start()
    for k in range(1, 101):
        assert clock.wait_until(0.01 * k)
    # 100 waits with a 4 ms overshoot each: still within one overshoot of the last deadline.
    assert now[0] - 1.0 < 0.006
