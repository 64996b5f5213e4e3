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

"""Analysis of an experiment bag: CSV export, metrics, plots (pure, synthetic bags)."""

import csv
import json
import math

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from actuator_bringup import analysis
from actuator_bags.bag_format import BagError, TopicInfo, qos_from_values
from actuator_bags.bag_writer import SplitBagWriter

from actuator_bringup.analyse import main as analyse_main

STORE = get_typestore(Stores.ROS2_JAZZY)
FLOAT64 = 'std_msgs/msg/Float64'
T0_NS = 1_700_000_000_000_000_000
STEP_NS = T0_NS + 300_000_000          # the reference is first published 0.3 s in


def first_order(t, tau=0.4, r=3.0, delay=0.2):
    return np.where(t > delay, r * (1 - np.exp(-(t - delay) / tau)), 0.0)


def experiment_bag(path, r=3.0, tau=0.4):
    writer = SplitBagWriter(path, 'mcap')
    writer.open()
    for topic in ('/plant/angle_true', '/actuator/angle', '/actuator/angle_ref',
                  '/actuator/pressure_cmd', '/plant/pressure'):
        writer.add_topic(TopicInfo(topic, FLOAT64, (qos_from_values(1, 10, 1, 2),)))

    def put(topic, stamp_ns, value):
        writer.write(topic, int(stamp_ns),
                     STORE.serialize_cdr(STORE.types[FLOAT64](data=float(value)), FLOAT64))
    truth = []
    for k in range(60):                                     # camera at 10 Hz, 6 s
        stamp = T0_NS + k * 100_000_000
        t = (stamp - STEP_NS) * 1e-9
        y = float(first_order(np.array([t]), tau, r)[0])
        truth.append((t, y))
        put('/plant/angle_true', stamp, y)
        put('/actuator/angle', stamp + 5_000_000, y + 0.001)
        if stamp >= STEP_NS:
            if (stamp - STEP_NS) % 500_000_000 == 0:
                put('/actuator/angle_ref', stamp - 1, r)
            put('/actuator/pressure_cmd', stamp + 7_000_000, 11e3 + 1e3 * math.exp(-t))
        put('/plant/pressure', stamp + 1, 5e3)
    writer.close()
    return np.array(truth)


def test_metrics_are_step_metrics_of_the_true_angle_from_the_step(tmp_path):
    from plant_sim.metrics import step_metrics
    truth = experiment_bag(tmp_path / 'run')
    signals = analysis.load_signals(tmp_path / 'run')
    assert signals.t0_ns == STEP_NS - 1                       # first reference message
    got = analysis.run_metrics(signals)
    t, y = truth[:, 0] + 1e-9, truth[:, 1]                   # times relative to t0
    keep = t >= 0
    p = 11e3 + 1e3 * np.exp(-np.maximum(t[keep], 0))
    want = step_metrics(t[keep], y[keep], 3.0, p)
    for name in ('dead_time_s', 'rise_time_s', 'settling_time_s', 'overshoot_fraction',
                 'steady_state_error_rad', 'iae_rad_s'):
        np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=1e-6,
                                   atol=1e-6, err_msg=name)
    assert got.peak_pressure_pa == pytest.approx(12e3, rel=1e-3)   # the first command
    assert 0.1 < got.rise_time_s < 1.5 and got.overshoot_fraction == 0.0


def test_csv_has_a_row_per_message_and_held_values(tmp_path):
    experiment_bag(tmp_path / 'run')
    signals = analysis.load_signals(tmp_path / 'run')
    path = analysis.export_csv(signals, tmp_path / 'run.csv')
    with path.open() as stream:
        rows = list(csv.DictReader(stream))
    total = sum(v.size for _, v in signals.series.values())
    assert len(rows) == len(np.unique(np.concatenate([t for t, _ in signals.series.values()])))
    assert len(rows) <= total
    assert list(rows[0]) == ['time_s', 'actuator/angle', 'actuator/angle_ref',
                             'actuator/pressure_cmd', 'plant/angle_true', 'plant/pressure']
    assert rows[0]['actuator/angle_ref'] == ''                 # not yet published
    last = rows[-1]
    assert float(last['actuator/angle_ref']) == 3.0
    np.testing.assert_allclose(float(last['plant/angle_true']), signals.get(
        'plant/angle_true')[1][-1], rtol=0)
    times = [float(r['time_s']) for r in rows]
    assert times == sorted(times) and times[0] < 0 < times[-1]


