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

"""`ros2 run actuator_bags info BAG`: files, size, duration, topics, types and counts.

Laid out as `ros2 bag info` prints it (service event topics listed apart as
services), from metadata.yaml; a `Warning:` line for every count the storage
files disagree with, and for every file that cannot be read.
"""

import argparse
import sys

from actuator_bags.bag_format import BagError
from actuator_bags.bag_reader import bag_summary, format_summary
from actuator_bags.cli import error


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='ros2 run actuator_bags info',
                                     description='Print a summary of a rosbag2 bag, laid out '
                                                 'like `ros2 bag info`.')
    parser.add_argument('bag', help='bag directory')
    parser.add_argument('-t', '--topic-name', action='store_true',
                        help='only print the topic names')
    return parser


def main(args=None) -> int:
    opts = build_parser().parse_args(sys.argv[1:] if args is None else args)
    try:
        summary = bag_summary(opts.bag)
        print(format_summary(summary, topic_names_only=opts.topic_name))
    except BagError as exc:
        return error('info', exc)
    return 2 if summary.refused else 0     # the refusal is its `Warning:` line


if __name__ == '__main__':
    sys.exit(main())
