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

"""Stress-strain laws of the rubber (paper §2.2.1)."""

import numpy as np


def neo_hookean_stress_pa(strain, youngs_modulus_pa):
    """Uniaxial neo-Hookean stress, eq. (1): sigma = E/3 * (1 + eps - 1/(1 + eps)^2).

    strain is dimensionless (scalar or array) and must be > -1 (stretch > 0).
    """
    eps = np.asarray(strain, dtype=float)
    if np.any(eps <= -1.0) or np.any(~np.isfinite(eps)):
        bad = eps[(eps <= -1.0) | ~np.isfinite(eps)].ravel()[0]
        raise ValueError(f'neo-Hookean strain must be finite and > -1, got {bad!r}')
    stretch = 1.0 + eps
    stress = youngs_modulus_pa / 3.0 * (stretch - 1.0 / stretch**2)
    return float(stress) if np.ndim(strain) == 0 else stress


def hooke_stress_pa(strain, youngs_modulus_pa):
    """Linear elastic stress sigma = E * eps (the comparison of Figure 2)."""
    stress = youngs_modulus_pa * np.asarray(strain, dtype=float)
    return float(stress) if np.ndim(strain) == 0 else stress
