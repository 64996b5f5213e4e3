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

import math

import numpy as np
import pytest

from actuator_ros_utils.param_spec import (ParamSpec, check_value, help_text, is_finite_real,
                                          is_real, unknown_names,
                                          unknown_names_text)

GAIN = ParamSpec('kp', 1.0, 'proportional gain', unit='rad/rad', min_value=0.0, max_value=100.0)
MODE = ParamSpec('mode', 'operator', 'controller kind', choices=('operator', 'pi'))
COUNT = ParamSpec('depth', 10, 'queue depth', min_value=1)
FLAG = ParamSpec('enabled', True, 'on or off')


@pytest.mark.parametrize('spec, value', [
    (GAIN, 0.0), (GAIN, 100.0), (GAIN, 5), (MODE, 'pi'), (COUNT, 1), (FLAG, False),
    (GAIN, np.float64(2.5)), (GAIN, np.float32(2.5)), (GAIN, np.int64(3)), (COUNT, np.int32(4))])
def test_accepts_valid_values(spec, value):
    assert check_value(spec, value) is None


@pytest.mark.parametrize('spec, value, words', [
    (GAIN, -0.1, '>= 0'), (GAIN, 100.5, '<= 100'), (GAIN, math.nan, 'finite'),
    (GAIN, math.inf, 'finite'), (GAIN, 'a', 'number'), (GAIN, True, 'number'),
    (MODE, 'pid', 'one of operator, pi'), (MODE, 3, 'string'),
    (COUNT, 0, '>= 1'), (COUNT, 1.5, 'integer'), (FLAG, 1, 'bool'),
    (GAIN, np.float64(-1.0), '>= 0'), (GAIN, np.float64('nan'), 'finite'),
    (GAIN, np.bool_(True), 'number'), (COUNT, np.float64(2.0), 'integer')])
def test_rejects_with_reason_naming_value(spec, value, words):
    reason = check_value(spec, value)
    assert reason is not None and words in reason and spec.name in reason


def test_invalid_default_is_refused_at_definition():
    with pytest.raises(ValueError, match='kp'):
        ParamSpec('kp', -1.0, 'gain', min_value=0.0)


def test_help_lists_every_parameter_with_range():
    text = help_text('controller', 'Runs it.', [GAIN, MODE])
    assert 'kp (default 1.0 [0, 100])' in text and 'one of operator, pi' in text


def test_unknown_names_come_with_the_closest_declared_names():
    declared = ['safety_cap_pa', 'dead_zone_pa', 'camera_rate_hz', 'use_sim_time']
    unknown = unknown_names(['safty_cap_pa', 'camera_rate_hz', 'zzz'], declared)
    assert unknown == [('safty_cap_pa', ['safety_cap_pa']), ('zzz', [])]
    text = unknown_names_text(unknown, '/arm1/plant')
    assert text == ("unknown parameters for node /arm1/plant: 'safty_cap_pa' (did you mean "
                    "safety_cap_pa?), 'zzz'")
    assert '\n' not in text
    assert unknown_names(['dead_zone_pa'], declared) == []


@pytest.mark.parametrize('value, real, finite', [
    (1.5, True, True), (3, True, True), (np.float32(2.0), True, True), (np.int64(7), True, True),
    (math.inf, True, False), (math.nan, True, False), (True, False, False),
    (np.bool_(True), False, False), ('1.0', False, False), (None, False, False),
    (1 + 0j, False, False),
])
def test_the_one_number_check(value, real, finite):
    assert is_real(value) is real
    assert is_finite_real(value) is finite
