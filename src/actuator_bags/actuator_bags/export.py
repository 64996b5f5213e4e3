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

"""`ros2 run actuator_bags export BAG --out CSV`: the number topics of a bag as CSV.

One row per message time: `time_s` (from the first message, or from the
first message of --t0-topic), then every std_msgs number topic (Float64,
Float32, Int*, UInt*, Bool) held at that time (bag_export).
"""

import argparse
import sys

from actuator_bags.bag_export import export_csv, load_signals
from actuator_bags.bag_format import BagError
from actuator_bags.cli import error


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='ros2 run actuator_bags export',
                                     description='Export the number topics (std_msgs Float64, '
                                                 'Int32, ...) of a rosbag2 bag to CSV.')
    parser.add_argument('bag', help='bag directory')
    parser.add_argument('--out', required=True, help='CSV file to write')
    parser.add_argument('--topics', nargs='+', default=None, metavar='topic',
                        help='only these topics (default: every number topic)')
    parser.add_argument('--t0-topic', nargs='+', default=(), metavar='topic',
                        help='time 0 at the first message of the first of these topics the '
                             'bag has (default: the first exported message)')
    return parser


def main(args=None) -> int:
    opts = build_parser().parse_args(sys.argv[1:] if args is None else args)
    try:
        signals = load_signals(opts.bag, t0_topics=opts.t0_topic, topics=opts.topics)
        for line in signals.warnings:
            print(f'export: WARNING {line}', file=sys.stderr)
        export_csv(signals, opts.out)
    except BagError as exc:
        return error('export', exc)
    print(f'export: wrote {opts.out} ({", ".join(sorted(signals.series))})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
