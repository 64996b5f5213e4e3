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

"""`ros2 run actuator_bags repair BAG` (also `reindex`): metadata.yaml from the files.

Reads every storage file of the bag and writes metadata.yaml for what they
hold, reporting per file what it found (bag_repair.repair_bag). Never
deletes, truncates or rewrites a storage file that opens; an unfinished or
damaged one is copied aside first and its readable part written as a
complete file.
"""

import argparse
import sys

from actuator_bags.bag_format import BagError
from actuator_bags.bag_repair import repair_bag
from actuator_bags.cli import error


def build_parser(name: str) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=f'ros2 run actuator_bags {name}',
        description='Rebuild metadata.yaml of a bag from its storage files (like `ros2 bag '
                    'reindex`), also of one whose recorder was killed: the readable part of '
                    'an unfinished or cut-off file is saved as a complete file; files that '
                    'open are never changed.')
    parser.add_argument('bag', help='bag directory')
    return parser


def main(args=None, name='repair') -> int:
    opts = build_parser(name).parse_args(sys.argv[1:] if args is None else args)
    try:
        report = repair_bag(opts.bag)
    except BagError as exc:
        return error(name, exc)
    print(report.summary())
    return 0


def reindex_main(args=None) -> int:
    return main(args, name='reindex')


if __name__ == '__main__':
    sys.exit(main())
