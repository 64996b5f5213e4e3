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

"""The plant node's parameters: declarations, and one mapping onto the pure dataclasses.

`SPECS` declares every parameter of `ros2 run plant_sim plant` (description,
unit, range). Defaults come from the dataclasses, which stay the single
source of defaults and validity rules: PlantParameters (plant_sim.dynamics),
CameraParameters (plant_sim.camera), NodeSettings (below: what only the node
uses) and, for the actuator, actuator_model.overrides (the override rule that
the controller and the analysis use as well).

`build_parameters(values)` -> (PlantParameters, CameraParameters) and
`node_settings(values)` -> NodeSettings are pure (no rclpy): the node, the
analysis and the launch path call them on a {name: value} mapping (missing
names take their defaults); ValueError names the parameter and the value.

A ParamSpec range may be narrower than what its dataclass accepts (a
physically plausible range where the dataclass only needs "> 0"); every such
edge is listed in NARROWER with the reason, and a test checks both the
agreeing and the narrower edges.
"""

import math
import numbers
from dataclasses import dataclass, fields
from typing import Mapping, Optional

from actuator_model import ActuatorParameters
from actuator_model.grip import DiscObject
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA
from actuator_model.overrides import ACTUATOR_YAML, OVERRIDE_DEFAULTS, resolve_actuator
from actuator_model.rig import NOMINAL_DEAD_ZONE_PA, SAFETY_CAP_PA
from actuator_ros_utils import compressed_image
from actuator_ros_utils.command_timeout import MAX_TIMEOUT_REASON, MAX_TIMEOUT_S
from actuator_ros_utils.param_spec import ParamSpec, is_finite_real

from .camera import CameraParameters
from .dynamics import STATIC_MODELS, PlantParameters

#: Frame rate limits [Hz]: 0.1 Hz for a slide show, 200 Hz beyond any camera of the setup.
CAMERA_RATE_RANGE_HZ = (0.1, 200.0)
#: Command timeout limits [s]: above one command period at 100 Hz; at most the contract's
#: MAX_TIMEOUT_S (actuator_ros_utils.command_timeout).
COMMAND_TIMEOUT_RANGE_S = (0.01, MAX_TIMEOUT_S)
#: Highest regulator floor [Pa]: half the nominal dead zone, so that the pressure a command
#: timeout falls to leaves the actuator straight.
REGULATOR_MIN_MAX_PA = 0.5 * NOMINAL_DEAD_ZONE_PA
#: /clock messages per simulated second; the clock's resolution is their inverse.
CLOCK_RATE_RANGE_HZ = (1.0, 1000.0)
#: Simulated seconds per wall-clock second. Message latencies grow with it in simulated
#: time; up to 2x the closed loop was measured as at 1x (docs/plant_sim.md, "Simulation time").
REAL_TIME_FACTOR_RANGE = (0.05, 2.0)
#: Camera latency in frames: 0 (the image shows the plant at its frame time) to 5.
CAMERA_LATENCY_RANGE_FRAMES = (0, 5)


#: The default object (off unless object_enabled): a 1 mm disc the tip meets head-on at
#: 2 rad (actuator_model.grip.head_on_disc(2.0, 1e-3, 7.26e-3), rounded).
OBJECT_DEFAULT = DiscObject(2.33e-3, 5.37e-3, 1.0e-3)
#: Object position limits [m]: +-5 cm, seven actuator lengths around the base.
OBJECT_POSITION_RANGE_M = (-0.05, 0.05)
#: Object radius limits [m]: 10 um (a speck) to 2 cm.
OBJECT_RADIUS_RANGE_M = (1e-5, 0.02)
#: Soft object stiffness [N/m]: default and limits (docs/grip.md, "The object in the simulator").
OBJECT_SOFT_STIFFNESS_N_PER_M = 100.0
OBJECT_STIFFNESS_RANGE_N_PER_M = (0.01, 1e7)


