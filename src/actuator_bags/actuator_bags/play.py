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

"""`ros2 run actuator_bags play BAG`: republish a bag with its original timing.

Flags as `ros2 bag play` (Jazzy) names them; --wait-for-subscribers is this
package's own. Parses, builds player.PlayOptions, calls player.play().
"""

from __future__ import annotations

import argparse
import sys

from actuator_bags.cli import cli_args, non_negative_float, non_negative_int, positive_float
from actuator_bags.player import DEFAULT_ACK_TIMEOUT_MS, PlayOptions, play


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='ros2 run actuator_bags play',
        description='Play back a rosbag2 bag (mcap or sqlite3, metadata version 4-9): every '
                    'topic whose type is installed, with the recorded timing and QoS. ROS '
                    'arguments (e.g. remapping) go after --ros-args.')
    parser.add_argument('bag', help='bag directory')
    parser.add_argument('-r', '--rate', type=positive_float, default=1.0,
                        help='rate at which to play back messages (> 0, default 1.0)')
    parser.add_argument('-l', '--loop', action='store_true',
                        help='play the bag again and again')
    parser.add_argument('--topics', nargs='+', default=(), metavar='topic',
                        help='play only these topics')
    parser.add_argument('--start-offset', type=non_negative_float, default=0.0, metavar='S',
                        help='start this many seconds into the bag')
    parser.add_argument('--clock', type=positive_float, nargs='?', const=40.0, default=0.0,
                        metavar='HZ',
                        help='publish the bag time on /clock (rosgraph_msgs/Clock) at HZ '
                             '(default 40 when given without a value), for nodes with '
                             'use_sim_time; a recorded /clock is then not played')
    parser.add_argument('-d', '--delay', type=non_negative_float, default=0.0, metavar='S',
                        help='sleep this long before playing (each loop)')
    parser.add_argument('--wait-for-all-acked', type=non_negative_int, default=None,
                        metavar='TIMEOUT_MS',
                        help='at the end, wait until reliable subscribers acknowledged every '
                             'message, at most this many ms (0: as long as it takes; '
                             f'default {DEFAULT_ACK_TIMEOUT_MS})')
    parser.add_argument('--wait-for-subscribers', type=non_negative_float, default=0.0,
                        metavar='S',
                        help='before playing, wait up to S seconds until every played topic '
                             'has a matched subscriber (not a ros2 bag option)')
    return parser


def options_from_args(args) -> PlayOptions:
    return PlayOptions(bag=args.bag, rate=args.rate, loop=args.loop, topics=tuple(args.topics),
                       start_offset_s=args.start_offset, clock_hz=args.clock,
                       delay_s=args.delay, wait_for_all_acked_ms=args.wait_for_all_acked,
                       wait_for_subscribers_s=args.wait_for_subscribers)


def main(args=None) -> int:
    argv = list(sys.argv[1:] if args is None else args)
    options = options_from_args(build_parser().parse_args(cli_args(argv, 'play')))
    return play(options, args=['play'] + argv)


if __name__ == '__main__':
    sys.exit(main())
