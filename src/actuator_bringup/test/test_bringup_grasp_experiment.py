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

"""The grasp scenario over DDS: metrics from bag arrays, outputs, and one real run."""

import json
import math

import numpy as np
import pytest

from actuator_bringup import grasp_experiment as ge
from actuator_ros_utils import topics


def _synthetic():
    """10 Hz samples of a grasp: touch at 1.0 s, contact seen at 1.2 s, steps at 3 and 5 s."""
    t = np.arange(0.0, 9.0, 0.1)
    force = np.where(t < 1.0, 0.0, np.where(t < 3.0, 0.2e-3, np.where(t < 5.0, 0.4e-3,
                                                                       np.where(t < 7.0, 0.3e-3,
                                                                                0.0))))
    force[(t >= 3.0) & (t < 3.25)] = 0.43e-3       # 0.03 mN past 0.4: 15 % of the 0.2 step
    data = {topics.GRIP_FORCE_TRUE: (t, force), topics.GRIP_FORCE: (t, force * 1.02),
            topics.CONTACT: (t, ((t >= 1.2) & (t < 7.1)).astype(float)),
            topics.GRIP_FORCE_REF: (np.array([0.5, 3.0, 5.0]), np.array([0.2e-3, 0.4e-3,
                                                                           0.3e-3])),
            topics.GRASP: (np.array([0.5, 7.0]), np.array([1.0, 0.0])),
            topics.PRESSURE_CMD: (t, np.full_like(t, 1e4))}
    for name in (topics.ANGLE, topics.ANGLE_TRUE, topics.PRESSURE_TRUE):
        data[name] = (t, np.ones_like(t))
    return data


def test_metrics_of_a_synthetic_grasp(tmp_path):
    data = _synthetic()
    m = ge.metrics(data)
    assert m['contact_delay_s'] == pytest.approx(0.2)
    steps = m['steps']
    assert [s['set_point_n'] for s in steps] == [0.2e-3, 0.4e-3, 0.3e-3]
    assert steps[1]['overshoot_fraction'] == pytest.approx(0.15)
    assert steps[1]['settling_time_s'] == pytest.approx(0.3, abs=1e-9)
    assert steps[0]['overshoot_fraction'] == 0.0
    assert all(s['estimate_error_fraction'] == pytest.approx(0.02) for s in steps)
    assert m['released'] and m['peak_true_force_n'] == pytest.approx(0.43e-3)
    ge.write_outputs(tmp_path, data, m)
    assert json.loads((tmp_path / 'metrics.json').read_text())['contact_delay_s'] == \
        pytest.approx(0.2)
    table = np.loadtxt(tmp_path / 'grasp.csv', delimiter=',', skiprows=1)
    assert table.shape == (90, 9)
    assert (tmp_path / 'grasp.png').stat().st_size > 10_000
    assert '| rigid |' in ge.format_table({'rigid': m})


def test_object_cases_make_valid_plant_arguments():
    from plant_sim.parameters import build_parameters
    for case in ge.CASES:
        args = case.plant_args()
        values = {}
        for flag, item in zip(args[::2], args[1::2]):
            assert flag == '-p'
            name, value = item.split(':=')
            values[name] = value == 'true' if value in ('true', 'false') else float(value)
        plant, _ = build_parameters(values)
        assert plant.grip_object is not None
        assert math.isinf(plant.grip_object.stiffness_n_per_m) == math.isinf(
            case.stiffness_n_per_m)


@pytest.mark.process
def test_one_grasp_case_over_dds(tmp_path):
    assert ge.main(['--out', str(tmp_path), '--case', 'rigid_2rad']) == 0
    case_dir = tmp_path / 'grasp' / 'rigid_2rad'
    m = json.loads((case_dir / 'metrics.json').read_text())
    assert 0.0 <= m['contact_delay_s'] <= 0.4     # 0.3 s + one 10 Hz sample of the truth
    for step in m['steps']:
        assert step['settling_time_s'] <= 1.0 and step['overshoot_fraction'] <= 0.10
        assert step['estimate_error_fraction'] <= 0.10
    assert m['released'] and m['peak_true_force_n'] <= ge.FORCE_LIMIT_N
    assert (case_dir / 'bag' / 'metadata.yaml').is_file() and (case_dir / 'grasp.png').is_file()
