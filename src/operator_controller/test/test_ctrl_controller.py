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

"""The factory of the modes, what each says about itself, and the reference check."""

import math

import pytest

from actuator_model import TABLE1, angle_from_pressure
from operator_controller import (MODES, BaselinePI, ControllerParameters, LinearisedPI,
                                 OperatorLoopController, PaperLoopController, check_reference,
                                 make_controller)
from operator_controller.controller import state_values

DEAD = TABLE1.replace(dead_zone_pa=2000.0)
OP = ControllerParameters(actuator=DEAD)


def test_the_factory_builds_the_law_of_each_mode():
    kinds = {'operator': OperatorLoopController, 'paper_loop': PaperLoopController,
             'pi': BaselinePI, 'linearised_pi': LinearisedPI}
    assert set(kinds) | {'grasp'} == set(MODES)
    for mode, kind in kinds.items():
        ctrl = make_controller(OP.replace(mode=mode))
        assert type(ctrl) is kind and ctrl.params.mode == mode
    # grasp needs the node's grasp.* values too: operator_controller.grasp builds it
    with pytest.raises(ValueError, match='make_grasp_loop'):
        make_controller(OP.replace(mode='grasp'))


def test_reference_refusal_gives_the_reachable_maximum():
    top = OP.max_reference_rad
    assert top == pytest.approx(float(angle_from_pressure(OP.max_pressure_pa, DEAD)), rel=1e-12)
    assert check_reference(OP, top) == top
    with pytest.raises(ValueError, match=f'reachable maximum {top:.4f} rad.*15.90 kPa'):
        check_reference(OP, top + 0.01)
    lower = OP.replace(p_max_pa=12000.0)
    assert lower.max_reference_rad == pytest.approx(float(angle_from_pressure(12000.0, DEAD)))
    with pytest.raises(ValueError, match='reachable maximum'):
        make_controller(lower).update(0.0, 3.5)
    hooke = OP.replace(design_model='hooke_fit')
    assert hooke.max_reference_rad < top  # the stand-in's own (linear) model reaches less
    with pytest.raises(ValueError, match='>= 0'):
        check_reference(OP, -0.1)


BANK_KEYS = {'model_bank_samples', 'model_bank_slope', 'model_bank_dead_zone_pa',
             'model_bank_lag_s', 'model_bank_delay_s'}


@pytest.mark.parametrize('mode, extra', [
    ('operator', {'integral_pa', 'rest_pairs'} | BANK_KEYS),
    ('paper_loop', {'k_m2_per_pa'}), ('pi', set())])
def test_state_values_say_what_each_law_knows(mode, extra):
    ctrl = make_controller(ControllerParameters(mode=mode, actuator=DEAD))
    ctrl.update(0.0, 3.0)
    values = state_values(ctrl)
    assert set(values) == {'mode', 'saturated'} | extra and values['mode'] == mode


def test_state_values_show_the_bank_fit_once_it_took_over():
    ctrl = make_controller(ControllerParameters(actuator=DEAD))
    values = state_values(ctrl)
    assert values['model_bank_samples'] == 0 and math.isnan(values['model_bank_slope'])
    for _ in range(5):
        ctrl.update(0.0, 0.0)
    y = 0.0
    for k in range(40):   # a plant that follows the reference 2 samples late
        ctrl.update(y, 1.0)
        y = 1.0 if k >= 2 else 0.0
    values = state_values(ctrl)
    assert values['model_bank_samples'] == 45
    assert values['model_bank_slope'] == ctrl.bank_fit.slope > 0.0
    assert values['model_bank_dead_zone_pa'] == ctrl.bank_fit.dead_zone_pa
    off = make_controller(ControllerParameters(actuator=DEAD, model_bank=False))
    assert not BANK_KEYS & set(state_values(off))
