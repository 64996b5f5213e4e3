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

"""Check `play`: order, timing, selection, loop and /clock, measured on a subscriber.

Also the executable's errors, and the pure timing and QoS rules.

Playback tests run the player in this process (`play_here`): it starts only
once publisher and subscriber have matched on both sides, so no result
depends on discovery speed. Timing is measured as each reception's lateness
behind its deadline (the player's start + recorded offset / rate): never
negative, whatever the load; a loaded machine can wake single messages late,
so only the median and the last message (no accumulation) get bounds,
generous ones (the figures are printed).
"""

import subprocess

import numpy as np
import pytest
from rosbags.interfaces import QosTime

from actuator_bags.bag_format import qos_from_values
from actuator_bags.play import build_parser, options_from_args
from actuator_bags.playback import (ClockTicks, DeadlineClock, OfferQos, PlaybackTiming,
                                    playback_qos)
from actuator_bags.player import PlayOptions
from actuator_ros_utils.executables import resolve_executable

T0_NS = 1_700_000_000_000_000_000


def values(received, topic):
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64
    return [deserialize_message(d, Float64).data for _, d in received[topic]]


@pytest.mark.node
@pytest.mark.parametrize('rate', [1.0, 2.0])
def test_replay_keeps_order_and_timing(tmp_path, float_bag, play_here, rate):
    """Each message is received at or after its deadline, the typical one within a few ms.

    Never early is a property load cannot break; and delays do not add up.
    """
    spacing = np.random.default_rng(3).uniform(0.02, 0.08, size=39)   # 40 messages, ~2 s
    offsets = float_bag(tmp_path / 'bag', spacing)
    result, received, _ = play_here(PlayOptions(str(tmp_path / 'bag'), rate=rate))
    assert values(received, '/a') == [float(i) for i in range(40)]
    assert result.published == {'/a': 40} and result.error is None
    late_ms = (np.array([t for t, _ in received['/a']]) - result.started_s
               - offsets / rate) * 1e3
    print(f'rate {rate}: lateness median {np.median(late_ms):.2f} ms, '
          f'p80 {np.percentile(late_ms, 80):.2f} ms, max {late_ms.max():.2f} ms')
    assert late_ms.min() >= 0.0, late_ms
    assert np.median(late_ms) < 20.0, late_ms
    assert np.median(late_ms[-10:]) < 20.0, late_ms          # no accumulated delay


@pytest.mark.node
def test_topics_and_start_offset_select_what_is_played(tmp_path, float_bag, play_here):
    # 20 messages 50 ms apart on /a and /b: from 0.5 s on, messages 10..19 remain.
    float_bag(tmp_path / 'bag', np.full(19, 0.05), topics=('/a', '/b'))
    result, received, player = play_here(PlayOptions(str(tmp_path / 'bag'), topics=('/a',),
                                                     start_offset_s=0.5, rate=4.0))
    assert list(player.publishers) == ['/a']
    assert values(received, '/a') == [float(i) for i in range(10, 20)]
    assert result.published == {'/a': 10} and not result.warnings


@pytest.mark.node
def test_loop_plays_the_bag_again(tmp_path, float_bag, play_here):
    float_bag(tmp_path / 'bag', np.full(4, 0.01))
    result, received, _ = play_here(PlayOptions(str(tmp_path / 'bag'), loop=True),
                                    should_stop=lambda r: len(r['/a']) >= 15)
    got = values(received, '/a')
    assert len(got) >= 15 and got[:15] == [float(i % 5) for i in range(15)]


