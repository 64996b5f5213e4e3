"""`ros2 run actuator_bringup repair BAG`: rebuild metadata.yaml of an unfinished bag."""

import argparse
import sys

from actuator_bringup.bag_format import BagError
from actuator_bringup.bag_repair import repair_bag


def main(args=None) -> int:
    parser = argparse.ArgumentParser(
        prog='ros2 run actuator_bringup repair',
        description='Rebuild metadata.yaml of a bag whose recorder was killed: reads every '
                    'storage file present, recovers the readable part of an unfinished '
                    'last file (or drops it, saying so) and rewrites the metadata.')
    parser.add_argument('bag', help='bag directory')
    opts = parser.parse_args(sys.argv[1:] if args is None else args)
    try:
        print(repair_bag(opts.bag).summary())
    except BagError as exc:
        print(f'repair: {exc}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