@dataclass(frozen=True)
class NodeSettings:
    """What the node itself does with time, topics and safety (SI units).

    camera_rate_hz: frames (and plant/* samples) per second of the node's time.
    frame_id: header.frame_id of the images.
    command_timeout_s: no command for this long -> the setpoint falls to 0 Pa.
    publish_clock: the plant publishes /clock and runs on its own simulation
        time; clock_rate_hz /clock messages per simulated second (at least
        camera_rate_hz); real_time_factor simulated seconds per wall-clock second.
    camera_latency_frames: d >= 0: the image published at frame k is rendered
        from the plant's angle at frame k - d and stamped with that frame's
        capture time (a real camera's latency; the first d frames show the
        first state); plant/angle_true and plant/pressure_true stay current.
    compressed: also publish camera/image_raw/compressed (while subscribed);
        compressed_format, jpeg_quality, png_level as image_transport's
        compressed plugin names them (actuator_ros_utils.compressed_image).
    """

    camera_rate_hz: float = 10.0
    frame_id: str = 'camera_optical_frame'
    command_timeout_s: float = 0.5
    publish_clock: bool = False
    clock_rate_hz: float = 100.0
    real_time_factor: float = 1.0
    compressed: bool = False
    compressed_format: str = compressed_image.DEFAULT_CODEC
    jpeg_quality: int = compressed_image.DEFAULT_JPEG_QUALITY
    png_level: int = compressed_image.DEFAULT_PNG_LEVEL
    camera_latency_frames: int = 0

    def __post_init__(self):
        for name, (low, high) in (('camera_rate_hz', CAMERA_RATE_RANGE_HZ),
                                  ('command_timeout_s', COMMAND_TIMEOUT_RANGE_S),
                                  ('clock_rate_hz', CLOCK_RATE_RANGE_HZ),
                                  ('real_time_factor', REAL_TIME_FACTOR_RANGE)):
            value = getattr(self, name)
            if not (is_finite_real(value) and low <= value <= high):
                raise ValueError(f'{name} must be a number in [{low:g}, {high:g}], got {value!r}')
        if not isinstance(self.frame_id, str):
            raise ValueError(f'frame_id must be a string, got {self.frame_id!r}')
        for name in ('publish_clock', 'compressed'):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f'{name} must be a bool, got {getattr(self, name)!r}')
        if self.compressed_format not in compressed_image.CODECS:
            raise ValueError(f'compressed_format must be one of '
                             f'{", ".join(compressed_image.CODECS)}, '
                             f'got {self.compressed_format!r}')
        for name, (low, high) in (('jpeg_quality', compressed_image.JPEG_QUALITY_RANGE),
                                  ('png_level', compressed_image.PNG_LEVEL_RANGE)):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Integral) and not isinstance(value, bool)
                    and low <= value <= high):
                raise ValueError(f'{name} must be an integer in [{low}, {high}], got {value!r}')
        low, high = CAMERA_LATENCY_RANGE_FRAMES
        value = self.camera_latency_frames
        if not (isinstance(value, numbers.Integral) and not isinstance(value, bool)
                and low <= value <= high):
            raise ValueError(f'camera_latency_frames must be an integer in [{low}, {high}], '
                             f'got {value!r}')
        if self.publish_clock and self.camera_rate_hz > self.clock_rate_hz:
            raise ValueError(f'camera_rate_hz ({self.camera_rate_hz:g}) must not exceed '
                             f'clock_rate_hz ({self.clock_rate_hz:g}) with publish_clock: a frame '
                             'needs a clock step of its own')

    @property
    def frame_period_s(self) -> float:
        return 1.0 / self.camera_rate_hz


_PLANT, _CAMERA, _NODE = PlantParameters(), CameraParameters(), NodeSettings()
_W, _H = _CAMERA.width_px, _CAMERA.height_px