def test_analyse_command_writes_csv_metrics_and_a_comparison_plot(tmp_path, capsys):
    experiment_bag(tmp_path / 'a')
    experiment_bag(tmp_path / 'b', tau=0.8)
    code = analyse_main([str(tmp_path / 'a'), '--out', str(tmp_path / 'a.csv'), '--metrics',
                        str(tmp_path / 'm.json'), '--plot', str(tmp_path / 'a.png'),
                        '--compare', str(tmp_path / 'b')])
    assert code == 0
    metrics = json.loads((tmp_path / 'm.json').read_text())
    assert set(metrics) == {'a', 'b'}
    assert metrics['b']['rise_time_s'] > metrics['a']['rise_time_s']
    assert (tmp_path / 'a.png').stat().st_size > 10_000
    out = capsys.readouterr().out
    assert '| a |' in out and '| b |' in out


def test_bag_without_float_topics_is_a_clear_error(tmp_path):
    writer = SplitBagWriter(tmp_path / 'empty', 'mcap')
    writer.open()
    writer.close()
    with pytest.raises(BagError, match='no Float64'):
        analysis.load_signals(tmp_path / 'empty')


def bench_signals(with_measured=False):
    """Return a bench run: no plant/*, the regulator driver's pressure_out (and measured)."""
    t = np.arange(-0.5, 4.0, 0.1)
    y = first_order(t)
    series = {'actuator/angle': (t, y), 'actuator/angle_ref': (np.array([0.0]), np.array([3.0])),
              'actuator/pressure_cmd': (t + 0.01, 11e3 + 0 * t),
              'actuator/pressure_out': (t + 0.02, 10e3 + 0 * t)}
    if with_measured:
        series['actuator/pressure_measured'] = (t + 0.03, 9e3 + 0 * t)
    return analysis.RunSignals('bench', 0, series)


def test_bench_metrics_are_on_the_estimate_and_say_so(tmp_path):
    from plant_sim.metrics import step_metrics
    signals = bench_signals()
    assert analysis.metric_signals(signals) == {'angle': 'actuator/angle',
                                                'pressure': 'actuator/pressure_cmd'}
    t, y = signals.get('actuator/angle')
    keep = t >= 0
    want = step_metrics(t[keep], y[keep], 3.0, np.full(np.count_nonzero(keep), 11e3))
    got = analysis.run_metrics(signals)
    np.testing.assert_allclose(got.settling_time_s, want.settling_time_s, rtol=1e-9)
    path = analysis.write_metrics({'bench': got}, tmp_path / 'm.json',
                                  {'bench': {'signals': analysis.metric_signals(signals)}})
    written = json.loads(path.read_text())['bench']
    assert written['signals']['angle'] == 'actuator/angle'
    assert written['settling_time_s'] == pytest.approx(want.settling_time_s)
    simulated = analysis.RunSignals('sim', 0, dict(signals.series, **{
        'plant/angle_true': signals.get('actuator/angle')}))
    assert analysis.metric_signals(simulated)['angle'] == 'plant/angle_true'


@pytest.mark.parametrize('with_measured, applied', [(False, 'actuator/pressure_out'),
                                                    (True, 'actuator/pressure_measured')])
def test_bench_lipschitz_uses_the_measured_else_the_sent_pressure(with_measured, applied):
    signals = bench_signals(with_measured)
    got = analysis.lipschitz_series(signals, {'mode': 'paper_loop'})
    assert got is not None
    as_plant = analysis.RunSignals('same', 0, {k: v for k, v in signals.series.items()
                                               if k != applied})
    as_plant.series['plant/pressure'] = signals.get(applied)
    want = analysis.lipschitz_series(as_plant, {'mode': 'paper_loop'})
    np.testing.assert_allclose(got[1], want[1], rtol=0, atol=0)


def test_bench_plot_shows_what_the_regulator_was_sent(tmp_path, monkeypatch):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    figures = []
    monkeypatch.setattr(plt, 'close', figures.append)          # keep the figure to look at
    path = analysis.plot_runs([bench_signals(with_measured=True)], tmp_path / 'b.png')
    assert path.stat().st_size > 10_000
    pressure_axis = figures[0].axes[1]
    labels = [line.get_label() for line in pressure_axis.get_lines()]
    monkeypatch.undo()
    plt.close(figures[0])
    assert labels == ['bench: command', 'bench: sent to the regulator', 'bench: measured']


