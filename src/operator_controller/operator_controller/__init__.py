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

"""Operator-based nonlinear controller (robust right coprime factorization) and baselines.

Pure modules (no rclpy): models (design models: eq. 10, Hooke stand-in),
operators (eqs. 17-20), operator_loop (OperatorLoopController, the default:
the paper's loop with A = 0, B = D^-1 and a 2-DOF C; LinearisedPI, a
baseline), sampled_loops (PaperLoopController: Fig. 6 sampled literally;
BaselinePI), controller (the factory), parameters (ControllerParameters,
LagModel), tracking (eq. 21 PI), stability (linearised sampled loops),
robust (eqs. 15-16), rest_levels (the node's running eq. 15 estimate),
scheduling (sample-period range watch).
"""

from .controller import make_controller
from .operator_loop import LinearisedPI, OperatorLoopController
from .models import BellowsModel, HookeModel, fit_hooke_model
from .operators import Operators, deadbeat_k_m2_per_pa, stable_angle_range_rad
from .parameters import (MODES, SAFETY_CAP_PA, VALID_PERIOD_RANGE_S, ControllerParameters,
                         LagModel, check_reference)
from .sampled_loops import BaselinePI, PaperLoopController
from .tracking import PITracker

__all__ = ['MODES', 'SAFETY_CAP_PA', 'VALID_PERIOD_RANGE_S', 'BaselinePI', 'BellowsModel',
           'ControllerParameters', 'HookeModel', 'LagModel', 'LinearisedPI',
           'OperatorLoopController', 'Operators', 'PITracker', 'PaperLoopController',
           'check_reference', 'deadbeat_k_m2_per_pa', 'fit_hooke_model', 'make_controller',
           'stable_angle_range_rad']