SPECS = (
    ParamSpec(ACTUATOR_YAML, '', 'ActuatorParameters YAML of the true actuator ("" = Table 1);'
              ' youngs_modulus_pa / dead_zone_pa override it only when set to non-defaults',
              read_only=True),
    ParamSpec('youngs_modulus_pa', OVERRIDE_DEFAULTS['youngs_modulus_pa'],
              "True Young's modulus E", 'Pa', 1e4, 1e9),
    ParamSpec('dead_zone_pa', OVERRIDE_DEFAULTS['dead_zone_pa'],
              'True dead zone p_dead: p_eff = max(0, p - p_dead)', 'Pa', 0.0, 30e3),
    ParamSpec('regulator_time_constant_s', _PLANT.regulator_time_constant_s,
              'Regulator first-order time constant', 's', 1e-4, 5.0),
    ParamSpec('tube_delay_s', _PLANT.tube_delay_s, 'Transport delay of the tube', 's', 0.0, 1.0),
    ParamSpec('regulator_min_pa', _PLANT.regulator_min_pa, 'Lowest regulator output (also what '
              'a command timeout falls to if above 0); at most half the nominal dead zone, so '
              'that a command timeout leaves the actuator straight', 'Pa', 0.0,
              REGULATOR_MIN_MAX_PA),
    ParamSpec('regulator_max_pa', _PLANT.regulator_max_pa, 'Highest regulator output', 'Pa',
              1e3, 1e6),
    ParamSpec('safety_cap_pa', NOMINAL_RATED_PRESSURE_PA, 'The pressure limit: commands are '
              'clamped to min(this, regulator_max_pa). Set at start-up only; default the '
              'nominal actuator\'s rated limit p_dead + 0.95 p_crit; at most the 60 kPa of the '
              'safety regulator', 'Pa', 1e3, SAFETY_CAP_PA, read_only=True),
    ParamSpec('static_model', _PLANT.static_model, 'True static pressure-angle law: bellows = '
              'eq. (10), exact = exact moment balance of eqs. (5)-(9), held at 2 pi',
              choices=STATIC_MODELS),
    ParamSpec('natural_frequency_rad_s', _PLANT.natural_frequency_rad_s,
              'Bending natural frequency', 'rad/s', 0.1, 1e4),
    ParamSpec('damping_ratio', _PLANT.damping_ratio, 'Bending damping ratio', '', 0.01, 10.0),
    ParamSpec('internal_step_s', _PLANT.internal_step_s, 'Fixed integration step', 's',
              1e-5, 1e-3, read_only=True),
    ParamSpec('camera_rate_hz', _NODE.camera_rate_hz, 'Camera frame rate (also the state '
              'topics)', 'Hz', *CAMERA_RATE_RANGE_HZ),
    ParamSpec('width_px', _W, 'Image width', 'px', 16, 8192),
    ParamSpec('height_px', _H, 'Image height', 'px', 16, 8192),
    ParamSpec('scale_px_per_m', _CAMERA.scale_px_per_m, 'Image scale', 'px/m', 1.0, 1e7),
    ParamSpec('base_x_fraction', _CAMERA.base_px[0] / _W,
              'Base point x as a fraction of the width', '', 0.0, 1.0),
    ParamSpec('base_y_fraction', _CAMERA.base_px[1] / _H,
              'Base point y as a fraction of the height', '', 0.0, 1.0),
    ParamSpec('base_axis_rad', _CAMERA.base_axis_rad, 'Image direction of the straight '
              'actuator', 'rad', -2 * math.pi, 2 * math.pi),
    ParamSpec('body_width_px', _CAMERA.body_width_px, 'Drawn body width', 'px', 1.0, 100.0),
    ParamSpec('marker_radius_px', _CAMERA.marker_radius_px,
              'Radius of the red tip / blue root markers', 'px', 1.0, 100.0),
    ParamSpec('image_noise_std', _CAMERA.noise_std, 'Gaussian sensor noise', 'grey levels',
              0.0, 100.0),
    ParamSpec('blur_sigma_px', _CAMERA.blur_sigma_px, 'Gaussian blur sigma (0 = none)', 'px',
              0.0, 20.0),
    ParamSpec('illumination_gradient', _CAMERA.illumination_gradient,
              'Relative brightness change across the image', '', 0.0, 1.5),
    ParamSpec('drop_probability', _CAMERA.drop_probability,
              'Probability a frame is dropped (not published)', '', 0.0, 1.0),
    ParamSpec('encoding', _CAMERA.encoding, 'Image encoding', choices=('rgb8', 'bgr8')),
    ParamSpec('frame_id', _NODE.frame_id, 'frame_id of the images'),
    ParamSpec('seed', _CAMERA.seed, 'Seed of the image noise and frame drops', '', 0, 2**31 - 1,
              read_only=True),
    ParamSpec('command_timeout_s', _NODE.command_timeout_s, 'No pressure command for this long '
              '-> the setpoint falls to 0 Pa (said once; said once when commands are back); '
              + MAX_TIMEOUT_REASON, 's', *COMMAND_TIMEOUT_RANGE_S),
    ParamSpec('publish_clock', _NODE.publish_clock, 'Publish /clock and run on simulation '
              'time of our own (other nodes: use_sim_time:=true)', read_only=True),
    ParamSpec('clock_rate_hz', _NODE.clock_rate_hz, '/clock messages per simulated second '
              '(with publish_clock)', 'Hz', *CLOCK_RATE_RANGE_HZ, read_only=True),
    ParamSpec('real_time_factor', _NODE.real_time_factor, 'Simulated seconds per wall-clock '
              'second (with publish_clock)', '', *REAL_TIME_FACTOR_RANGE, read_only=True),
    ParamSpec('camera_latency_frames', _NODE.camera_latency_frames, 'Camera latency: the image '
              'published at frame k shows the plant at frame k - d, stamped with that capture '
              'time (ground-truth topics stay current)', 'frames', *CAMERA_LATENCY_RANGE_FRAMES),
    ParamSpec('compressed', _NODE.compressed, 'Also publish camera/image_raw/compressed '
              '(encoded only while someone subscribes)'),
    ParamSpec('object_enabled', False, 'An object to grip in the body\'s way (a disc, '
              'docs/grip.md); true publishes its contact force on plant/grip_force_true'),
    ParamSpec('object_along_m', OBJECT_DEFAULT.centre_along_m, 'Object centre along the '
              'straight actuator from its base', 'm', *OBJECT_POSITION_RANGE_M),
    ParamSpec('object_lateral_m', OBJECT_DEFAULT.centre_lateral_m, 'Object centre sideways, '
              'positive towards the side the actuator bends to', 'm', *OBJECT_POSITION_RANGE_M),
    ParamSpec('object_radius_m', OBJECT_DEFAULT.radius_m, 'Object radius', 'm',
              *OBJECT_RADIUS_RANGE_M),
    ParamSpec('object_rigid', True, 'Rigid object (a constraint); false: soft with '
              'object_stiffness_n_per_m'),
    ParamSpec('object_stiffness_n_per_m', OBJECT_SOFT_STIFFNESS_N_PER_M, 'Contact stiffness '
              'of a soft object (force per penetration depth)', 'N/m',
              *OBJECT_STIFFNESS_RANGE_N_PER_M),
) + compressed_image.COMPRESSION_SPECS
DEFAULTS = {spec.name: spec.default for spec in SPECS}