def test_nearest_angle_errors():
    errors = analysis.nearest_angle_errors([0.01, 0.98, 3.2, -0.5], [0.0, 0.0, 1.0, 3.0, -0.5])
    np.testing.assert_allclose(errors, [0.01, 0.02, 0.2, 0.0], atol=1e-12)
    with pytest.raises(ValueError):
        analysis.nearest_angle_errors([0.0], [])


def static_run(e_factor=0.9):
    """Return a slow ramp on a static plant of eq. (10) with E x e_factor (pressure, angle)."""
    from actuator_model import TABLE1
    from plant_sim.dynamics import PlantParameters, PlantSimulator
    plant = PlantSimulator(PlantParameters(actuator=TABLE1.replace(
        youngs_modulus_pa=e_factor * TABLE1.youngs_modulus_pa, dead_zone_pa=2000.0)))
    t = np.arange(0.0, 6.0, 0.1)
    u = 2000.0 + 2000.0 * t
    y = np.array([plant.static_angle_rad(p) for p in u])
    return analysis.RunSignals('static', 0, {
        'actuator/angle': (t, y), 'plant/pressure': (t - 0.01, u),
        'actuator/angle_ref': (np.array([0.0]), np.array([3.0]))})


def test_lipschitz_parameters_follow_the_nodes_mapping(tmp_path):
    """Check that the analysis maps the controller's parameters as the node does.

    It takes them through node_parameters.build_parameters and
    actuator_model.overrides. A full parameter file lists youngs_modulus_pa
    at its default: under an actuator_yaml that means "as the file says".
    """
    from actuator_model import TABLE1
    signals = static_run()
    soft = TABLE1.replace(youngs_modulus_pa=0.8 * TABLE1.youngs_modulus_pa, dead_zone_pa=2000.0)
    soft.to_yaml(tmp_path / 'soft.yaml')
    from_file = analysis.lipschitz_series(signals, {
        'mode': 'paper_loop', 'actuator_yaml': str(tmp_path / 'soft.yaml'),
        'youngs_modulus_pa': TABLE1.youngs_modulus_pa, 'dead_zone_pa': 2000.0})
    direct = analysis.lipschitz_series(signals, {'mode': 'paper_loop',
                                                 'youngs_modulus_pa': soft.youngs_modulus_pa})
    nominal = analysis.lipschitz_series(signals, {'mode': 'paper_loop'})
    np.testing.assert_allclose(from_file[1], direct[1], rtol=1e-12)
    assert abs(from_file[1][-1] - nominal[1][-1]) > 0.01        # the model matters
    # K: scheduled with the mapping's k_ratio default, or the K parameter itself.
    from operator_controller import ControllerParameters
    from operator_controller.operators import deadbeat_k_m2_per_pa
    k = ControllerParameters().k_ratio * deadbeat_k_m2_per_pa(
        TABLE1.replace(dead_zone_pa=2000.0), 3.0)
    explicit = analysis.lipschitz_series(signals, {'mode': 'paper_loop', 'K': k})
    np.testing.assert_allclose(explicit[1], nominal[1], rtol=1e-9)
    assert analysis.lipschitz_series(signals, {'mode': 'pi'}) is None
    assert analysis.lipschitz_series(signals, {'mode': 'paper_loop', 'k_ratio': 0.4}) is None


def test_lipschitz_is_for_the_operators_that_ran_and_the_verdict_follows_the_value():
    from actuator_bringup.run_report import lipschitz_verdict
    signals = bench_signals(True)
    for mode in ('operator',):   # A = 0: identically 0
        t, values = analysis.lipschitz_series(signals, {'mode': mode})
        assert t.size and np.all(values == 0.0)
        assert 'identically 0' in lipschitz_verdict(0.0, mode)
    assert analysis.lipschitz_series(signals, {'mode': 'linearised_pi'}) is None
    assert 'FAILS' in lipschitz_verdict(1.2, 'paper_loop')
    low = lipschitz_verdict(0.3, 'paper_loop')
    assert 'lower bound' in low and 'does not show that eq. 15 holds' in low
