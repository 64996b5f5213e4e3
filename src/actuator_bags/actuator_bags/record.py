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

"""`ros2 run actuator_bags record`: record topics into a rosbag2 bag (mcap or sqlite3).

Flags as `ros2 bag record` (Jazzy) names them (including --compression-mode
and --compression-format), plus this package's own
--exclude-images, --image-decimation, --queue-depth, --flush-period-s.
Parses, builds recording.RecordOptions, calls recorder.record().
"""

from __future__ import annotations

import argparse
import sys

from actuator_bags.bag_format import IMAGE_TYPES, STORAGE_EXTENSIONS
from actuator_bags.compression import FORMATS, MODES
from actuator_bags.cli import (cli_args, key_value, non_negative_float, non_negative_int,
                               positive_int, regex)
from actuator_bags.recorder import record
from actuator_bags.recording import RecordOptions


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='ros2 run actuator_bags record',
        description='Record topics into a rosbag2 bag (metadata version 9, as Jazzy writes; '
                    'readable by `ros2 bag info/play`). ROS arguments go after --ros-args.')
    parser.add_argument('topics', nargs='*', default=[], metavar='topic',
                        help='topic names to record (relative names in the root namespace)')
    parser.add_argument('--topics', dest='topic_list', nargs='+', default=[], metavar='topic',
                        help='topic names to record (same as the positional names)')
    parser.add_argument('-a', '--all', action='store_true',
                        help='record every topic (not hidden ones, see --include-hidden-topics)')
    parser.add_argument('-e', '--regex', type=regex, default='',
                        help='record topics whose full name matches this regular expression')
    parser.add_argument('--exclude-regex', type=regex, default='',
                        help='with --all or --regex: not the topics matching this expression')
    parser.add_argument('--exclude-topics', nargs='+', default=[], metavar='topic',
                        help='with --all or --regex: not these topics')
    parser.add_argument('--exclude-topic-types', nargs='+', default=[], metavar='type',
                        help='not the topics of these types (e.g. sensor_msgs/msg/Image)')
    parser.add_argument('--include-hidden-topics', action='store_true',
                        help='with --all or --regex: also topics with a name part starting '
                             'with _')
    parser.add_argument('-o', '--output', default='',
                        help='bag directory to create (default rosbag2_YYYY_MM_DD-HH_MM_SS); '
                             'never overwritten')
    parser.add_argument('-s', '--storage', choices=tuple(STORAGE_EXTENSIONS), default='mcap',
                        help='storage plugin (default mcap)')
    parser.add_argument('-d', '--max-bag-duration', type=non_negative_float, default=0.0,
                        metavar='S', help='start a new file after this much recorded time '
                                          '[s] (default 0: never)')
    parser.add_argument('-b', '--max-bag-size', type=non_negative_int, default=0,
                        metavar='BYTES', help='start a new file after about this many bytes '
                                              '(default 0: never)')
    parser.add_argument('--compression-mode', choices=MODES, default='none',
                        help='compress each message, or each file once it is finished '
                             '(<file>.zstd), as ros2 bag record does (default none)')
    parser.add_argument('--compression-format', choices=FORMATS, default='',
                        help='compression format (needs --compression-mode file or message)')
    parser.add_argument('--use-sim-time', action='store_true',
                        help='time stamps from /clock; nothing is written before the first '
                             '/clock message')
    parser.add_argument('--node-name', default='recorder', help='recorder node name')
    parser.add_argument('--custom-data', type=key_value, nargs='+', default=[],
                        metavar='KEY=VALUE', help='stored in metadata.yaml under custom_data')
    parser.add_argument('-p', '--polling-interval', type=positive_int, default=100,
                        metavar='MS', help='look for new topics this often (default 100 ms)')
    parser.add_argument('--exclude-images', action='store_true',
                        help='same as --exclude-topic-types ' + ' '.join(sorted(IMAGE_TYPES)))
    parser.add_argument('--image-decimation', type=positive_int, default=1, metavar='N',
                        help='record every N-th message of image topics (default 1: all)')
    parser.add_argument('--queue-depth', type=positive_int, default=100,
                        help='history depth of best-effort subscriptions (default 100); '
                             'reliable topics are subscribed keep-all')
    parser.add_argument('--flush-period-s', type=non_negative_float, default=1.0,
                        help='hand buffered data to the OS this often, so `repair` can '
                             'recover a killed recording up to then (default 1 s; 0: never)')
    return parser


def options_from_args(args) -> RecordOptions:
    excluded = list(args.exclude_topic_types)
    if args.exclude_images:
        excluded += sorted(IMAGE_TYPES)
    return RecordOptions(
        output=args.output, storage=args.storage, topics=tuple(args.topics + args.topic_list),
        all_topics=args.all, regex=args.regex, exclude_regex=args.exclude_regex,
        exclude_topics=tuple(args.exclude_topics), exclude_topic_types=tuple(excluded),
        include_hidden_topics=args.include_hidden_topics,
        max_bag_duration_s=args.max_bag_duration, max_bag_size=args.max_bag_size,
        use_sim_time=args.use_sim_time, image_decimation=args.image_decimation,
        queue_depth=args.queue_depth, flush_period_s=args.flush_period_s,
        polling_interval_ms=args.polling_interval, node_name=args.node_name,
        custom_data=dict(args.custom_data), compression_mode=args.compression_mode,
        compression_format=args.compression_format)


def main(args=None) -> int:
    argv = list(sys.argv[1:] if args is None else args)
    parser = build_parser()
    parsed = parser.parse_args(cli_args(argv, 'record'))  # --help exits here
    try:
        options = options_from_args(parsed)
    except ValueError as exc:
        parser.error(str(exc))
    return record(options, args=['record'] + argv)


if __name__ == '__main__':
    sys.exit(main())