#: (parameter, 'min' | 'max') -> why the ParamSpec bound is inside what the dataclass accepts.
NARROWER = {
    ('youngs_modulus_pa', 'min'): 'silicone rubbers: 10 kPa ... 1 GPa covers every one',
    ('youngs_modulus_pa', 'max'): 'silicone rubbers: 10 kPa ... 1 GPa covers every one',
    ('dead_zone_pa', 'max'): 'half the 60 kPa cap; beyond it the actuator would hardly move',
    ('regulator_time_constant_s', 'min'): 'below 0.1 ms the 1 ms step cannot resolve it anyway',
    ('regulator_time_constant_s', 'max'): 'a regulator slower than 5 s is broken',
    ('tube_delay_s', 'max'): 'a delay of 1 s is 340 m of tube',
    ('regulator_min_pa', 'max'): 'the contract: a command timeout must leave the actuator '
                                 'straight (half the nominal dead zone)',
    ('regulator_max_pa', 'min'): 'a regulator of less than 1 kPa cannot move the actuator',
    ('regulator_max_pa', 'max'): 'the safety cap (<= 60 kPa) limits the output anyway',
    ('safety_cap_pa', 'min'): 'a cap below 1 kPa cannot move the actuator',
    ('safety_cap_pa', 'max'): 'the contract: actuator/pressure_cmd stays in [0, 60 kPa]',
    ('natural_frequency_rad_s', 'min'): 'physically plausible bending modes only',
    ('natural_frequency_rad_s', 'max'): 'physically plausible bending modes only',
    ('damping_ratio', 'min'): 'physically plausible damping only',
    ('damping_ratio', 'max'): 'physically plausible damping only',
    ('internal_step_s', 'min'): 'below 10 us the simulator falls behind real time',
    ('scale_px_per_m', 'min'): 'below 1 px/m the actuator is invisible',
    ('scale_px_per_m', 'max'): 'above 1e7 px/m the actuator is kilometres of pixels',
    ('base_x_fraction', 'min'): 'the base point lies in the image',
    ('base_x_fraction', 'max'): 'the base point lies in the image',
    ('base_y_fraction', 'min'): 'the base point lies in the image',
    ('base_y_fraction', 'max'): 'the base point lies in the image',
    ('base_axis_rad', 'min'): 'one turn either way is every direction',
    ('base_axis_rad', 'max'): 'one turn either way is every direction',
    ('body_width_px', 'max'): 'wider bodies hide the markers',
    ('marker_radius_px', 'max'): 'larger markers overlap at large bends',
    ('image_noise_std', 'max'): 'beyond 100 grey levels the image is noise',
    ('blur_sigma_px', 'max'): 'beyond 20 px the markers vanish',
    ('illumination_gradient', 'max'): 'CameraParameters allows < 2 (gain > 0); 1.5 keeps the '
                                      'darkest side at a quarter of the nominal light',
    ('seed', 'max'): 'int32, the portable seed range',
    ('object_along_m', 'min'): 'the object lies within +-5 cm of the base (checked when enabled)',
    ('object_along_m', 'max'): 'the object lies within +-5 cm of the base (checked when enabled)',
    ('object_lateral_m', 'min'):
        'the object lies within +-5 cm of the base (checked when enabled)',
    ('object_lateral_m', 'max'):
        'the object lies within +-5 cm of the base (checked when enabled)',
    ('object_radius_m', 'min'): 'below 10 um the disc is a point (checked when enabled)',
    ('object_radius_m', 'max'): 'above 2 cm the disc is a wall (checked when enabled)',
    ('object_stiffness_n_per_m', 'min'): 'below 0.01 N/m an object gives no measurable force '
                                         'before the body passes through it',
    ('object_stiffness_n_per_m', 'max'): 'above 1e7 N/m use object_rigid',
}


