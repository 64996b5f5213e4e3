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

import math
import subprocess
import sys

import cv2
import numpy as np
import pytest
import yaml

from actuator_model import TABLE1
from angle_estimator.calibrate import calibrate, main
from angle_estimator.estimator import AngleEstimator, EstimationError, EstimatorParameters
from angle_estimator.param_file import load_parameters, parameters_from_yaml, parameters_to_yaml
from plant_sim.camera import CameraParameters, CameraRenderer

LOOKS = dict(noise_std=5.0, blur_sigma_px=1.0, illumination_gradient=0.5)


@pytest.mark.parametrize('beta', [-math.pi / 2, 0.3, 2.5])
def test_calibration_on_a_zero_pressure_render_finds_axis_and_length(beta):
    camera = CameraParameters(base_px=(320.0, 240.0), base_axis_rad=beta,
                              scale_px_per_m=200.0 / TABLE1.length_m, **LOOKS)
    renderer = CameraRenderer(camera, TABLE1.length_m)
    params = calibrate(renderer.render(0.0).image)
    assert math.cos(params.base_axis_rad - beta) == pytest.approx(1.0, abs=1e-5)
    assert params.straight_length_px == pytest.approx(renderer.length_px, abs=0.3)
    np.testing.assert_allclose(params.root_px, camera.base_px, atol=0.2)
    assert (params.calibration_width_px, params.calibration_height_px) == (640, 480)
    assert 100 < params.root_area_px < 250 and 100 < params.tip_area_px < 250
    # The calibrated estimator measures bent frames of the same camera.
    estimator = AngleEstimator(params)
    assert estimator.estimate(renderer.render(2.0).image).angle_rad == pytest.approx(2.0,
                                                                                    abs=0.02)


def test_calibration_without_markers_fails_with_the_reason():
    with pytest.raises(EstimationError, match='marker'):
        calibrate(np.full((100, 100, 3), 90, np.uint8))


def test_calibration_refuses_a_scene_with_two_blue_blobs():
    # The old calibration must not decide, and a guess would calibrate the gate wrongly.
    image = CameraRenderer(CameraParameters(), TABLE1.length_m).render(0.0).image.copy()
    cv2.circle(image, (100, 100), 6, (30, 60, 220), -1)
    with pytest.raises(EstimationError, match='2 blue blobs and no calibration'):
        calibrate(image)


def test_a_calibration_for_another_camera_pose_is_what_the_gate_needs():
    camera = CameraParameters(base_px=(200.0, 300.0), base_axis_rad=-1.2, width_px=480,
                              height_px=400, **LOOKS)
    renderer = CameraRenderer(camera, TABLE1.length_m)
    params = calibrate(renderer.render(0.0).image)
    estimator = AngleEstimator(params)
    for angle in (-4.0, 2.5, 5.0):
        assert estimator.estimate(renderer.render(angle).image).angle_rad == pytest.approx(
            angle, abs=0.02)
    assert estimator.gate_status.startswith('calibrated')
    # The defaults (plant_sim's default camera) reject this pose with the reason.
    with pytest.raises(EstimationError, match='calibrated root'):
        AngleEstimator(params.replace(root_x_px=320.0, root_y_px=370.0)).estimate(
            renderer.render(1.0).image)


def test_parameter_yaml_round_trip_and_unknown_keys():
    params = EstimatorParameters(base_axis_rad=0.25, straight_length_px=200.0, method='paper')
    text = parameters_to_yaml(params, comment='hello\nworld')
    assert text.startswith('# hello\n# world\n')
    assert yaml.safe_load(text)['/**']['ros__parameters']['straight_length_px'] == 200.0
    assert parameters_from_yaml(text) == params
    with pytest.raises(ValueError, match='unknown estimator parameters: bogus'):
        parameters_from_yaml('estimator:\n  ros__parameters:\n    bogus: 1\n')
    with pytest.raises(ValueError, match='no .estimator: ros__parameters:. section'):
        parameters_from_yaml('other: {}\n')
    # Integers written for float parameters are accepted, as ROS does from YAML.
    assert parameters_from_yaml('/**:\n  ros__parameters:\n    straight_length_px: 7\n') \
        .straight_length_px == 7.0


def test_shipped_config_holds_the_defaults():
    import pathlib
    config = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'estimator.yaml'
    text = config.read_text()
    data = yaml.safe_load(text)['/**']['ros__parameters']
    data.pop('warn_period_s')
    assert parameters_from_yaml(yaml.safe_dump({'estimator': {'ros__parameters': data}})) \
        == EstimatorParameters()


def test_cli_reads_a_png_and_writes_a_params_file(tmp_path, capsys):
    camera = CameraParameters(base_axis_rad=-1.2, encoding='bgr8', **LOOKS)
    renderer = CameraRenderer(camera, TABLE1.length_m)
    png = tmp_path / 'zero.png'
    assert cv2.imwrite(str(png), renderer.render(0.0).image)  # bgr8 is what imwrite expects
    out = tmp_path / 'estimator.yaml'
    assert main([str(png), '-o', str(out)]) == 0
    params = load_parameters(out)
    assert params.base_axis_rad == pytest.approx(-1.2, abs=1e-3)
    assert params.straight_length_px == pytest.approx(renderer.length_px, abs=0.3)
    np.testing.assert_allclose(params.root_px, camera.base_px, atol=0.2)
    out = capsys.readouterr().out
    assert 'straight_length_px' in out and 'root = (3' in out and '640x480 px' in out


def test_cli_reports_unreadable_and_markerless_images(tmp_path, capsys):
    assert main([str(tmp_path / 'missing.png')]) == 1
    assert 'cannot read an image' in capsys.readouterr().err
    grey = tmp_path / 'grey.png'
    cv2.imwrite(str(grey), np.full((50, 50, 3), 128, np.uint8))
    assert main([str(grey)]) == 1
    assert 'calibration failed' in capsys.readouterr().err


@pytest.mark.process
def test_cli_runs_as_a_program_with_help():
    result = subprocess.run([sys.executable, '-m', 'angle_estimator.calibrate', '--help'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and 'zero pressure' in result.stdout