@pytest.mark.node
def test_clock_publishes_the_bag_time_for_use_sim_time_nodes(tmp_path, float_bag, play_here,
                                                             ros_context):
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    context, executor, spin_until = ros_context
    offsets = float_bag(tmp_path / 'bag', np.full(10, 0.05))        # 0.5 s of bag time
    node = rclpy.create_node('sim_time_node', context=context, parameter_overrides=[
        Parameter('use_sim_time', Parameter.Type.BOOL, True)])
    executor.add_node(node)
    clocks = []
    node.create_subscription(Clock, '/clock', lambda m: clocks.append(
        m.clock.sec * 10**9 + m.clock.nanosec), QoSProfile(
            depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
    result, received, player = play_here(PlayOptions(str(tmp_path / 'bag'), clock_hz=100.0))
    assert spin_until(lambda: node.get_clock().now().nanoseconds > 0, 5.0)
    assert len(values(received, '/a')) == 11
    assert offsets[-1] == pytest.approx(0.5)
    assert result.clock_messages == 51                 # 0, 10, ..., 500 ms of bag time
    since_ns = np.array(clocks) - T0_NS                # (best effort: maybe not every one)
    assert len(clocks) > 0 and np.all(np.diff(since_ns) > 0)
    assert np.all(since_ns % 10_000_000 == 0) and 0 <= since_ns.min() <= since_ns.max() \
        <= 500_000_000
    # The node's time is a /clock the player sent (its own subscription, best effort too, may
    # have got one the test's missed: so on the same 10 ms grid of bag time, not in `clocks`).
    now_ns = node.get_clock().now().nanoseconds - T0_NS
    assert now_ns % 10_000_000 == 0 and 0 <= now_ns <= 500_000_000, now_ns


@pytest.mark.node
def test_a_type_that_is_not_installed_is_skipped_and_the_rest_plays(tmp_path, float_bag,
                                                                    play_here):
    float_bag(tmp_path / 'bag', np.full(5, 0.01), topics=('/a', '/b'),
              types={'/b': 'no_such_pkg/msg/Thing'})
    result, received, player = play_here(PlayOptions(str(tmp_path / 'bag')))
    assert list(player.publishers) == ['/a'] and values(received, '/a') == [0.0, 1, 2, 3, 4, 5]
    assert list(result.skipped) == ['/b']
    assert result.warnings == [
        "skipping topic /b (no_such_pkg/msg/Thing): type 'no_such_pkg/msg/Thing' is not "
        "installed: the ament index lists no interface package 'no_such_pkg'"]


# -- the executable ----------------------------------------------------------------------------
def run_play(*args, timeout_s=60):
    exe = resolve_executable('actuator_bags', 'play')
    return subprocess.run([exe, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout_s, stdin=subprocess.DEVNULL)


@pytest.mark.process
def test_executable_plays_to_a_late_subscriber_and_names_what_it_skips(tmp_path, float_bag,
                                                                       ros_context):
    """A transient-local recording: the player's publisher keeps the messages.

    So the subscriber gets all of them however late its side of discovery completes.
    """
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64
    context, executor, spin_until = ros_context
    latched = qos_from_values(1, 10, 1, 1)
    float_bag(tmp_path / 'bag', np.full(7, 0.01), topics=('/play_exe/a', '/play_exe/b'),
              qos=latched, types={'/play_exe/b': 'this/msg/Foo'})
    node = rclpy.create_node('play_exe_sub', context=context)
    executor.add_node(node)
    got = []
    node.create_subscription(Float64, '/play_exe/a', lambda m: got.append(m.data), QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    exe = resolve_executable('actuator_bags', 'play')
    proc = subprocess.Popen([exe, str(tmp_path / 'bag'), '--wait-for-subscribers', '20'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        spin_until(lambda: len(got) >= 8 or proc.poll() is not None, 40.0)
        spin_until(lambda: len(got) >= 8, 5.0)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    assert got == [float(i) for i in range(8)]
    assert 'published 8 messages (/play_exe/a: 8)' in out
    assert err.strip() == ("play: WARNING skipping topic /play_exe/b (this/msg/Foo): type "
                           "'this/msg/Foo' is not installed: the ament index lists no "
                           "interface package 'this'")


@pytest.mark.process
def test_executable_errors_are_one_line(tmp_path, float_bag):
    float_bag(tmp_path / 'bag', np.full(3, 0.01))
    result = run_play(tmp_path / 'bag', '--topics', '/nope')
    assert result.returncode == 1 and result.stderr.count('\n') == 1
    assert 'not in the bag' in result.stderr and 'it has: /a' in result.stderr
    result = run_play(tmp_path / 'missing')
    assert result.returncode == 1 and result.stderr.count('\n') == 1
    assert 'no such directory' in result.stderr
    result = run_play(tmp_path / 'bag', '--rate', '0')
    assert result.returncode == 2 and 'argument -r/--rate: 0 is not in the valid range' \
        in result.stderr and 'Traceback' not in result.stderr


@pytest.mark.process
@pytest.mark.parametrize('damage', ['truncate', 'flip'])
@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_damaged_files_are_one_error_line_for_play_and_export(tmp_path, float_bag, damage,
                                                              storage, ros_context):
    """In process (the executables' own main): a file cut in half or with flipped bytes."""
    from actuator_bags.export import main as export_main
    from actuator_bags.player import Player
    from actuator_bags.bag_format import BagError
    import rclpy
    bag = tmp_path / 'bag'
    float_bag(bag, np.full(2000, 0.001), storage=storage)
    path = next(p for p in bag.iterdir() if p.suffix in ('.mcap', '.db3'))
    data = bytearray(path.read_bytes())
    if damage == 'truncate':
        data = data[:len(data) // 2]
    else:
        middle = len(data) // 2
        data[middle:middle + 64] = bytes(b ^ 0xFF for b in data[middle:middle + 64])
    path.write_bytes(bytes(data))
    context, _executor, _spin = ros_context
    node = rclpy.create_node('damaged_player', context=context)
    try:
        player = Player(node, PlayOptions(str(bag), rate=1000.0))
    except BagError as exc:
        message = str(exc)
    else:
        result = player.run()
        player.close()
        message = result.error
    assert message and '\n' not in message and path.name in message
    assert 'damaged' in message or 'not a complete' in message
    assert export_main([str(bag), '--out', str(tmp_path / 'x.csv')]) == 1


# -- pure --------------------------------------------------------------------------------------
@pytest.mark.parametrize('argv, message', [
    (['b', '-r', '0'], '-r/--rate: 0 is not in the valid range (> 0.0)'),
    (['b', '-r', 'fast'], "-r/--rate: 'fast' is not a valid number"),
    (['b', '--start-offset', '-1'], '--start-offset: -1 is not in the valid range (>= 0.0)'),
    (['b', '--clock', '0'], '--clock: 0 is not in the valid range (> 0.0)'),
    (['b', '-d', '-0.5'], '-d/--delay: -0.5 is not in the valid range (>= 0.0)'),
    (['b', '--wait-for-all-acked', '-3'], '--wait-for-all-acked: -3 is not in the valid'),
])
def test_flag_values_are_checked_while_parsing(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        build_parser().parse_args(argv)
    assert exit_info.value.code == 2 and message in capsys.readouterr().err


def test_flags_map_onto_the_options():
    opts = options_from_args(build_parser().parse_args(
        ['bag', '-r', '2', '-l', '--topics', '/a', '/b', '--start-offset', '1.5', '--clock',
         '-d', '0.25', '--wait-for-all-acked', '0', '--wait-for-subscribers', '3']))
    assert opts == PlayOptions('bag', 2.0, True, ('/a', '/b'), 1.5, 40.0, 0.25, 0, 3.0)
    assert options_from_args(build_parser().parse_args(['bag', '--clock', '100'])).clock_hz \
        == 100.0


@pytest.mark.parametrize('offset_s, rate, stamp_s, due', [
    (0.0, 1.0, 1.5, 1.5), (0.0, 2.0, 1.5, 0.75), (1.0, 1.0, 1.5, 0.5),
    (1.0, 0.5, 1.5, 1.0), (1.0, 1.0, 0.5, None)])
def test_playback_timing(offset_s, rate, stamp_s, due):
    timing = PlaybackTiming(bag_start_ns=10**18, start_offset_s=offset_s, rate=rate)
    got = timing.due_s(10**18 + int(stamp_s * 1e9))
    assert got == pytest.approx(due) if due is not None else got is None


def test_bag_time_runs_at_the_rate_from_the_offset():
    timing = PlaybackTiming(bag_start_ns=10**18, start_offset_s=2.0, rate=0.5)
    assert timing.bag_time_ns(0.0) == 10**18 + 2 * 10**9
    assert timing.bag_time_ns(3.0) == 10**18 + 3_500_000_000


def test_playback_timing_rejects_bad_values():
    with pytest.raises(ValueError, match='rate'):
        PlaybackTiming(0, rate=0.0)
    with pytest.raises(ValueError, match='offset'):
        PlaybackTiming(0, start_offset_s=-1.0)


def test_deadline_clock_does_not_accumulate_delays():
    now = [0.0]

    def sleep(dt):
        now[0] += dt + 0.004          # every sleep overshoots by 4 ms

    clock = DeadlineClock(clock=lambda: now[0], sleep=sleep)
    clock.start()
    for k in range(1, 101):
        assert clock.wait_until(0.01 * k)
    # 100 waits with a 4 ms overshoot each: still within one overshoot of the last deadline.
    assert now[0] - 1.0 < 0.006


def test_clock_ticks_are_evenly_spaced_and_taken_once():
    ticks = ClockTicks(40.0)
    assert list(ticks.due_before(0.06)) == pytest.approx([0.0, 0.025, 0.05])
    assert list(ticks.due_before(0.06)) == []
    assert list(ticks.due_before(0.1)) == pytest.approx([0.075, 0.1])
    with pytest.raises(ValueError, match='clock rate'):
        ClockTicks(0.0)


INF = QosTime(9223372036, 854775807)
FOXY_INF = QosTime(2147483647, 4294967295)


@pytest.mark.parametrize('offered, want, warns', [
    # as recorded (history aside: keep last 10, as rosbag2)
    ([qos_from_values(1, 1, 2, 1)], OfferQos(reliability=2, durability=1), False),
    ([qos_from_values(3, 0, 1, 2)], OfferQos(), False),
    # lifespan differs (purely local): still the recorded profile, with the first lifespan
    ([qos_from_values(1, 5, 1, 1, lifespan_ns=10**10), qos_from_values(1, 5, 1, 1)],
     OfferQos(durability=1, lifespan_ns=10**10), False),
    ([qos_from_values(1, 5, 1, 2, deadline_ns=10**8)], OfferQos(deadline_ns=10**8), False),
    # publishers that differed: rosbag2's default offer, with a warning
    ([qos_from_values(1, 1, 1, 1), qos_from_values(1, 2, 2, 1)], OfferQos(), True),
    ([], OfferQos(), False),
])
def test_playback_qos_is_what_rosbag2_offers(offered, want, warns):
    got, note = playback_qos(offered)
    assert got == want and bool(note) == warns


def test_infinite_recorded_durations_mean_no_limit():
    q = qos_from_values(1, 0, 1, 2)
    for inf in (INF, FOXY_INF):
        got, _ = playback_qos([q._replace(deadline=inf, lifespan=inf,
                                          liveliness_lease_duration=inf)])
        assert (got.deadline_ns, got.lifespan_ns, got.lease_ns) == (None, None, None)
