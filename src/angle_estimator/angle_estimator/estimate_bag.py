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

"""`ros2 run angle_estimator estimate_bag BAG`: angles of a recorded image topic -> CSV.

Reads any bag rosbag2 writes (mcap or sqlite3, split files, with or without
stored message definitions, zstd-compressed per message or per file;
actuator_bags' reader, no ROS needed), decodes each sensor_msgs/Image of the
topic straight from its CDR bytes (zero-copy, as the node does), runs the
estimator on them in order, and writes `time_s,angle_rad` rows. time_s is
the message's header stamp, or the bag's receive time when the stamp is zero
(or with --time log). Frames that cannot be measured get no row; their count
and reasons are reported on standard error. An unreadable bag is one line.
"""

import argparse
import csv
import sys
from typing import List, NamedTuple, Tuple

from .estimator import AngleEstimator, EstimationError, EstimatorParameters
from .image_conversion import ImageFormatError, message_view
from .param_file import load_parameters


class BagAngles(NamedTuple):
    """Measured rows (time_s, angle_rad) and the rejected frames (time_s, reason)."""

    rows: List[Tuple[float, float]]
    rejected: List[Tuple[float, str]]


def _same_topic(a: str, b: str) -> bool:
    return a.lstrip('/') == b.lstrip('/')


def estimate_bag(bag_path, topic: str = 'camera/image_raw', params: EstimatorParameters = None,
                 time_source: str = 'header') -> BagAngles:
    """Run the estimator over the Image messages of `topic` in the bag at `bag_path`.

    `topic` matches with or without the leading '/'. Raises ValueError when
    the bag has no such topic or it is not sensor_msgs/msg/Image.
    """
    from actuator_bags.bag_reader import Bag
    from actuator_ros_utils.image_cdr import ImageCdrError, decode_image

    if time_source not in ('header', 'log'):
        raise ValueError(f"time_source must be 'header' or 'log', got {time_source!r}")
    estimator = AngleEstimator(params)
    rows, rejected = [], []
    with Bag(bag_path) as bag:
        names = [name for name in bag.topics if _same_topic(name, topic)]
        if not names:
            raise ValueError(f'no topic {topic!r} in {bag_path}; it has: '
                             f'{", ".join(sorted(bag.topics)) or "none"}')
        for name in names:
            if bag.topics[name].msgtype != 'sensor_msgs/msg/Image':
                raise ValueError(f'topic {name} is {bag.topics[name].msgtype}, '
                                 'not sensor_msgs/msg/Image')
        for message in bag.messages(names):
            try:
                frame = decode_image(message.data)
            except ImageCdrError as exc:
                time_s = message.timestamp_ns * 1e-9
                estimator.reject(str(exc))
                rejected.append((time_s, str(exc)))
                continue
            stamp_ns = frame.stamp.nanoseconds
            time_s = (stamp_ns if time_source == 'header' and stamp_ns
                      else message.timestamp_ns) * 1e-9
            try:
                angle = estimator.estimate_view(message_view(frame), time_s).angle_rad
            except ImageFormatError as exc:
                estimator.reject(str(exc))  # resets the tracking like any failed frame
                rejected.append((time_s, str(exc)))
                continue
            except EstimationError as exc:
                rejected.append((time_s, str(exc)))
                continue
            rows.append((time_s, angle))
    return BagAngles(rows, rejected)


def write_csv(rows, stream) -> None:
    """`time_s,angle_rad` header and one row per measured frame."""
    writer = csv.writer(stream, lineterminator='\n')
    writer.writerow(['time_s', 'angle_rad'])
    for time_s, angle in rows:
        writer.writerow([f'{time_s:.9f}', f'{angle:.9f}'])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog='estimate_bag',
        description='Estimate the bending angle on every image of a bag topic; write CSV '
                    '(time_s, angle_rad).')
    parser.add_argument('bag', help='rosbag2 bag directory (mcap or sqlite3, compressed or '
                                    'not)')
    parser.add_argument('-t', '--topic', default='camera/image_raw', help='image topic')
    parser.add_argument('-o', '--output', default='-', help='CSV file (default: stdout)')
    parser.add_argument('--params-file', help='estimator parameters (YAML, as for the node)')
    parser.add_argument('--time', choices=('header', 'log'), default='header',
                        help='time column: header stamp (default) or bag receive time')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    from actuator_bags.bag_format import BagError
    try:
        params = load_parameters(args.params_file) if args.params_file else None
        result = estimate_bag(args.bag, args.topic, params, args.time)
    except (OSError, ValueError, BagError) as exc:   # BagError: the reader's one line
        print(f'estimate_bag: {exc}', file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001 - anything else: one line, never a traceback
        print(f'estimate_bag: cannot read {args.bag}: {type(exc).__name__}: {exc}',
              file=sys.stderr)
        return 1
    if args.output == '-':
        write_csv(result.rows, sys.stdout)
    else:
        with open(args.output, 'w', encoding='utf-8', newline='') as stream:
            write_csv(result.rows, stream)
    print(f'estimate_bag: {len(result.rows)} frames measured, {len(result.rejected)} rejected',
          file=sys.stderr)
    for time_s, reason in result.rejected[:10]:
        print(f'  rejected at {time_s:.3f} s: {reason}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
