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

"""actuator_model: eq. (10) on 10^6 pressures (vectorised vs a loop), exact balance, fit."""

import numpy as np
from benchlib import median_time_s

from actuator_model import (TABLE1, angle_from_pressure, angle_from_pressure_exact,
                            angle_from_pressure_saturated, critical_pressure_pa, fit_parameters,
                            pressure_from_angle)

#: theta(p) on 10^6 pressures must take under this [ms] (10 M pressures/s): fast enough
#: that a controller or a plant simulation never needs its own copy of eq. (10).
TARGET_VECTOR_MS = 100.0


def run(report):
    p_crit = critical_pressure_pa(TABLE1)
    pressures = np.linspace(0.0, p_crit, 1_000_000)
    vector_s = median_time_s(lambda: angle_from_pressure(pressures, TABLE1), repeat=7)
    few = pressures[:2000]
    loop_s = median_time_s(lambda: [angle_from_pressure(float(p), TABLE1) for p in few],
                           repeat=5) * (pressures.size / few.size)
    report.add('actuator_model', 'theta(p), 10^6 pressures, vectorised', vector_s * 1e3, 'ms',
               baseline='scalar calls in a Python loop (extrapolated from 2000)',
               baseline_value=loop_s * 1e3,
               target=f'< {TARGET_VECTOR_MS:g} ms', met=vector_s * 1e3 < TARGET_VECTOR_MS,
               note='theta(p) vectorised: ratio < 1 means the vectorised call is faster; '
                    f'{pressures.size / vector_s / 1e6:.1f} M pressures/s.')

    saturated_s = median_time_s(lambda: angle_from_pressure_saturated(pressures * 1.2, TABLE1),
                                repeat=7)
    report.add('actuator_model', 'theta(p) saturating, 10^6 pressures (20 % clipped)',
               saturated_s * 1e3, 'ms', baseline='strict theta(p), same pressures in range',
               baseline_value=vector_s * 1e3)

    angles = np.linspace(0.0, 5.7, 1_000_000)
    inverse_s = median_time_s(lambda: pressure_from_angle(angles, TABLE1), repeat=7)
    report.add('actuator_model', 'p(theta), 10^6 angles, vectorised', inverse_s * 1e3, 'ms',
               baseline='theta(p), 10^6 pressures', baseline_value=vector_s * 1e3)

    exact_p = np.linspace(0.0, p_crit, 101)[1:]
    exact_s = median_time_s(lambda: angle_from_pressure_exact(exact_p, TABLE1), repeat=3)
    report.add('actuator_model', 'exact moment balance (quadrature + brentq), per pressure',
               exact_s / exact_p.size * 1e6, 'us',
               baseline='closed form eq. (10), per pressure (10^6 vectorised)',
               baseline_value=vector_s / pressures.size * 1e6,
               note='100 pressures over 0..p_crit; the exact balance is for analysis, '
                    'not for control loops.')

    rng = np.random.default_rng(0)
    true = TABLE1.replace(youngs_modulus_pa=0.8e6, dead_zone_pa=2500.0)
    fit_p = np.linspace(0.0, 0.95 * (2500.0 + critical_pressure_pa(true)), 200)
    fit_theta = angle_from_pressure(fit_p, true) + rng.normal(0.0, 0.02, fit_p.size)
    fit_s = median_time_s(lambda: fit_parameters(fit_p, fit_theta), repeat=5)
    result = fit_parameters(fit_p, fit_theta)
    report.add('actuator_model', 'fit E and p_dead, 200 noisy points', fit_s * 1e3, 'ms',
               target='E, p_dead within 2 %',
               met=(abs(result.youngs_modulus_pa / 0.8e6 - 1) < 0.02
                    and abs(result.dead_zone_pa / 2500.0 - 1) < 0.02),
               note=f'E = {result.youngs_modulus_pa:.5g} +/- {result.youngs_modulus_std_pa:.2g} '
                    f'Pa, p_dead = {result.dead_zone_pa:.5g} +/- {result.dead_zone_std_pa:.2g} '
                    f'Pa (true 0.8e6, 2500); residual RMS {result.residual_rms_rad:.3g} rad.')
