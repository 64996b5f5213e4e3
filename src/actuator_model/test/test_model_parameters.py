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

"""ActuatorParameters: Table 1 defaults, validation rules, YAML round trip."""

import math
import pathlib

import numpy as np
import pytest
import yaml

from actuator_model import TABLE1, ActuatorParameters, default_config_path

CONFIG = pathlib.Path(__file__).resolve().parent.parent / 'config' / 'table1.yaml'


def test_table1_values_are_the_paper_in_si():
    assert TABLE1.unit_length_m == 0.66e-3
    assert TABLE1.thickness_m == 0.15e-3
    assert TABLE1.small_inner_radius_m == 0.25e-3
    assert TABLE1.small_radius_m == 0.325e-3
    assert TABLE1.large_inner_radius_m == 0.85e-3
    assert TABLE1.large_radius_m == 0.925e-3
    assert TABLE1.n_bellows == 11
    assert TABLE1.youngs_modulus_pa == 0.96e6
    assert TABLE1.dead_zone_pa == 0.0
    assert TABLE1.length_m == pytest.approx(7.26e-3, rel=1e-12)


def test_parameters_are_frozen():
    with pytest.raises(AttributeError):
        TABLE1.n_bellows = 3


# (field, bad value, text the message must contain)
INVALID = [
    ('unit_length_m', 0.0, 'unit_length_m must be > 0'),
    ('unit_length_m', -1e-3, 'unit_length_m must be > 0'),
    ('thickness_m', 0.0, 'thickness_m must be > 0'),
    ('small_inner_radius_m', -0.1e-3, 'small_inner_radius_m must be > 0'),
    ('small_radius_m', 0.0, 'small_radius_m must be > 0'),
    ('large_inner_radius_m', -1.0, 'large_inner_radius_m must be > 0'),
    ('large_radius_m', 0.0, 'large_radius_m must be > 0'),
    ('youngs_modulus_pa', 0.0, 'youngs_modulus_pa must be > 0'),
    ('youngs_modulus_pa', -5.0, 'youngs_modulus_pa must be > 0'),
    ('dead_zone_pa', -1.0, 'dead_zone_pa must be >= 0'),
    ('unit_length_m', math.inf, 'unit_length_m must be finite'),
    ('youngs_modulus_pa', math.nan, 'youngs_modulus_pa must be finite'),
    ('dead_zone_pa', math.inf, 'dead_zone_pa must be finite'),
    ('thickness_m', '0.1', 'thickness_m must be a number'),
    ('thickness_m', True, 'thickness_m must be a number'),
    ('n_bellows', 0, 'n_bellows must be an integer >= 1'),
    ('n_bellows', -2, 'n_bellows must be an integer >= 1'),
    ('n_bellows', 2.5, 'n_bellows must be an integer >= 1'),
    ('n_bellows', 11.0, 'n_bellows must be an integer >= 1'),
    ('n_bellows', True, 'n_bellows must be an integer >= 1'),
    # r1 + t < r2: 0.25 + 0.6 = 0.85 mm is not < 0.85 mm
    ('thickness_m', 0.6e-3, 'small_inner_radius_m + thickness_m must be < large_inner_radius_m'),
    ('large_inner_radius_m', 0.3e-3,
     'small_inner_radius_m + thickness_m must be < large_inner_radius_m'),
    # R1 < R2
    ('small_radius_m', 0.925e-3, 'small_radius_m must be < large_radius_m'),
    ('large_radius_m', 0.3e-3, 'small_radius_m must be < large_radius_m'),
]


@pytest.mark.parametrize('field, value, text', INVALID, ids=[f'{f}={v!r}' for f, v, _ in INVALID])
def test_every_invalid_parameter_raises_naming_field_and_value(field, value, text):
    with pytest.raises(ValueError) as info:
        TABLE1.replace(**{field: value})
    message = str(info.value)
    assert text in message
    assert field in message
    assert repr(value) in message or repr(float(value)) in message


def test_numpy_scalars_are_accepted_and_stored_as_python_numbers():
    params = ActuatorParameters(n_bellows=np.int64(5), youngs_modulus_pa=np.float32(1e6),
                                dead_zone_pa=np.float64(100.0))
    assert type(params.n_bellows) is int and params.n_bellows == 5
    assert type(params.youngs_modulus_pa) is float
    assert params.youngs_modulus_pa == pytest.approx(1e6)


def test_yaml_round_trip(tmp_path):
    params = TABLE1.replace(youngs_modulus_pa=1.234567e6, dead_zone_pa=1500.25, n_bellows=9)
    path = tmp_path / 'p.yaml'
    params.to_yaml(path, extra={'fit': {'residual_rms_rad': 0.01}})
    assert ActuatorParameters.from_yaml(path) == params
    assert yaml.safe_load(path.read_text())['fit'] == {'residual_rms_rad': 0.01}


def test_dict_round_trip_and_unknown_key():
    assert ActuatorParameters.from_dict(TABLE1.to_dict()) == TABLE1
    with pytest.raises(ValueError, match='unknown actuator parameter.*radius_mm'):
        ActuatorParameters.from_dict({'radius_mm': 1.0})


def test_installed_table1_yaml_is_table1():
    assert CONFIG.exists()
    assert ActuatorParameters.from_yaml(CONFIG) == TABLE1
    assert ActuatorParameters.from_yaml(default_config_path()) == TABLE1


def test_yaml_partial_keys_and_yaml11_exponents(tmp_path):
    path = tmp_path / 'partial.yaml'
    # PyYAML reads 0.8e6 and 2e3 as strings; they must still load as numbers.
    path.write_text('youngs_modulus_pa: 0.8e6\ndead_zone_pa: 2e3\nn_bellows: "7"\n')
    params = ActuatorParameters.from_yaml(path)
    assert params == TABLE1.replace(youngs_modulus_pa=0.8e6, dead_zone_pa=2000.0, n_bellows=7)


@pytest.mark.parametrize('text, match', [
    ('- 1\n- 2\n', 'expected a mapping'),
    ('actuator: 3\n', "'actuator' must be a mapping"),
    ('actuator:\n  thickness_m: thick\n', "thickness_m must be a number, got 'thick'"),
    ('actuator:\n  large_radius_m: -1.0\n', 'large_radius_m must be > 0'),
])
def test_bad_yaml_raises_value_error(tmp_path, text, match):
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        ActuatorParameters.from_yaml(path)
