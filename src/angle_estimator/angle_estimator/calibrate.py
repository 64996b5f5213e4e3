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

"""`ros2 run angle_estimator calibrate IMAGE`: root, base axis and L0 from a zero-pressure image.

At zero pressure the actuator is straight, so the chord from the blue root
marker to the red tip marker lies along the base axis and is L0 long
(`geometry.calibrate_from_markers`); the root marker's centre is the
calibrated root and the image size the size the calibration is for (the
geometry gate needs all of them). The result is written as a parameter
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
    """`params` with the calibration measured on an image of the straight actuator.

    `image` is HxWx3 uint8 ('rgb' or 'bgr' order) taken at zero pressure.
    Sets base_axis_rad, straight_length_px (L0), root_x_px / root_y_px (the
    blue marker's centre), root_area_px / tip_area_px (the marker areas
    found by the method in use) and calibration_width_px /
    calibration_height_px (the image size). Raises EstimationError when a marker is not found or
    several blobs of a marker colour make it ambiguous, ValueError when the
    two centres coincide.
    """
    params = params or EstimatorParameters()
    # Uncalibrated search (L0 = 0): the old calibration must not decide where to look.
    finder = AngleEstimator(params.replace(straight_length_px=0.0, track=False,
                                           geometry_gate=True))
    found = finder.estimate(image, order)
    axis_rad, length_px = geometry.calibrate_from_markers(found.root_px, found.tip_px)
    height, width = np.asarray(image).shape[:2]
    return params.replace(base_axis_rad=axis_rad, straight_length_px=length_px,
                          root_x_px=found.root_px[0], root_y_px=found.root_px[1],
                          root_area_px=found.root_area_px, tip_area_px=found.tip_area_px,
                          calibration_width_px=int(width), calibration_height_px=int(height))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog='calibrate',
        description='Measure the root position, the base axis and the straight length L0 on an '
                    'image of the actuator at zero pressure (PNG/JPG) and write the estimator '
                    'parameters.')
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
        f'Calibrated by angle_estimator calibrate from {args.image} '
        f'({result.calibration_width_px}x{result.calibration_height_px} px): root = '
        f'({result.root_x_px:.2f}, {result.root_y_px:.2f}) px, '
        f'base_axis_rad = {result.base_axis_rad:.6f}, L0 = {result.straight_length_px:.3f} px'))
    if args.output == '-':
        sys.stdout.write(text)
    else:
        with open(args.output, 'w', encoding='utf-8') as stream:
            stream.write(text)
        print(f'calibrate: root = ({result.root_x_px:.2f}, {result.root_y_px:.2f}) px, '
              f'base_axis_rad = {result.base_axis_rad:.6f} rad, '
              f'straight_length_px = {result.straight_length_px:.3f} px '
              f'({result.calibration_width_px}x{result.calibration_height_px} px) '
              f'-> {args.output}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
