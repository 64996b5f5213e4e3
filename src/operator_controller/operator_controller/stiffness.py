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

"""Online estimate of how the actuator differs from the design model (no rclpy).

In the effective-pressure domain of the design model (models.py) the true
plant answers the commands with

    z = g z^ + b,     z = Z(y) measured,  z^ = Z(y^) predicted [Pa]

where z^ is what the nominal plant would show for the commands actually
sent (predictor.py). For a true plant of the design's family with another
Young's modulus, g = E_nominal / E_true (the compliance ratio) and b = 0
exactly; a dead zone that differs from the nominal one by dp gives b = -dp
to first order (docs/controller.md, section 6). (g, b) is estimated by a
two-state Kalman filter with random walks:

    predict:  P <- P + diag(q_g, q_b) dt
    update:   H = [z^, 1],  R = (sigma_y dZ/dy(y))^2 + (delta * g * dz^/dt)^2
              K = P H' / (H P H' + R)
              (g, b) <- (g, b) + K (z - g z^ - b),   P <- (I - K H) P

R holds the camera noise (sigma_y [rad] mapped to Pa) and a timing term:
if the real plant runs delta [s] early or late against the predictor
(latency jitter, a lag that is not quite the modelled one), z differs from
g z^ + b by about g delta dz^/dt, so samples taken while the angle moves fast
count less. The controller then commands u = p_dead + (Z(r) - b) / g. At one
operating point the filter moves the prediction g z^ + b towards z by the
fraction H K in (0, 1) per sample: it cannot overshoot (section 7).
"""

import math

from actuator_ros_utils.param_spec import is_finite_real


