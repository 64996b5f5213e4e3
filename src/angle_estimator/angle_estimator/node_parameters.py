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

"""The estimator node's parameters -> EstimatorParameters and NodeSettings (no rclpy).

One pure function, `build_parameters(values)`, turns parameter values (a
node's, a params file's section, a launch file's or an analysis script's
dict) into the two frozen dataclasses. The dataclasses are the single source
of defaults and validity rules: every ParamSpec takes its default from the
dataclass and its numeric range from `parameters.RANGES` (estimation) or
`NODE_RANGES` (node), and a test checks that the ParamSpecs and the
dataclasses' validation agree at every edge. ParamSpec checks come first at
the node (type, range, choices: the reason rclpy reports); what only the
whole set can tell (a blue hue range that wraps, an empty joint name) is the
dataclass's ValueError.
"""

import dataclasses
import numbers
from dataclasses import dataclass
from typing import Mapping, Optional, Tuple

from actuator_ros_utils.param_spec import ParamSpec, is_finite_real

from .parameters import METHODS, RANGES, EstimatorParameters

#: values of `image_transport`, as image_transport names its plugins
TRANSPORTS = ('raw', 'compressed')
#: name -> (low, high), inclusive, of NodeSettings' numeric fields
NODE_RANGES = {'warn_period_s': (0.0, 3600.0)}


@dataclass(frozen=True)
class NodeSettings:
    """What the node does around the estimate: its input, joint_states, warnings."""

    #: camera/image_raw (sensor_msgs/Image) or camera/image_raw/compressed (CompressedImage)
    image_transport: str = 'raw'
    #: name of the bending angle in sensor_msgs/JointState on joint_states (a URDF joint's)
    joint_name: str = 'bending_joint'
    #: shortest interval between two warnings about rejected frames [s]
    warn_period_s: float = 2.0

    def __post_init__(self):
        if self.image_transport not in TRANSPORTS:
            raise ValueError(f'image_transport must be one of {", ".join(TRANSPORTS)}, got '
                             f'{self.image_transport!r}')
        if not isinstance(self.joint_name, str) or not self.joint_name.strip():
            raise ValueError(f'joint_name must be a non-empty string, got {self.joint_name!r}')
        value = self.warn_period_s
        if not is_finite_real(value):
            raise ValueError(f'warn_period_s must be a finite number, got {value!r}')
        low, high = NODE_RANGES['warn_period_s']
        if not low <= value <= high:
            raise ValueError(f'warn_period_s must be in [{low:g}, {high:g}] s, got {value!r}')
        object.__setattr__(self, 'warn_period_s', float(value))

    def replace(self, **changes) -> 'NodeSettings':
        return dataclasses.replace(self, **changes)


#: (description, unit) of every EstimatorParameters field, in the dataclass's order
_ESTIMATOR_TEXT = {
    'method': ('marker detection: hsv (robust) or paper (§3.1 as printed)', ''),
    'base_axis_rad': ('direction of the straight actuator in the image (x right, y down)',
                      'rad'),
    'straight_length_px': ('calibrated straight length L0 root->tip marker (0 = no '
                           'calibration: the geometry gate only checks angle range, rate and '
                           'ambiguity)', 'px'),
    'root_x_px': ('calibrated root (blue marker centre), x', 'px'),
    'root_y_px': ('calibrated root (blue marker centre), y', 'px'),
    'calibration_width_px': ('frame width the calibration is for (0 = any); other sizes: gate '
                             'uncalibrated', 'px'),
    'calibration_height_px': ('frame height the calibration is for (0 = any)', 'px'),
    'root_area_px': ('calibrated area of the root marker (0 = unknown)', 'px'),
    'tip_area_px': ('calibrated area of the tip marker (0 = unknown)', 'px'),
    'geometry_gate': ('accept only marker blobs that fit the calibrated geometry and speed', ''),
    'locus_tolerance_px': ('gate: largest distance of a tip candidate from the arc model '
                           'locus', 'px'),
    'root_tolerance_px': ('gate: largest distance of the root from the calibrated root', 'px'),
    'max_angle_rad': ('gate: largest |angle| the actuator reaches', 'rad'),
    'max_rate_rad_s': ('gate: fastest bending of the actuator (0 = no rate check)', 'rad/s'),
    'rate_margin_rad': ('gate: allowance on top of max_rate_rad_s * frame interval', 'rad'),
    'max_area_ratio': ("gate: largest factor between a marker's area and the calibrated "
                       '(else last accepted) one, either way', '1'),
    'red_hue_min': ('red tip marker: lowest OpenCV hue (wraps through 0 when > max)', '0..179'),
    'red_hue_max': ('red tip marker: highest OpenCV hue', '0..179'),
    'red_sat_min': ('red tip marker: lowest saturation', '0..255'),
    'red_val_min': ('red tip marker: lowest value (brightness)', '0..255'),
    'blue_hue_min': ('blue root marker: lowest OpenCV hue', '0..179'),
    'blue_hue_max': ('blue root marker: highest OpenCV hue', '0..179'),
    'blue_sat_min': ('blue root marker: lowest saturation', '0..255'),
    'blue_val_min': ('blue root marker: lowest value (brightness)', '0..255'),
    'min_blob_area_px': ('smallest accepted marker blob', 'px'),
    'morph_kernel_px': ('opening/closing kernel of the marker masks (0 or 1 = none)', 'px'),
    'intensity_weighted': ('hsv: centroid weighted by colour excess (else plain blob '
                           'centroid)', ''),
    'weight_floor': ('hsv: colour excess below which a pixel has no weight', 'levels'),
    'coarse_step': ('hsv: decimation of the whole-image search', 'px'),
    'window_margin_px': ('hsv: margin of the full-resolution windows around the markers',
                         'px'),
    'track': ("hsv: search near the previous frame's markers first", ''),
    'paper_threshold': ('paper: a pixel is red (blue) when R (B) exceeds grey by more than '
                        'this', 'levels'),
}
_NODE_TEXT = {
    'image_transport': ('input as image_transport names it: raw = camera/image_raw '
                        '(sensor_msgs/Image), compressed = camera/image_raw/compressed '
                        '(sensor_msgs/CompressedImage, JPEG or PNG); set at start-up', ''),
    'joint_name': ('name of the bending angle in sensor_msgs/JointState on joint_states', ''),
    'warn_period_s': ('shortest interval between rejected-frame warnings', 's'),
}
_CHOICES = {'method': METHODS, 'image_transport': TRANSPORTS}
_READ_ONLY = {'image_transport'}  # the subscription is made once


