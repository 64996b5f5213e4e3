"""`ros2 run actuator_bringup play BAG`: republish a bag with its original timing.

Publishes the serialized messages as recorded (no decode), on publishers of
the recorded types with QoS derived from the recorded offered QoS profiles
(bag_format.playback_qos), each at its deadline on the monotonic clock
(playback.DeadlineClock), optionally faster or slower (--rate), from an
offset (--start-offset), only some topics (--topics), or in a loop.
"""

from __future__ import annotations

import argparse
import sys
import time


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='ros2 run actuator_bringup play',
        description='Play back a rosbag2 bag (mcap or sqlite3). ROS arguments go after '
                    '--ros-args.')
    parser.add_argument('bag', help='bag directory')
    parser.add_argument('-r', '--rate', type=float, default=1.0,
                        help='playback rate factor (default 1.0)')
    parser.add_argument('-l', '--loop', action='store_true', help='play again and again')
    parser.add_argument('--topics', nargs='+', default=None, help='play only these topics')
    parser.add_argument('--start-offset', type=float, default=0.0, metavar='S',
                        help='start this many seconds into the bag')
    parser.add_argument('--delay-s', type=float, default=0.0,
                        help='wait this long after creating the publishers')
    parser.add_argument('--wait-for-subscribers', type=float, default=0.0, metavar='S',
                        help='wait up to S seconds until every topic has a subscriber')
    return parser


def _qos_profile(values: dict):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy(values['history']), depth=values['depth'],
                      reliability=ReliabilityPolicy(values['reliability']),
                      durability=DurabilityPolicy(values['durability']))


def main(args=None) -> int:
    from rclpy.utilities import remove_ros_args
    argv = list(sys.argv if args is None else args)
    opts = build_parser().parse_args(remove_ros_args(argv)[1:])

    from actuator_bringup.bag_format import BagError, playback_qos
    from actuator_bringup.bag_reader import bag_summary, open_reader, topic_qos
    from actuator_bringup.playback import DeadlineClock, PlaybackTiming
    from actuator_bringup.record import message_class
    try:
        summary = bag_summary(opts.bag)
        timing = PlaybackTiming(summary.start_ns, opts.start_offset, opts.rate)
        reader = open_reader(opts.bag)
    except (BagError, ValueError) as exc:
        print(f'play: {exc}', file=sys.stderr)
        return 1
    known = {c.topic: c.msgtype for c in reader.connections}
    unknown = sorted(set(opts.topics or ()) - set(known))
    if unknown:
        print(f'play: topic(s) not in the bag: {", ".join(unknown)}; it has: '
              f'{", ".join(sorted(known))}', file=sys.stderr)
        return 1
    wanted = set(opts.topics) if opts.topics else set(known)

    import rclpy
    from rclpy.executors import ExternalShutdownException
    rclpy.init(args=argv)
    node = rclpy.create_node('player')
    qos = topic_qos(reader)
    publishers = {}
    for topic in sorted(wanted):
        publishers[topic] = node.create_publisher(
            message_class(known[topic]), topic, _qos_profile(playback_qos(qos.get(topic, []))))
    published = 0
    try:
        deadline = time.monotonic() + opts.wait_for_subscribers
        while opts.wait_for_subscribers > 0 and time.monotonic() < deadline and not all(
                p.get_subscription_count() > 0 for p in publishers.values()):
            time.sleep(0.02)
        time.sleep(max(0.0, opts.delay_s))
        clock = DeadlineClock()
        conns = [c for c in reader.connections if c.topic in wanted]
        while True:
            clock.start()
            for conn, stamp, data in reader.messages(connections=conns):
                due_s = timing.due_s(stamp)
                if due_s is None:
                    continue
                if not clock.wait_until(due_s, should_stop=lambda: not rclpy.ok()):
                    break
                publishers[conn.topic].publish(bytes(data))
                published += 1
            if not opts.loop or not rclpy.ok():
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        reader.close()
        from rclpy.duration import Duration
        for pub in publishers.values():  # let reliable subscribers take the last messages
            if rclpy.ok():
                pub.wait_for_all_acked(Duration(seconds=2.0))
        node.destroy_node()
        rclpy.try_shutdown()
    print(f'play: published {published} messages from {opts.bag}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
