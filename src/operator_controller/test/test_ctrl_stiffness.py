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

"""The estimate of (g, b): Kalman update, contraction of the prediction, identification, bounds."""

import copy
import math

import numpy as np
import pytest

from operator_controller import StiffnessEstimator


def test_prior_and_reset():
    est = StiffnessEstimator(initial_stiffness_ratio=0.8, prior_std=0.2, offset_prior_std_pa=1e3)
    assert est.g == pytest.approx(1.25) and est.stiffness_ratio == pytest.approx(0.8)
    assert (est.p_gg, est.p_gb, est.p_bb) == pytest.approx((0.04, 0.0, 1e6))
    est.update(1000.0, 2000.0, 2000.0, 0.0, 0.1)
    est.reset()
    assert est.g == pytest.approx(1.25) and est.offset_pa == 0.0
    assert est.variance == pytest.approx(0.04)


def test_prediction_error_contracts_by_one_minus_hk_every_sample():
    """At one operating point, e = g z^ + b - z shrinks by (1 - H K), H K in (0, 1)."""
    est = StiffnessEstimator(timing_uncertainty_s=0.0)
    z_hat, slope, z = 5000.0, 4000.0, 0.7 * 5000.0 + 300.0
    for _ in range(10):
        error = est.predicted_pa(z_hat) - z
        probe = copy.deepcopy(est)
        probe.predict(0.1)
        k_g, k_b = probe.gain(z_hat, (0.005 * slope) ** 2)
        hk = z_hat * k_g + k_b
        est.update(z, z_hat, slope, 0.0, 0.1)
        assert 0.0 < hk < 1.0
        assert est.predicted_pa(z_hat) - z == pytest.approx((1.0 - hk) * error, rel=1e-6,
                                                            abs=1e-9)
    assert est.predicted_pa(z_hat) == pytest.approx(z, rel=1e-4)


def test_two_levels_identify_gain_and_offset():
    est = StiffnessEstimator()
    for k in range(400):
        z_hat = 3000.0 if k % 2 else 9000.0
        est.update(0.8 * z_hat + 500.0, z_hat, 3000.0, 0.0, 0.1)
    assert est.g == pytest.approx(0.8, rel=1e-3)
    assert est.offset_pa == pytest.approx(500.0, abs=5.0)
    assert est.command_effective_pa(0.8 * 6000.0 + 500.0) == pytest.approx(6000.0, rel=1e-3)


def test_samples_taken_while_the_angle_moves_fast_count_less():
    quiet, moving = StiffnessEstimator(), StiffnessEstimator()
    quiet.update(8000.0, 10000.0, 2500.0, 0.0, 0.1)
    moving.update(8000.0, 10000.0, 2500.0, 50000.0, 0.1)  # 50 kPa/s predicted rate
    assert abs(moving.predicted_pa(1e4) - 8000.0) > 2.0 * abs(quiet.predicted_pa(1e4) - 8000.0)
    # R = (sigma_y slope)^2 + (delta g rate)^2 with delta = 0.01 s.
    assert moving.measurement_variance(2500.0, 5e4) == pytest.approx(
        12.5**2 + (0.01 * moving.g * 5e4) ** 2)


def test_small_values_and_the_ranges():
    est = StiffnessEstimator(stiffness_range=(0.6, 1.5), max_offset_pa=3000.0)
    est.update(5000.0, 100.0, 5000.0, 0.0, 0.1)  # z^ below MIN_PREDICTED_PA: no information
    est.update(100.0, 5000.0, 5000.0, 0.0, 0.1)  # z below it (in the true dead zone)
    assert est.g == pytest.approx(1.25) and est.offset_pa == 0.0
    for _ in range(20):
        est.update(1e6, 1000.0, 5000.0, 0.0, 0.1)  # absurd: far softer
    assert est.g == pytest.approx(1.0 / 0.6) and est.offset_pa == pytest.approx(3000.0)
    est.set_estimate(0.1, -1e5)
    assert est.g == pytest.approx(1.0 / 1.5) and est.offset_pa == -3000.0
    assert est.variance == pytest.approx(0.04)


def test_steady_gain_is_the_limit_of_the_filter():
    est = StiffnessEstimator()
    for _ in range(3000):
        probe = copy.deepcopy(est)
        probe.predict(0.1)
        k = probe.gain(3000.0, est.measurement_variance(4600.0, 0.0))
        est.update(3000.0, 3000.0, 4600.0, 0.0, 0.1)
    fresh = StiffnessEstimator()
    assert np.allclose(fresh.steady_gain(3000.0, 4600.0, 0.1), k, rtol=1e-6)
    assert fresh.g == pytest.approx(1.25)  # steady_gain works on a copy


@pytest.mark.parametrize('kwargs, match', [
    ({'prior_std': -1.0}, 'prior_std'), ({'drift_per_s': math.nan}, 'drift_per_s'),
    ({'stiffness_range': (1.5, 0.6)}, 'stiffness_range'),
    ({'initial_stiffness_ratio': 2.0}, 'outside stiffness_range'),
    ({'offset_prior_std_pa': -1.0}, 'offset_prior_std_pa'),
    ({'angle_noise_std_rad': 0.0, 'timing_uncertainty_s': 0.0}, 'cannot both be 0')])
def test_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        StiffnessEstimator(**kwargs)
