"""The plant-set evaluation and the robustness map on a couple of plants (headless)."""

import json
import math

from operator_controller import ControllerParameters
from actuator_bringup import plant_set, robustness_map
from plant_sim import uncertainty


def test_run_plant_clips_a_stiff_plants_levels_to_its_reach():
    params = ControllerParameters()
    stiff = plant_set.run_plant(params, uncertainty.nominal().replace(e_factor=1.4))
    nominal = plant_set.run_plant(params, uncertainty.nominal())
    assert stiff.top_rad < nominal.top_rad <= params.max_reference_rad
    assert all(s.reachable for s in stiff.steps)
    assert max(s.to_rad for s in stiff.steps) == stiff.top_rad
    assert math.isfinite(nominal.settling_s) and nominal.overshoot < 0.05


def test_summary_counts_passes():
    params = ControllerParameters()
    runs = plant_set.run_set(params, [uncertainty.nominal().replace(e_factor=0.8),
                                      uncertainty.nominal().replace(late_samples=3,
                                                                    regulator_time_constant_s=0.15)])
    s = plant_set.summarise(runs)
    assert s.plants == 2 and s.passed == sum(r.passed for r in runs)
    assert s.worst_settling_s >= s.median_settling_s


def test_map_runs_every_mode_and_draws(tmp_path):
    result = robustness_map.compute_map(('operator', 'linearised_pi'), (1.0,), 'late_samples',
                                        (1, 2), dwell_s=2.0)
    assert result.settling_s['operator'].shape == (2, 1)
    path = robustness_map.draw_map(result, tmp_path / 'map.png')
    assert path.stat().st_size > 1000
    assert json.loads(json.dumps(result.to_json()))['y_values'] == [1, 2]
    assert robustness_map.main(['--modes', 'pi', '--y', 'jitter', '--y-values', '0',
                                '--e-factors', '1.0', '--dwell', '2',
                                '--out', str(tmp_path / 'cli.png')]) == 0
    assert (tmp_path / 'cli.json').is_file()
