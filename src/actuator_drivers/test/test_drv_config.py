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

"""The shipped parameter files say exactly what the nodes declare, with the same defaults."""

import pathlib

import pytest
import yaml

from actuator_drivers.camera_driver import CAMERA_SPECS, build_camera_config
from actuator_drivers.camera_node import SPECS as CAMERA_NODE_SPECS
from actuator_drivers.regulator import SPECS as REGULATOR_SPECS, build_regulator_config
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA

CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'config'


@pytest.mark.parametrize('filename, specs', [('camera.yaml', CAMERA_NODE_SPECS),
                                             ('regulator.yaml', REGULATOR_SPECS)])
def test_config_file_matches_the_declared_defaults(filename, specs):
    values = yaml.safe_load((CONFIG / filename).read_text())['/**']['ros__parameters']
    defaults = {spec.name: spec.default for spec in specs}
    assert set(values) == set(defaults)
    for name, value in values.items():
        assert value == pytest.approx(defaults[name]) if isinstance(value, float) \
            else value == defaults[name], name


def test_the_defaults_build():
    build_camera_config({spec.name: spec.default for spec in CAMERA_SPECS})
    config = build_regulator_config({spec.name: spec.default for spec in REGULATOR_SPECS})
    assert config.calibration.max_pressure_pa == NOMINAL_RATED_PRESSURE_PA  # the rated limit
