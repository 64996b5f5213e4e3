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

"""The controller of a mode (`make_controller`) and what it says about itself (no rclpy).

Protocol (shared with plant_sim.closed_loop and the node): `reset()`,
`update(angle_rad, reference_rad, dt_s=None) -> pressure_pa` once per
camera sample with the newest measurement, `track(command_pa, angle_rad,
reference_rad)` for a bumpless start, `set_sample_period(period_s) -> bool`.

Modes (parameters.MODES): 'operator' (OperatorLoopController, the default:
the paper's loop of Figs. 6-7 with A = 0, B = D^-1 and a 2-DOF C),
'linearised_pi' (LinearisedPI), 'paper_loop' (PaperLoopController, Fig. 6
sampled literally) and 'pi' (BaselinePI).
"""

import math

from .operator_loop import LinearisedPI, OperatorLoopController
from .parameters import (MODES, SAFETY_CAP_PA, VALID_PERIOD_RANGE_S, ControllerParameters,
                         check_reference)
from .sampled_loops import BaselinePI, PaperLoopController

__all__ = ['MODES', 'SAFETY_CAP_PA', 'VALID_PERIOD_RANGE_S', 'BaselinePI', 'ControllerParameters',
           'LinearisedPI', 'OperatorLoopController', 'PaperLoopController', 'check_reference',
           'make_controller', 'state_values']


def state_values(controller) -> dict:
    """Return what a controller of any mode says about itself now, for /diagnostics (SI units).

    Every mode: mode, saturated. The operator loop adds its integral
    (integral_pa) and the rest pairs its feed-forward was calibrated on
    (rest_pairs), and with its model bank the fit in force (model_bank_slope alpha,
    model_bank_dead_zone_pa, model_bank_lag_s, model_bank_delay_s; nan until it takes
    over) and the samples of its record; the paper loop the K in force (k_m2_per_pa, scheduled on
    the reference unless fixed).
    """
    values = {'mode': controller.params.mode, 'saturated': bool(controller.saturated)}
    if isinstance(controller, PaperLoopController):
        values['k_m2_per_pa'] = controller.k_m2_per_pa
    elif isinstance(controller, OperatorLoopController):
        values.update(integral_pa=controller.tracker.integral,
                      rest_pairs=len(controller.rest_pairs))
        if controller.bank is not None:
            # The model bank's fit in force (F's line and M's model), nan before it took over.
            fit = controller.bank_fit
            values['model_bank_samples'] = controller.bank.samples
            for name in ('slope', 'dead_zone_pa', 'lag_s', 'delay_s'):
                values[f'model_bank_{name}'] = math.nan if fit is None else getattr(fit, name)
    return values


def make_controller(params: ControllerParameters):
    """Return the controller of params.mode (parameters.MODES but 'grasp').

    Mode 'grasp' needs the grasp's own values as well: grasp.make_grasp_loop
    builds it (ValueError here).
    """
    if params.mode == 'operator':
        return OperatorLoopController(params)
    if params.mode == 'linearised_pi':
        return LinearisedPI(params)
    if params.mode == 'paper_loop':
        return PaperLoopController(params)
    if params.mode == 'pi':
        return BaselinePI(params)
    raise ValueError(f'mode {params.mode!r} is not built by make_controller (grasp: '
                     'operator_controller.grasp.make_grasp_loop)')
