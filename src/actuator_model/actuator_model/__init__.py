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

"""Neo-Hookean bellows model of the miniature pneumatic bending rubber actuator.

Sudani, Deng, Wakimoto, "Modelling and Operator-Based Nonlinear Control for a
Miniature Pneumatic Bending Rubber Actuator Considering Bellows", Actuators
2018, 7(2), 26. Pure Python, numpy and scipy; SI units throughout (Pa, rad, m).
"""

from .bellows import (BellowsCoefficients, OutOfRangeError, Saturated, angle_from_pressure,
                      angle_from_pressure_saturated, angle_slope_rad_per_pa, coefficients,
                      critical_angle_rad, critical_pressure_pa, effective_pressure_pa,
                      max_command_pressure_pa, pressure_from_angle,
                      pressure_from_angle_saturated)
from .exact_balance import (NORMALISATIONS, SmallStrainCoefficients, angle_from_pressure_exact,
                            balance_residual_n_m, elastic_moment_n_m,
                            neo_hookean_moment_integral, pressure_from_angle_exact,
                            pressure_moment_per_pa_m3, quadratic_angle_rad,
                            small_strain_coefficients)
from .fit_model import FitResult, fit_csv, fit_parameters, read_csv
from .parameters import TABLE1, TABLE1_YAML, ActuatorParameters, default_config_path, validate
from .rubber import hooke_stress_pa, neo_hookean_stress_pa

__all__ = [
    'ActuatorParameters', 'BellowsCoefficients', 'FitResult', 'NORMALISATIONS',
    'OutOfRangeError', 'Saturated', 'SmallStrainCoefficients', 'TABLE1', 'TABLE1_YAML',
    'angle_from_pressure', 'angle_from_pressure_exact', 'angle_from_pressure_saturated',
    'angle_slope_rad_per_pa', 'balance_residual_n_m', 'coefficients', 'critical_angle_rad',
    'critical_pressure_pa', 'default_config_path', 'effective_pressure_pa',
    'elastic_moment_n_m', 'fit_csv', 'fit_parameters', 'hooke_stress_pa',
    'max_command_pressure_pa', 'neo_hookean_moment_integral', 'neo_hookean_stress_pa',
    'pressure_from_angle', 'pressure_from_angle_exact', 'pressure_from_angle_saturated',
    'pressure_moment_per_pa_m3', 'quadratic_angle_rad', 'read_csv',
    'small_strain_coefficients', 'validate',
]
