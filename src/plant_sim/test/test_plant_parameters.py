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

"""plant_sim.parameters: defaults from the dataclasses, ranges agreeing with them, one mapping."""

import math

import numpy as np
import pytest

from actuator_model import TABLE1
from actuator_model.overrides import NOMINAL_DEAD_ZONE_PA
from actuator_ros_utils.param_spec import check_value
from plant_sim.camera import CameraParameters
from plant_sim.dynamics import PlantParameters
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA
from plant_sim.parameters import (DEFAULTS, NARROWER, SPECS, NodeSettings, build_parameters,
                                  node_settings)

NUMERIC_EDGES = [(spec, side) for spec in SPECS
                 if isinstance(spec.default, (int, float)) and not isinstance(spec.default, bool)
                 for side in ('min', 'max')
                 if getattr(spec, f'{side}_value') is not None]


def maps(values) -> bool:
    """Tell whether the dataclasses accept the values (both mappings), False on ValueError."""
    try:
        build_parameters(values)
        node_settings(values)
    except ValueError:
        return False
    return True


def beyond(spec, side):
    bound = getattr(spec, f'{side}_value')
    if isinstance(spec.default, int):
        return bound - 1 if side == 'min' else bound + 1
    return math.nextafter(bound, -math.inf if side == 'min' else math.inf)


def test_plant_parameters_defaults_are_the_dataclass_defaults():
    plant, camera = build_parameters(DEFAULTS)
    # The deliberate differences: the node's nominal dead zone (docs/plant_sim.md) and its
    # pressure limit, the nominal actuator's rated one (docs/safety.md).
    assert plant == PlantParameters(actuator=TABLE1.replace(dead_zone_pa=NOMINAL_DEAD_ZONE_PA),
                                    safety_cap_pa=NOMINAL_RATED_PRESSURE_PA)
    assert camera == CameraParameters()
    assert node_settings(DEFAULTS) == NodeSettings()
    assert build_parameters({}) == (plant, camera)  # missing names take their defaults


@pytest.mark.parametrize('spec, side', NUMERIC_EDGES,
                         ids=[f'{s.name}-{side}' for s, side in NUMERIC_EDGES])
def test_plant_parameters_ranges_agree_with_the_dataclasses_at_the_edges(spec, side):
    bound = getattr(spec, f'{side}_value')
    at = dict(DEFAULTS, **{spec.name: type(spec.default)(bound)})
    assert check_value(spec, at[spec.name]) is None
    assert maps(at), f'{spec.name} = {bound!r} passes its ParamSpec but not the dataclass'
    out = dict(DEFAULTS, **{spec.name: beyond(spec, side)})
    assert check_value(spec, out[spec.name]) is not None
    if (spec.name, side) in NARROWER:
        assert maps(out), f'{spec.name} {side}: listed as narrower but the dataclass refuses too'
    else:
        assert not maps(out), (f'{spec.name} = {out[spec.name]!r} refused by its ParamSpec but '
                               'accepted by the dataclass: list it in NARROWER with a reason')


def test_plant_parameters_narrower_lists_only_declared_edges_with_reasons():
    edges = {(spec.name, side) for spec, side in NUMERIC_EDGES}
    assert set(NARROWER) <= edges
    assert all(reason.strip() for reason in NARROWER.values())


@pytest.mark.parametrize('spec', [s for s in SPECS if s.choices], ids=lambda s: s.name)
def test_plant_parameters_choices_agree_with_the_dataclasses(spec):
    for choice in spec.choices:
        assert check_value(spec, choice) is None and maps(dict(DEFAULTS, **{spec.name: choice}))
    assert check_value(spec, 'nonsense') is not None
    assert not maps(dict(DEFAULTS, **{spec.name: 'nonsense'}))


def test_plant_parameters_accept_numpy_and_other_real_numbers():
    values = {}
    for spec in SPECS:
        value = spec.default
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            continue
        # Integers for float parameters too: every numbers.Real must do.
        values[spec.name] = (np.int64(value) if isinstance(value, int) or float(value).is_integer()
                             else np.float32(value) if spec.name != 'internal_step_s'
                             else np.float64(value))
        assert check_value(spec, values[spec.name]) is None, spec.name
    plant, camera = build_parameters(values)
    assert plant.regulator_max_pa == 100e3 and camera.width_px == 640
    assert node_settings(values).camera_rate_hz == 10.0


def test_plant_parameters_map_each_value_to_its_field():
    plant, camera = build_parameters({'tube_delay_s': 0.05, 'width_px': 320, 'height_px': 200,
                                      'base_x_fraction': 0.25, 'image_noise_std': 2.0,
                                      'static_model': 'exact', 'seed': 3,
                                      'youngs_modulus_pa': 1.1e6})
    assert plant.tube_delay_s == 0.05 and plant.static_model == 'exact' and plant.seed == 3
    assert plant.actuator == TABLE1.replace(youngs_modulus_pa=1.1e6, dead_zone_pa=2000.0)
    assert (camera.width_px, camera.height_px, camera.noise_std, camera.seed) == (320, 200, 2.0, 3)
    assert camera.base_px == pytest.approx((80.0, 200 * 370.0 / 480.0))
    settings = node_settings({'camera_rate_hz': 30.0, 'publish_clock': True})
    assert settings.frame_period_s == pytest.approx(1 / 30) and settings.publish_clock


def test_plant_parameters_the_actuator_file_follows_the_override_rule(tmp_path):
    path = tmp_path / 'true.yaml'
    TABLE1.replace(youngs_modulus_pa=1.3e6, dead_zone_pa=2500.0).to_yaml(path)
    plant, _ = build_parameters(dict(DEFAULTS, actuator_yaml=str(path)))
    assert (plant.actuator.youngs_modulus_pa, plant.actuator.dead_zone_pa) == (1.3e6, 2500.0)
    plant, _ = build_parameters(dict(DEFAULTS, actuator_yaml=str(path), dead_zone_pa=0.0))
    assert (plant.actuator.youngs_modulus_pa, plant.actuator.dead_zone_pa) == (1.3e6, 0.0)


@pytest.mark.parametrize('changes, words', [
    ({'regulator_min_pa': 20e3, 'safety_cap_pa': 10e3}, 'safety_cap_pa'),
    ({'camera_rate_hz': 0.0}, 'camera_rate_hz'),
    ({'frame_id': 3}, 'frame_id'),
    ({'publish_clock': 1}, 'publish_clock'),
    ({'seed': -1}, 'seed'),
])
def test_plant_parameters_invalid_values_raise_naming_them(changes, words):
    with pytest.raises(ValueError, match=words):
        build_parameters(changes)
        node_settings(changes)
