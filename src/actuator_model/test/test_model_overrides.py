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

"""resolve_actuator: the one rule making actuator_yaml + E / p_dead parameters into an actuator."""

import numpy as np
import pytest

from actuator_model import TABLE1
from actuator_model.overrides import (NOMINAL_DEAD_ZONE_PA, OVERRIDE_DEFAULTS, effective_values,
                                      refused_update, resolve_actuator)

FITTED = TABLE1.replace(youngs_modulus_pa=1.15e6, dead_zone_pa=3100.0, n_bellows=12)


@pytest.fixture
def fitted_yaml(tmp_path):
    path = tmp_path / 'fitted.yaml'
    FITTED.to_yaml(path)
    return str(path)


def test_overrides_without_a_file_apply_the_values_defaults_included():
    assert resolve_actuator({}) == TABLE1.replace(dead_zone_pa=NOMINAL_DEAD_ZONE_PA)
    got = resolve_actuator({'actuator_yaml': '', 'youngs_modulus_pa': 1.2e6,
                            'dead_zone_pa': 0.0, 'unrelated': 5})
    assert got == TABLE1.replace(youngs_modulus_pa=1.2e6, dead_zone_pa=0.0)


def test_overrides_a_file_wins_over_values_at_their_defaults(fitted_yaml):
    # As a full parameter file (shipped YAMLs, the runner's) lists them.
    values = dict(OVERRIDE_DEFAULTS, actuator_yaml=fitted_yaml)
    assert resolve_actuator(values) == FITTED
    assert resolve_actuator({'actuator_yaml': fitted_yaml}) == FITTED


@pytest.mark.parametrize('name, value', [('youngs_modulus_pa', 0.8e6), ('dead_zone_pa', 0.0),
                                         ('dead_zone_pa', np.float32(1500.0))])
def test_overrides_a_value_off_its_default_replaces_the_files(fitted_yaml, name, value):
    values = dict(OVERRIDE_DEFAULTS, actuator_yaml=fitted_yaml, **{name: value})
    got = resolve_actuator(values)
    assert got == FITTED.replace(**{name: float(value)})
    assert got.n_bellows == 12  # the rest still from the file


def test_overrides_a_preloaded_file_actuator_is_used_instead_of_reading(tmp_path):
    missing = str(tmp_path / 'not_there.yaml')
    assert resolve_actuator({'actuator_yaml': missing}, file_actuator=FITTED) == FITTED
    with pytest.raises(OSError):
        resolve_actuator({'actuator_yaml': missing})


def test_overrides_invalid_values_raise_naming_the_field():
    with pytest.raises(ValueError, match='dead_zone_pa'):
        resolve_actuator({'dead_zone_pa': -1.0})


def test_overrides_effective_values_read_back_the_same_actuator(fitted_yaml):
    got = resolve_actuator({'actuator_yaml': fitted_yaml})
    back = dict(effective_values(got), actuator_yaml=fitted_yaml)
    assert back['dead_zone_pa'] == 3100.0
    assert resolve_actuator(back) == got


def test_overrides_an_update_to_the_default_under_a_file_is_refused_with_the_reason(fitted_yaml):
    values = dict(OVERRIDE_DEFAULTS, actuator_yaml=fitted_yaml, dead_zone_pa=3100.0)
    update = {'dead_zone_pa': NOMINAL_DEAD_ZONE_PA}
    reason = refused_update(update, resolve_actuator(dict(values, **update)))
    assert 'dead_zone_pa = 2000' in reason and '3100' in reason and 'actuator_yaml' in reason
    update = {'dead_zone_pa': 2500.0, 'other': 1}
    assert refused_update(update, resolve_actuator(dict(values, **update))) is None
    # Without a file every value takes effect, the default included.
    update = {'dead_zone_pa': 2000.0}
    assert refused_update(update, resolve_actuator(dict(update, actuator_yaml=''))) is None
