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

"""The node's parameters against ControllerParameters: one source of defaults and rules."""

import math

import numpy as np
import pytest

from actuator_model import TABLE1
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA
from actuator_model.overrides import OVERRIDE_DEFAULTS
from actuator_ros_utils.param_spec import check_value
from operator_controller import ControllerParameters, LagModel
from operator_controller.node_parameters import (DEFAULT_VALUES, DEFAULTS, FIELD_NAMES, SPECS,
                                                 build_parameters)

BY_NAME = {spec.name: spec for spec in SPECS}
NUMERIC = [spec for spec in SPECS if isinstance(spec.default, float)]
#: Parameters that are not ControllerParameters fields (the Supervisor's); reference:
#: check_reference, below.
NOT_FIELDS = {'watchdog_timeout_s', 'startup_grace_s', 'angle_margin_rad', 'reference'}

#: Edges where the parameter's range is the dataclass's own bound (ActuatorParameters' or
#: LagModel's for theirs): one step outside, the dataclass refuses. 'open': the bound is
#: exclusive, so the edge itself is refused and one step inside is accepted.
DATACLASS_EDGES = {
    ('k_ratio', 'min'): 'open', ('kp', 'min'): 'closed', ('ki', 'min'): 'closed',
    ('pi_kp', 'min'): 'closed', ('pi_ki', 'min'): 'closed', ('p_min_pa', 'min'): 'closed',
    ('p_max_pa', 'max'): 'closed',
    ('pressure_margin', 'min'): 'closed',
    ('tube_delay_s', 'min'): 'closed', ('dead_zone_pa', 'min'): 'closed',
    ('tracking_kp', 'min'): 'closed', ('tracking_ki', 'min'): 'closed',
    ('feedforward_gain', 'min'): 'open', ('feedforward_gain', 'max'): 'closed',
    ('feedforward_max_gain', 'min'): 'closed', ('rest_band_pa', 'min'): 'closed',
    ('reference_model_time_constant_s', 'min'): 'closed', ('linearised_kp', 'min'): 'closed',
    ('linearised_ki', 'min'): 'closed', ('linearised_feedforward_gain', 'min'): 'closed',
}
#: Other values an edge needs to be valid at all (the clamp must stay above p_min, and only a
#: stiff actuator has its model limit at the 60 kPa cap).
STIFF = {'youngs_modulus_pa': 1e8}
CONTEXT = {('p_min_pa', 'max'): dict(STIFF, p_max_pa=60e3), ('p_max_pa', 'max'): STIFF}


def test_every_default_comes_from_the_dataclass():
    for name in FIELD_NAMES:
        if name != 'p_max_pa':   # below
            assert BY_NAME[name].default == getattr(DEFAULTS, name), name
    for name in ('regulator_time_constant_s', 'tube_delay_s', 'natural_frequency_rad_s',
                 'damping_ratio'):
        assert BY_NAME[name].default == getattr(LagModel(), name), name
    for name, default in OVERRIDE_DEFAULTS.items():  # the rule shared with the plant
        assert BY_NAME[name].default == default == getattr(DEFAULTS.actuator, name), name
    assert BY_NAME['pi_kp'].default == 250.0 and BY_NAME['pi_ki'].default == 6000.0
    assert BY_NAME['K'].default == 0.0 == DEFAULTS.K  # 0 = scheduled
    # The node's limit: the nominal rated one, fixed at start-up (the dataclass's None leaves
    # the model term alone, for the analysis of a model).
    assert BY_NAME['p_max_pa'].default == NOMINAL_RATED_PRESSURE_PA and DEFAULTS.p_max_pa is None
    assert BY_NAME['p_max_pa'].read_only and BY_NAME['p_max_pa'].max_value == 60e3
    assert build_parameters({}) == DEFAULTS.replace(p_max_pa=NOMINAL_RATED_PRESSURE_PA)
    assert build_parameters({}).max_pressure_pa == DEFAULTS.max_pressure_pa
    mapped = set(FIELD_NAMES) | set(OVERRIDE_DEFAULTS) | {'actuator_yaml'}
    assert set(BY_NAME) == mapped | NOT_FIELDS  # every parameter is accounted for
    assert {'K', 'p_max_pa', 'mode', 'ki', 'sample_period_s'} <= set(FIELD_NAMES)


