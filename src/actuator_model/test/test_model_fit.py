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

"""Identification of E and p_dead (fit_model), its CLI, and the figure script."""

import subprocess

import numpy as np
import pytest
import yaml

from numpy.testing import assert_allclose

from actuator_model import (TABLE1, ActuatorParameters, angle_from_pressure,
                            angle_from_pressure_saturated, fit_csv, fit_parameters,
                            max_command_pressure_pa, read_csv)
from actuator_model import fit_model

TRUE = TABLE1.replace(youngs_modulus_pa=0.8e6, dead_zone_pa=2500.0)


def synthetic(params=TRUE, n=150, noise_rad=0.02, seed=7, top_fraction=0.95):
    rng = np.random.default_rng(seed)
    p = np.linspace(0.0, top_fraction * max_command_pressure_pa(params), n)
    return p, angle_from_pressure(p, params) + rng.normal(0.0, noise_rad, n)


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_fit_recovers_e_and_dead_zone_within_2_percent(seed):
    p, theta = synthetic(seed=seed)
    result = fit_parameters(p, theta)
    assert result.youngs_modulus_pa == pytest.approx(0.8e6, rel=0.02)
    assert result.dead_zone_pa == pytest.approx(2500.0, rel=0.02)
    # The reported 1-sigma uncertainties are consistent with the actual error.
    assert abs(result.youngs_modulus_pa - 0.8e6) < 4 * result.youngs_modulus_std_pa
    assert abs(result.dead_zone_pa - 2500.0) < 4 * result.dead_zone_std_pa
    assert result.residual_rms_rad == pytest.approx(0.02, rel=0.2)
    assert result.params == TABLE1.replace(youngs_modulus_pa=result.youngs_modulus_pa,
                                           dead_zone_pa=result.dead_zone_pa)
    assert result.n_points == 150 and result.n_beyond_range == 0


NO_DEAD_ZONE = TRUE.replace(dead_zone_pa=0.0)


def test_fit_without_dead_zone_succeeds_on_50_noisy_sets():
    # With a true p_dead of 0 about half of the fits end on the bound
    # p_dead = 0, where a relative finite-difference step gave a zero Jacobian
    # column and the fit was refused as "singular" (25 of these 50 failed).
    dead_zones = []
    for seed in range(50):
        result = fit_parameters(*synthetic(params=NO_DEAD_ZONE, seed=seed))
        # The tolerances of the p_dead > 0 test above: E within 2 % and 4 sigma;
        # p_dead within that test's absolute 2 % of 2.5 kPa (50 Pa) and 4 sigma.
        assert result.youngs_modulus_pa == pytest.approx(0.8e6, rel=0.02)
        assert abs(result.youngs_modulus_pa - 0.8e6) < 4 * result.youngs_modulus_std_pa
        assert 0.0 <= result.dead_zone_pa < 50.0
        assert result.dead_zone_pa < 4 * result.dead_zone_std_pa
        assert result.residual_rms_rad == pytest.approx(0.02, rel=0.2)
        dead_zones.append(result.dead_zone_pa)
    # The case of the bug is exercised: many fits end (numerically) on the bound.
    assert np.count_nonzero(np.array(dead_zones) < 1e-6) >= 10


def test_fit_without_dead_zone_noise_free_is_exact():
    p, _ = synthetic(params=NO_DEAD_ZONE)
    result = fit_parameters(p, angle_from_pressure(p, NO_DEAD_ZONE))
    assert result.youngs_modulus_pa == pytest.approx(0.8e6, rel=1e-6)
    assert result.dead_zone_pa < 1e-3
    assert result.residual_rms_rad < 1e-6


@pytest.mark.parametrize('params', [TRUE, NO_DEAD_ZONE])
def test_fit_jacobian_matches_central_differences(params):
    p = np.linspace(0.0, 0.9 * max_command_pressure_pa(params), 40)
    d_e, d_dead = fit_model._model_jacobian(p, params)
    h_e, h_dead = 1.0, 1e-3  # Pa, absolute
    e, dead = params.youngs_modulus_pa, params.dead_zone_pa
    num_e = (angle_from_pressure(p, params.replace(youngs_modulus_pa=e + h_e))
             - angle_from_pressure(p, params.replace(youngs_modulus_pa=e - h_e))) / (2 * h_e)
    # Forward difference in p_dead (p_dead = 0 cannot step below 0); skip the kink at p = p_dead.
    num_dead = (angle_from_pressure_saturated(p, params.replace(dead_zone_pa=dead + h_dead)).value
                - angle_from_pressure(p, params)) / h_dead
    away = np.abs(p - dead) > 10 * h_dead
    assert_allclose(d_e, num_e, rtol=1e-5, atol=1e-15)
    assert_allclose(d_dead[away], num_dead[away], rtol=1e-4, atol=1e-12)
    assert np.all(d_dead[p > dead] < 0.0) and np.all(d_dead[p <= dead] == 0.0)


def test_fit_uncertainty_scales_with_noise():
    small = fit_parameters(*synthetic(noise_rad=0.005))
    large = fit_parameters(*synthetic(noise_rad=0.05))
    assert large.youngs_modulus_std_pa / small.youngs_modulus_std_pa == pytest.approx(10, rel=0.3)


