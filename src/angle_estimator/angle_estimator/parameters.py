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

"""EstimatorParameters: every setting of the angle estimator, validated (no rclpy).

Every field is also a node parameter of the same name (estimator_node.py).
The calibration defaults (root, base axis, L0, frame size) are those of
plant_sim's default camera (640x480, root at (320, 370) px, the actuator
of Table 1 250 px long, pointing up), so the simulated loop works out of
the box; a lab measures its own with `ros2 run angle_estimator calibrate`.
"""

import dataclasses
import math
import numbers
from dataclasses import dataclass

from actuator_ros_utils.param_spec import is_real

from . import geometry
from .markers import HsvRange

METHODS = ('hsv', 'paper')


def _bound(value) -> str:
    return f'{value:g}' if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class EstimatorParameters:
    """Settings of the estimator; every field is also a node parameter of the same name.

    Hues are OpenCV's 0..179; a range with hue_min > hue_max wraps through 0
    (red). Saturation and value minima are 0..255. Lengths in px of the
    image, angles in rad, rates in rad/s.
    """

    method: str = 'hsv'
    # Calibration (`calibrate` measures them on a zero-pressure image).
    base_axis_rad: float = geometry.DEFAULT_BASE_AXIS_RAD
    straight_length_px: float = 250.0  # L0; 0 = no calibration (the gate does what it can)
    root_x_px: float = 320.0           # calibrated root (blue marker centre)
    root_y_px: float = 370.0
    calibration_width_px: int = 640    # frame size the calibration was measured on
    calibration_height_px: int = 480
    root_area_px: int = 145            # marker areas at zero pressure; 0 = unknown
    tip_area_px: int = 145
    # Geometry gate (docs/estimator.md, "Geometry gate").
    geometry_gate: bool = True
    locus_tolerance_px: float = 15.0   # tip candidate: distance to the arc-model locus
    root_tolerance_px: float = 20.0    # root candidate: distance to the calibrated root
    max_angle_rad: float = 6.0         # |theta| the actuator can reach (+ margin)
    max_rate_rad_s: float = 100.0      # fastest the actuator bends
    rate_margin_rad: float = 0.15      # allowance on top of max_rate * dt (noise, jitter)
    max_area_ratio: float = 1.4        # marker area vs the reference, either way (merged, hidden)
    # Marker detection.
    red_hue_min: int = 170
    red_hue_max: int = 10
    red_sat_min: int = 100
    red_val_min: int = 50
    blue_hue_min: int = 100
    blue_hue_max: int = 130
    blue_sat_min: int = 100
    blue_val_min: int = 50
    min_blob_area_px: int = 20
    morph_kernel_px: int = 3         # 0 or 1 = no morphological clean-up
    intensity_weighted: bool = True
    weight_floor: int = 40           # colour excess [levels] below which a pixel weighs 0
    coarse_step: int = 4             # decimation of the coarse search (1 = none)
    window_margin_px: int = 8
    track: bool = True
    paper_threshold: int = 50        # 'paper': channel - grey > threshold [levels]

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            kind = type(field.default)
            if kind is float:
                ok = is_real(value)
            elif kind is int:
                ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
            else:
                ok = isinstance(value, kind)
            if not ok:
                raise ValueError(f'{field.name} must be of type {kind.__name__}, got {value!r}')
            if kind is float and not math.isfinite(value):
                raise ValueError(f'{field.name} must be finite, got {value!r}')
            if kind in (float, int) and type(value) is not kind:
                # numpy and other Real numbers stored as plain Python numbers (YAML, equality).
                object.__setattr__(self, field.name, kind(value))
        if self.method not in METHODS:
            raise ValueError(f'method must be one of {", ".join(METHODS)}, got {self.method!r}')
        for name, (low, high) in RANGES.items():
            value = getattr(self, name)
            if not low <= value <= high:
                raise ValueError(f'{name} must be in [{_bound(low)}, {_bound(high)}], '
                                 f'got {value!r}')
        if self.blue_hue_min > self.blue_hue_max:
            raise ValueError(f'blue_hue_min {self.blue_hue_min} > blue_hue_max '
                             f'{self.blue_hue_max}: only the red range may wrap through 0')

    def replace(self, **changes) -> 'EstimatorParameters':
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def red_range(self) -> HsvRange:
        return HsvRange(self.red_hue_min, self.red_hue_max, self.red_sat_min, self.red_val_min)

    @property
    def blue_range(self) -> HsvRange:
        return HsvRange(self.blue_hue_min, self.blue_hue_max, self.blue_sat_min,
                        self.blue_val_min)

    @property
    def calibrated(self) -> bool:
        """True when a calibration (L0 > 0) is set; the gate then uses root, L0 and axis."""
        return self.straight_length_px > 0.0

    @property
    def root_px(self):
        return (self.root_x_px, self.root_y_px)


#: (name, low, high) of the float fields.
FLOAT_RANGES = (
    ('base_axis_rad', -2 * math.pi, 2 * math.pi),
    ('straight_length_px', 0.0, 1e5),
    ('root_x_px', -1e5, 1e5),
    ('root_y_px', -1e5, 1e5),
    ('locus_tolerance_px', 0.5, 1e4),
    ('root_tolerance_px', 0.5, 1e4),
    ('max_angle_rad', 0.1, 2 * math.pi),
    ('max_rate_rad_s', 0.0, 1e6),
    ('rate_margin_rad', 0.0, 2 * math.pi),
    ('max_area_ratio', 1.0, 1e3),
)
#: (name, low, high) of the integer fields that are not hue/saturation/value.
INT_RANGES = (
    ('calibration_width_px', 0, 100000), ('calibration_height_px', 0, 100000),
    ('root_area_px', 0, 10**7), ('tip_area_px', 0, 10**7),
    ('min_blob_area_px', 1, 10**6), ('morph_kernel_px', 0, 31),
    ('coarse_step', 1, 16), ('window_margin_px', 1, 200),
    ('paper_threshold', 0, 254), ('weight_floor', 0, 254),
)
#: (name, low, high) of the marker colour ranges: OpenCV's hue 0..179, saturation/value 0..255.
HSV_RANGES = tuple((f'{marker}_{key}', 0, high) for marker in ('red', 'blue')
                   for key, high in (('hue_min', 179), ('hue_max', 179), ('sat_min', 255),
                                     ('val_min', 255)))
#: name -> (low, high), inclusive, of every numeric field: the one home of the bounds
#: (the node's ParamSpecs are made from it, node_parameters.py).
RANGES = {name: (low, high) for name, low, high in FLOAT_RANGES + INT_RANGES + HSV_RANGES}