def _specs(cls, texts, ranges):
    defaults = cls()
    names = [field.name for field in dataclasses.fields(cls)]
    if set(names) != set(texts):  # a new field needs its description here
        raise RuntimeError(f'{cls.__name__} fields and their descriptions differ: '
                           f'{sorted(set(names) ^ set(texts))}')
    specs = []
    for name in names:
        text, unit = texts[name]
        low, high = ranges.get(name, (None, None))
        specs.append(ParamSpec(name, getattr(defaults, name), text, unit=unit, min_value=low,
                               max_value=high, choices=_CHOICES.get(name),
                               read_only=name in _READ_ONLY))
    return tuple(specs)


#: one ParamSpec per EstimatorParameters field, same name, default and bounds
ESTIMATOR_SPECS = _specs(EstimatorParameters, _ESTIMATOR_TEXT, RANGES)
#: one ParamSpec per NodeSettings field
NODE_SPECS = _specs(NodeSettings, _NODE_TEXT, NODE_RANGES)
#: every parameter the estimator node declares
SPECS = ESTIMATOR_SPECS + NODE_SPECS
ESTIMATOR_NAMES = frozenset(spec.name for spec in ESTIMATOR_SPECS)
NODE_NAMES = frozenset(spec.name for spec in NODE_SPECS)
_FLOAT_NAMES = frozenset(spec.name for spec in SPECS if isinstance(spec.default, float))


def build_parameters(values: Mapping, base: Optional[EstimatorParameters] = None,
                     settings: Optional[NodeSettings] = None
                     ) -> Tuple[EstimatorParameters, NodeSettings]:
    """(EstimatorParameters, NodeSettings) from parameter values {name: value}.

    Missing names keep `base` / `settings` (default: the dataclasses'
    defaults); an integer for a float parameter (YAML writes 250 for 250.0)
    is taken as a float. A name that is neither an estimator nor a node
    parameter raises ValueError naming it; invalid values raise the
    dataclasses' ValueError with the reason.
    """
    unknown = sorted(set(values) - ESTIMATOR_NAMES - NODE_NAMES)
    if unknown:
        raise ValueError(f'unknown estimator parameters: {", ".join(unknown)}')
    values = {name: float(value) if name in _FLOAT_NAMES and isinstance(value, numbers.Integral)
              and not isinstance(value, bool) else value for name, value in values.items()}
    estimator = {k: v for k, v in values.items() if k in ESTIMATOR_NAMES}
    node = {k: v for k, v in values.items() if k in NODE_NAMES}
    base = base or EstimatorParameters()
    settings = settings or NodeSettings()
    return (base.replace(**estimator) if estimator else base,
            settings.replace(**node) if node else settings)


def estimator_parameters(values: Mapping,
                         base: Optional[EstimatorParameters] = None) -> EstimatorParameters:
    """Return the EstimatorParameters part of `build_parameters` (node parameters checked)."""
    return build_parameters(values, base)[0]