def test_fit_noise_free_is_exact():
    p, _ = synthetic()
    result = fit_parameters(p, angle_from_pressure(p, TRUE))
    assert result.youngs_modulus_pa == pytest.approx(0.8e6, rel=1e-6)
    assert result.dead_zone_pa == pytest.approx(2500.0, rel=1e-5)
    assert result.residual_rms_rad < 1e-6


def test_fit_with_fixed_dead_zone():
    p, theta = synthetic()
    result = fit_parameters(p, theta, base=TABLE1.replace(dead_zone_pa=2500.0),
                            fit_dead_zone=False)
    assert result.dead_zone_pa == 2500.0 and result.dead_zone_std_pa == 0.0
    assert result.youngs_modulus_pa == pytest.approx(0.8e6, rel=0.01)
    assert 'held fixed' in result.summary()


def test_fit_counts_points_beyond_the_model_range():
    p, theta = synthetic(noise_rad=0.0)
    p = np.append(p, 40e3)
    theta = np.append(theta, 5.5)
    assert fit_parameters(p, theta).n_beyond_range >= 1


@pytest.mark.parametrize('pressure, angle, match', [
    ([0.0, 1e3, 2e3], [0.0, 0.1], 'same length'),
    ([0.0, 1e3, np.nan, 3e3], [0.0, 0.1, 0.2, 0.3], r'pressure_pa\[2\] is not finite'),
    ([0.0, 1e3, 2e3, 3e3], [0.0, np.inf, 0.2, 0.3], r'angle_rad\[1\] is not finite'),
    ([0.0, -1e3, 2e3, 3e3], [0.0, 0.1, 0.2, 0.3], 'is negative'),
    ([0.0, 1e3, 2e3], [0.0, 0.1, 0.2], 'at least 4 points'),
    ([1e3] * 5, [0.1] * 5, 'all pressures are equal'),
    ([0.0, 100.0, 200.0, 300.0, 400.0], [0.0] * 5, 'do not determine'),
])
def test_fit_rejects_bad_data(pressure, angle, match):
    with pytest.raises(ValueError, match=match):
        fit_parameters(pressure, angle, base=TABLE1.replace(dead_zone_pa=0.0))


def write_csv(path, p, theta, header='pressure_pa,angle_rad'):
    lines = ['# synthetic data', header] + [f'{float(a)!r},{float(b)!r}' for a, b in zip(p, theta)]
    path.write_text('\n'.join(lines) + '\n')
    return path


def test_read_csv_and_fit_csv(tmp_path):
    p, theta = synthetic()
    path = write_csv(tmp_path / 'd.csv', p, theta)
    p_read, theta_read = read_csv(path)
    np.testing.assert_array_equal(p_read, p)
    np.testing.assert_array_equal(theta_read, theta)
    assert fit_csv(path).youngs_modulus_pa == pytest.approx(
        fit_parameters(p, theta).youngs_modulus_pa, rel=1e-12)


def test_read_csv_names_missing_columns(tmp_path):
    path = write_csv(tmp_path / 'd.csv', [1.0, 2.0], [0.1, 0.2], header='p,theta')
    with pytest.raises(ValueError,
                       match='missing column.*pressure_pa.*angle_rad.*found: p, theta'):
        read_csv(path)
    path.write_text('pressure_pa,angle_rad\n1.0,abc\n')
    with pytest.raises(ValueError, match='row 1 is not numeric'):
        read_csv(path)


def test_fit_model_cli_writes_loadable_yaml(tmp_path, capsys):
    p, theta = synthetic()
    csv_path = write_csv(tmp_path / 'd.csv', p, theta)
    out = tmp_path / 'fitted.yaml'
    assert fit_model.main([str(csv_path), '--out', str(out)]) == 0
    printed = capsys.readouterr().out
    assert 'youngs_modulus_pa' in printed and 'residual RMS' in printed
    params = ActuatorParameters.from_yaml(out)
    assert params.youngs_modulus_pa == pytest.approx(0.8e6, rel=0.02)
    assert params.dead_zone_pa == pytest.approx(2500.0, rel=0.02)
    fit_section = yaml.safe_load(out.read_text())['fit']
    assert fit_section['n_points'] == 150 and fit_section['youngs_modulus_std_pa'] > 0


def test_fit_model_cli_errors_are_clear(tmp_path, capsys):
    bad = write_csv(tmp_path / 'bad.csv', [1.0], [0.1], header='pressure_kpa,angle_rad')
    assert fit_model.main([str(bad)]) == 1
    assert 'missing column(s) pressure_pa' in capsys.readouterr().err
    assert fit_model.main([str(tmp_path / 'none.csv')]) == 1
    assert 'No such file' in capsys.readouterr().err


def _executable(name):
    from actuator_ros_utils.executables import resolve_executable
    return [resolve_executable('actuator_model', name)]


@pytest.mark.process
@pytest.mark.parametrize('name', ['fit_model'])
def test_executables_answer_help(name):
    result = subprocess.run(_executable(name) + ['--help'], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    assert 'usage:' in result.stdout
    if name == 'fit_model':
        assert 'pressure_pa' in result.stdout and 'angle_rad' in result.stdout


@pytest.mark.process
def test_fit_model_executable_on_temp_csv(tmp_path):
    csv_path = write_csv(tmp_path / 'd.csv', *synthetic())
    out = tmp_path / 'fit.yaml'
    result = subprocess.run(_executable('fit_model') + [str(csv_path), '-o', str(out)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert ActuatorParameters.from_yaml(out).youngs_modulus_pa == pytest.approx(0.8e6, rel=0.02)
