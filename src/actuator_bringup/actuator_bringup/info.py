"""`ros2 run actuator_bringup info BAG`: topics, types, counts, duration, size of a bag."""

import argparse
import sys

from actuator_bringup.bag_format import BagError
from actuator_bringup.bag_reader import bag_summary, format_summary


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog='ros2 run actuator_bringup info',
                                     description='Print a summary of a rosbag2 bag, '
                                                 'laid out like `ros2 bag info`.')
    parser.add_argument('bag', help='bag directory')
    opts = parser.parse_args(sys.argv[1:] if args is None else args)
    try:
        print(format_summary(bag_summary(opts.bag)))
    except BagError as exc:
        print(f'info: {exc}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