def _value(values: Mapping, name: str):
    return values[name] if name in values else DEFAULTS[name]


def build_parameters(values: Mapping, file_actuator: Optional[ActuatorParameters] = None):
    """(PlantParameters, CameraParameters) from node parameter values; ValueError if invalid.

    `values`: {parameter name: value}, missing names at their defaults.
    `file_actuator`: the actuator of `actuator_yaml` if already loaded (see
    actuator_model.overrides.resolve_actuator, the override rule).
    """
    v = {spec.name: _value(values, spec.name) for spec in SPECS}
    actuator = resolve_actuator(v, file_actuator)
    plant = PlantParameters(
        actuator=actuator, regulator_time_constant_s=v['regulator_time_constant_s'],
        tube_delay_s=v['tube_delay_s'], regulator_min_pa=v['regulator_min_pa'],
        regulator_max_pa=v['regulator_max_pa'], safety_cap_pa=v['safety_cap_pa'],
        natural_frequency_rad_s=v['natural_frequency_rad_s'],
        damping_ratio=v['damping_ratio'], internal_step_s=v['internal_step_s'],
        static_model=v['static_model'], seed=v['seed'], grip_object=grip_object(v),
        # The chamber starts where the regulator rests: its lowest output.
        initial_pressure_pa=v['regulator_min_pa'])
    camera = CameraParameters(
        width_px=v['width_px'], height_px=v['height_px'], scale_px_per_m=v['scale_px_per_m'],
        base_px=(v['base_x_fraction'] * v['width_px'], v['base_y_fraction'] * v['height_px']),
        base_axis_rad=v['base_axis_rad'], body_width_px=v['body_width_px'],
        marker_radius_px=v['marker_radius_px'], noise_std=v['image_noise_std'],
        blur_sigma_px=v['blur_sigma_px'], illumination_gradient=v['illumination_gradient'],
        drop_probability=v['drop_probability'], encoding=v['encoding'], seed=v['seed'])
    return plant, camera


def grip_object(values: Mapping) -> Optional[DiscObject]:
    """Return the object of the object_* parameters, or None when object_enabled is false."""
    v = {spec.name: _value(values, spec.name) for spec in SPECS if spec.name.startswith('object_')}
    if not v['object_enabled']:
        return None
    return DiscObject(v['object_along_m'], v['object_lateral_m'], v['object_radius_m'],
                      math.inf if v['object_rigid'] else v['object_stiffness_n_per_m'])


def node_settings(values: Mapping) -> NodeSettings:
    """NodeSettings from node parameter values (missing names at their defaults)."""
    return NodeSettings(**{f.name: _value(values, f.name) for f in fields(NodeSettings)})