def _edge(spec, side):
    return spec.min_value if side == 'min' else spec.max_value


def _step(value, side, outward):
    toward = -math.inf if (side == 'min') == outward else math.inf
    return math.nextafter(value, toward)


@pytest.mark.parametrize('spec', [s for s in NUMERIC if s.name not in NOT_FIELDS],
                         ids=lambda s: s.name)
@pytest.mark.parametrize('side', ['min', 'max'])
def test_parameter_ranges_agree_with_the_dataclass_at_their_edges(spec, side):
    edge = _edge(spec, side)
    assert edge is not None, f'{spec.name} has no {side}: every parameter has a range'
    context = CONTEXT.get((spec.name, side), {})

    def build(value):
        return build_parameters(dict(DEFAULT_VALUES, **context, **{spec.name: value}))

    kind = DATACLASS_EDGES.get((spec.name, side))
    inside = _step(edge, side, outward=False)
    assert check_value(spec, inside) is None
    build(inside)  # just inside the range: valid
    if kind == 'open':
        with pytest.raises(ValueError):
            build(edge)
    else:
        build(edge)
    if kind is not None:
        with pytest.raises(ValueError):
            build(_step(edge, side, outward=True))


@pytest.mark.parametrize('side, value, valid', [('min', 0.0, True), ('min', -1e-12, False),
                                                ('max', 4.4396, True), ('max', 4.44, False)])
def test_reference_edges_are_check_references(side, value, valid):
    """[0, reachable maximum], inclusive; the maximum depends on the parameters in force."""
    values = dict(DEFAULT_VALUES, reference=value)
    if valid:
        build_parameters(values)
    else:
        with pytest.raises(ValueError, match='reference'):
            build_parameters(values)


def test_k_ratio_has_one_rule():
    with pytest.raises(ValueError, match='k_ratio must be > 0.5'):
        ControllerParameters(k_ratio=0.5)
    assert ControllerParameters(k_ratio=math.nextafter(0.5, 1.0)).k_ratio > 0.5
    assert (BY_NAME['k_ratio'].min_value == 0.5
            and 'must be > 0.5' in BY_NAME['k_ratio'].description)


@pytest.mark.parametrize('kind', [np.float64, np.float32, np.int64])
def test_numpy_numbers_are_accepted_and_bools_refused(kind):
    params = ControllerParameters(mode='paper_loop', kp=kind(1), ki=kind(3),
                                  k_ratio=kind(2), sample_period_s=kind(1) / 20,
                                  p_max_pa=kind(12000), K=-kind(1) / 1e9,
                                  rest_samples=kind(1), actuator=TABLE1,
                                  regulator_time_constant_s=kind(1) / 20,
                                  tube_delay_s=kind(0))
    assert params.max_pressure_pa == 12000.0
    assert build_parameters(dict(DEFAULT_VALUES, kp=kind(1), dead_zone_pa=kind(1500),
                                 regulator_time_constant_s=kind(1) / 10)).kp == 1.0
    with pytest.raises(ValueError, match='kp must be a finite number'):
        ControllerParameters(kp=True)
    with pytest.raises(ValueError, match='tube_delay_s'):
        LagModel(tube_delay_s=False)
    with pytest.raises(ValueError, match='tube_delay_s'):
        ControllerParameters(tube_delay_s=False)


def test_build_parameters_maps_every_field_and_the_special_values():
    values = dict(DEFAULT_VALUES, mode='paper_loop', K=-1e-9, p_max_pa=12e3, ki=3.0,
                  tube_delay_s=0.03, design_model='hooke_fit', youngs_modulus_pa=1.1e6)
    params = build_parameters(values)
    assert params.K == -1e-9 and params.p_max_pa == 12e3 and params.ki == 3.0
    assert params.lag.tube_delay_s == 0.03 and params.design_model == 'hooke_fit'
    assert params.actuator == TABLE1.replace(youngs_modulus_pa=1.1e6, dead_zone_pa=2000.0)
    assert build_parameters({'K': 0.0}).K == 0.0
    with pytest.raises(ValueError, match='p_max_pa'):   # 0 no longer means "from the model"
        build_parameters({'p_max_pa': 0.0})
