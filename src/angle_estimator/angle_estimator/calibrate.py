"""`ros2 run angle_estimator calibrate IMAGE`: base axis and L0 from a zero-pressure image.

At zero pressure the actuator is straight, so the chord from the blue root
marker to the red tip marker lies along the base axis and is L0 long
(`geometry.calibrate_from_markers`). The result is written as a parameter
file for the estimator node (`--ros-args --params-file FILE`).
"""

import argparse
import sys

import numpy as np

from . import geometry
from .estimator import AngleEstimator, EstimatorParameters
from .param_file import load_parameters, parameters_to_yaml


def calibrate(image: np.ndarray, params: EstimatorParameters = None,
              order: str = 'rgb') -> EstimatorParameters:
    """`params` with base_axis_rad and straight_length_px measured on a straight actuator.

    `image` is HxWx3 uint8 ('rgb' or 'bgr' order) taken at zero pressure.
    Raises EstimationError when a marker is not found, ValueError when the
    two centres coincide.
    """
    params = params or EstimatorParameters()
    # Any axis works for finding the markers; the plausibility check needs L0, so drop it.
    finder = AngleEstimator(params.replace(straight_length_px=0.0, track=False))
    found = finder.estimate(image, order)
    axis_rad, length_px = geometry.calibrate_from_markers(found.root_px, found.tip_px)
    return params.replace(base_axis_rad=axis_rad, straight_length_px=length_px)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog='calibrate',
        description='Measure the base axis and the straight length L0 on an image of the '
                    'actuator at zero pressure (PNG/JPG) and write the estimator parameters.')
    parser.add_argument('image', help='image file read with cv2.imread (BGR)')
    parser.add_argument('-o', '--output', default='-',
                        help='parameter YAML to write (default: standard output)')
    parser.add_argument('--params-file', help='start from these estimator parameters (YAML)')
    parser.add_argument('--method', choices=('hsv', 'paper'),
                        help='marker detection method to use for calibration')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)

    import cv2
    from .estimator import EstimationError
    image = cv2.imread(args.image, cv2.IMREAD_COLOR)
    if image is None:
        print(f'calibrate: cannot read an image from {args.image!r}', file=sys.stderr)
        return 1
    try:
        params = load_parameters(args.params_file) if args.params_file else EstimatorParameters()
        if args.method:
            params = params.replace(method=args.method)
        result = calibrate(image, params, order='bgr')
    except (OSError, ValueError) as exc:
        kind = 'calibration failed' if isinstance(exc, EstimationError) else 'error'
        print(f'calibrate: {kind}: {exc}', file=sys.stderr)
        return 1
    text = parameters_to_yaml(result, comment=(
        f'Calibrated by angle_estimator calibrate from {args.image}: '
        f'base_axis_rad = {result.base_axis_rad:.6f}, L0 = {result.straight_length_px:.3f} px'))
    if args.output == '-':
        sys.stdout.write(text)
    else:
        with open(args.output, 'w', encoding='utf-8') as stream:
            stream.write(text)
        print(f'calibrate: base_axis_rad = {result.base_axis_rad:.6f} rad, '
              f'straight_length_px = {result.straight_length_px:.3f} px -> {args.output}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
