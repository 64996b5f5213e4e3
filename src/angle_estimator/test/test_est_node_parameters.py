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

"""Node parameters -> EstimatorParameters / NodeSettings: one function, one set of rules.

The dataclasses are the single source of defaults and validity: each
ParamSpec's default is the dataclass default, and at every edge of every
range the ParamSpec check (what the node refuses first) and the dataclass
validation agree.
"""

import dataclasses
import math
import pathlib

import numpy as np
import pytest

from actuator_ros_utils.param_spec import check_value
from angle_estimator.node_parameters import (ESTIMATOR_SPECS, NODE_SPECS, SPECS, TRANSPORTS,
                                             NodeSettings, build_parameters,
                                             estimator_parameters)
from angle_estimator.param_file import load_parameters
from angle_estimator.parameters import METHODS, RANGES, EstimatorParameters

CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'estimator.yaml'
#: fields whose rules involve another field: set the partner so only the range decides
PARTNERS = {('blue_hue_min', 'max'): {'blue_hue_max': 179},
            ('blue_hue_max', 'min'): {'blue_hue_min': 0}}
NUMERIC = [spec for spec in SPECS
           if spec.min_value is not None or spec.max_value is not None]


def _dataclass_accepts(name, value, partners=()):
    try:
        build_parameters({name: value, **dict(partners)})
    except ValueError:
        return False
    return True


def _outside(spec, edge):
    bound = spec.min_value if edge == 'min' else spec.max_value
    if isinstance(spec.default, int):
        return bound - 1 if edge == 'min' else bound + 1
    return math.nextafter(bound, -math.inf if edge == 'min' else math.inf)


def test_each_field_is_a_parameter_with_the_dataclass_default_and_type():
    for cls, specs in ((EstimatorParameters, ESTIMATOR_SPECS), (NodeSettings, NODE_SPECS)):
        defaults = cls()
        assert [s.name for s in specs] == [f.name for f in dataclasses.fields(cls)]
        for spec in specs:
            value = getattr(defaults, spec.name)
            assert spec.default == value and type(spec.default) is type(value), spec.name
    assert {s.name: s.choices for s in SPECS if s.choices} == {
        'method': METHODS, 'image_transport': TRANSPORTS}
    assert [s.name for s in SPECS if s.read_only] == ['image_transport']
    assert {s.name for s in NUMERIC} == set(RANGES) | {'warn_period_s'}


@pytest.mark.parametrize('edge', ['min', 'max'])
@pytest.mark.parametrize('spec', NUMERIC, ids=lambda s: s.name)
def test_spec_ranges_and_dataclass_validation_agree_at_the_edges(spec, edge):
    partners = PARTNERS.get((spec.name, edge), {})
    bound = spec.min_value if edge == 'min' else spec.max_value
    inside = type(spec.default)(bound)
    outside = _outside(spec, edge)
    assert check_value(spec, inside) is None and _dataclass_accepts(spec.name, inside, partners)
    assert check_value(spec, outside) is not None, (spec.name, outside)
    assert not _dataclass_accepts(spec.name, outside, partners), (spec.name, outside)


@pytest.mark.parametrize('spec', NUMERIC, ids=lambda s: s.name)
def test_numpy_and_other_real_numbers_are_accepted_by_both_and_stored_as_python(spec):
    value = np.float32(spec.default) if isinstance(spec.default, float) \
        else np.int64(spec.default)
    assert check_value(spec, value) is None
    params, settings = build_parameters({spec.name: value})
    stored = getattr(params if spec.name in RANGES else settings, spec.name)
    assert type(stored) is type(spec.default) and stored == pytest.approx(spec.default, rel=1e-6)


@pytest.mark.parametrize('values, match', [
    ({'method': 'magic'}, 'method must be one of hsv, paper'),
    ({'image_transport': 'theora'}, 'image_transport must be one of raw, compressed'),
    ({'joint_name': ''}, 'joint_name must be a non-empty string'),
    ({'warn_period_s': float('nan')}, 'warn_period_s must be a finite number'),
    ({'warn_period_s': True}, 'warn_period_s must be a finite number'),
    ({'blue_hue_min': 140, 'blue_hue_max': 120}, 'only the red range may wrap'),
    ({'coarse_step': 2.0}, 'coarse_step must be of type int'),
    ({'max_chord_ratio': 0.5, 'bogus': 1}, 'unknown estimator parameters: bogus, max_chord'),
])
def test_invalid_values_are_refused_with_the_reason(values, match):
    with pytest.raises(ValueError, match=match):
        build_parameters(values)


def test_build_parameters_splits_coerces_and_keeps_the_base():
    base = EstimatorParameters(method='paper')
    params, settings = build_parameters(
        {'straight_length_px': 200, 'joint_name': 'bend', 'warn_period_s': 1}, base,
        NodeSettings(image_transport='compressed'))
    assert params == base.replace(straight_length_px=200.0)
    assert type(params.straight_length_px) is float and params.method == 'paper'
    assert settings == NodeSettings('compressed', 'bend', 1.0)
    assert build_parameters({}) == (EstimatorParameters(), NodeSettings())
    assert estimator_parameters({'track': False, 'joint_name': 'x'}) == \
        EstimatorParameters(track=False)


def test_the_shipped_file_holds_every_default_and_loads_offline():
    import yaml
    section = yaml.safe_load(CONFIG.read_text())['/**']['ros__parameters']
    assert section == {spec.name: spec.default for spec in SPECS}
    # Before: the offline tools refused the node's own file ('unknown ... warn_period_s').
    assert load_parameters(CONFIG) == EstimatorParameters()