class StiffnessEstimator:
    """Two-state Kalman filter for the compliance ratio g and the offset b [Pa] (module doc)."""

    #: Below this effective pressure [Pa] (about 0.06 rad) a sample says little
    #: about (g, b): the dead zone's edge and the camera noise dominate.
    MIN_PREDICTED_PA = 300.0
    #: E_true / E_nominal the estimate may take (g in [1 / high, 1 / low]): the design range
    #: E +-20 % with margin.
    STIFFNESS_RANGE = (0.6, 1.5)

    def __init__(self, initial_stiffness_ratio: float = 0.8, prior_std: float = 0.2,
                 angle_noise_std_rad: float = 0.005, timing_uncertainty_s: float = 0.01,
                 drift_per_s: float = 1e-4, offset_prior_std_pa: float = 1000.0,
                 offset_drift_pa2_per_s: float = 100.0, stiffness_range=STIFFNESS_RANGE,
                 max_offset_pa: float = 3000.0):
        low, high = (float(v) for v in stiffness_range)
        values = dict(initial_stiffness_ratio=initial_stiffness_ratio, prior_std=prior_std,
                      angle_noise_std_rad=angle_noise_std_rad,
                      timing_uncertainty_s=timing_uncertainty_s, drift_per_s=drift_per_s,
                      offset_prior_std_pa=offset_prior_std_pa,
                      offset_drift_pa2_per_s=offset_drift_pa2_per_s, max_offset_pa=max_offset_pa)
        for name, value in values.items():
            if not (is_finite_real(value) and value >= 0):
                raise ValueError(f'{name} must be a finite number >= 0, got {value!r}')
        if not 0.0 < low < high:
            raise ValueError(f'stiffness_range must be 0 < low < high, got {stiffness_range!r}')
        if not low <= initial_stiffness_ratio <= high:
            raise ValueError(f'initial_stiffness_ratio {initial_stiffness_ratio!r} is outside '
                             f'stiffness_range {stiffness_range!r}')
        if angle_noise_std_rad == 0.0 and timing_uncertainty_s == 0.0:
            raise ValueError('angle_noise_std_rad and timing_uncertainty_s cannot both be 0 '
                             '(the filter would trust every sample completely)')
        self.initial_g = 1.0 / float(initial_stiffness_ratio)
        self.prior = (float(prior_std) ** 2, float(offset_prior_std_pa) ** 2)
        self.angle_noise_std_rad = float(angle_noise_std_rad)
        self.timing_uncertainty_s = float(timing_uncertainty_s)
        self.drift = (float(drift_per_s), float(offset_drift_pa2_per_s))
        self.g_min, self.g_max = 1.0 / high, 1.0 / low
        self.max_offset_pa = float(max_offset_pa)
        self.reset()

    def reset(self) -> None:
        """Back to the prior: g = 1 / initial_stiffness_ratio, b = 0."""
        self.g = self.initial_g
        self.offset_pa = 0.0
        self._prior_covariance()

    def _prior_covariance(self):
        self.p_gg, self.p_bb = self.prior
        self.p_gb = 0.0

    @property
    def stiffness_ratio(self) -> float:
        """E_true / E_nominal as estimated now (1 / g)."""
        return 1.0 / self.g

    @property
    def variance(self) -> float:
        """Variance of g."""
        return self.p_gg

    def set_estimate(self, g: float, offset_pa: float = 0.0) -> None:
        """Set (g, b) (clipped to their ranges) with the prior's covariance (bumpless transfer)."""
        self.g = min(max(float(g), self.g_min), self.g_max)
        self.offset_pa = min(max(float(offset_pa), -self.max_offset_pa), self.max_offset_pa)
        self._prior_covariance()

    def predicted_pa(self, predicted_pa: float) -> float:
        """Return g z^ + b [Pa]: the true plant's effective pressure the estimate expects."""
        return self.g * float(predicted_pa) + self.offset_pa

    def command_effective_pa(self, target_pa: float) -> float:
        """u_eff = (Z(r) - b) / g [Pa]: what makes g u_eff + b = Z(r) at rest."""
        return (float(target_pa) - self.offset_pa) / self.g

    def measurement_variance(self, slope_pa_per_rad: float, predicted_rate_pa_s: float) -> float:
        """R [Pa^2] of one sample: camera noise in Pa plus the timing term (module doc)."""
        noise = self.angle_noise_std_rad * slope_pa_per_rad
        timing = self.timing_uncertainty_s * self.g * predicted_rate_pa_s
        return noise * noise + timing * timing

    def gain(self, predicted_pa: float, r_pa2: float):
        """Kalman gain (K_g, K_b) for a sample at z^ = predicted_pa with variance r_pa2."""
        z_hat = float(predicted_pa)
        ph_g = self.p_gg * z_hat + self.p_gb
        ph_b = self.p_gb * z_hat + self.p_bb
        s = z_hat * ph_g + ph_b + r_pa2
        return ph_g / s, ph_b / s

    def predict(self, dt_s: float) -> None:
        dt = max(float(dt_s), 0.0)
        self.p_gg += self.drift[0] * dt
        self.p_bb += self.drift[1] * dt

    def update(self, measured_pa: float, predicted_pa: float, slope_pa_per_rad: float,
               predicted_rate_pa_s: float, dt_s: float) -> float:
        """One camera sample; returns g.

        measured_pa = Z(y) and predicted_pa = Z(y^) [Pa]; slope_pa_per_rad
        = dZ/dy at y; predicted_rate_pa_s = dZ(y^)/dt [Pa/s]; dt_s the time
        since the previous sample [s]. Samples with z or z^ below
        MIN_PREDICTED_PA only advance the covariance.
        """
        self.predict(dt_s)
        z_hat, z = float(predicted_pa), float(measured_pa)
        if z_hat < self.MIN_PREDICTED_PA or z < self.MIN_PREDICTED_PA:
            return self.g
        k_g, k_b = self.gain(z_hat, self.measurement_variance(slope_pa_per_rad,
                                                                predicted_rate_pa_s))
        innovation = z - self.g * z_hat - self.offset_pa
        # P <- (I - K H) P with H = [z^, 1], written out for the symmetric 2 x 2 P.
        hp_g = z_hat * self.p_gg + self.p_gb
        hp_b = z_hat * self.p_gb + self.p_bb
        self.p_gg -= k_g * hp_g
        self.p_gb -= k_g * hp_b
        self.p_bb -= k_b * hp_b
        self.g = min(max(self.g + k_g * innovation, self.g_min), self.g_max)
        self.offset_pa = min(max(self.offset_pa + k_b * innovation, -self.max_offset_pa),
                             self.max_offset_pa)
        return self.g

    def steady_gain(self, predicted_pa: float, slope_pa_per_rad: float, dt_s: float,
                    iterations: int = 20000):
        """(K_g, K_b) of the filter at rest at one operating point (Riccati iteration).

        Used by stability.py for the linearised loop. A copy is iterated; the
        estimator itself is not changed.
        """
        copy = StiffnessEstimator.__new__(StiffnessEstimator)
        copy.__dict__.update(self.__dict__)
        r = self.measurement_variance(slope_pa_per_rad, 0.0)
        k = (math.inf, math.inf)
        for _ in range(int(iterations)):
            copy.predict(dt_s)
            previous, k = k, copy.gain(predicted_pa, r)
            if abs(k[0] - previous[0]) <= 1e-12 * abs(k[0]) \
                    and abs(k[1] - previous[1]) <= 1e-12 * abs(k[1]):
                break
            hp_g = predicted_pa * copy.p_gg + copy.p_gb
            hp_b = predicted_pa * copy.p_gb + copy.p_bb
            copy.p_gg -= k[0] * hp_g
            copy.p_gb -= k[0] * hp_b
            copy.p_bb -= k[1] * hp_b
        return k
