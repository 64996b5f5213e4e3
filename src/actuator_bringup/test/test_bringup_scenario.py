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

"""Scenario files and the process stopper (pure)."""

import sys
import textwrap
import time

import pytest

from actuator_bringup.processes import ManagedProcess
from testkit import wait_for_output
from actuator_bringup.scenario import (ScenarioError, available_scenarios, controller_values,
                                       load_scenario, parameter_file_text, parameters_in_file)


def test_shipped_scenarios_load_with_the_paper_reference():
    names = available_scenarios()
    assert {'paper', 'paper_sim', 'paper_experiment', 'baseline_pi'} <= set(names)
    for name in ('paper', 'paper_sim', 'paper_experiment', 'baseline_pi'):
        s = load_scenario(name)
        assert s.kind == 'step' and s.reference_rad == 3.0 and 0 < s.duration_s <= 10
        assert s.plant['youngs_modulus_pa'] > 0
    assert load_scenario('paper').compare_with == ('baseline_pi',)
    assert controller_values(load_scenario('baseline_pi'))['mode'] == 'pi'
    paper_exp = controller_values(load_scenario('paper_experiment'))
    assert (paper_exp['kp'], paper_exp['ki']) == (10.0, 0.25)   # the paper's Section 4.2


@pytest.mark.parametrize('body, message', [
    ('other: 1', "'scenario:' missing"),
    ('scenario: {duration_s: 1, reference_rad: x}', 'reference_rad must be a number'),
    ('scenario: {duration_s: -1, reference_rad: 1}', 'duration_s must be > 0'),
    ('scenario: {name: "a b", duration_s: 1, reference_rad: 1}', 'name must be'),
    ('scenario: {duration_s: 1, reference_rad: 1, controller: {gains: 1}}', 'unknown controller'),
    ('scenario: {duration_s: 1, reference_rad: 1, plant: 3}', 'plant must be a mapping'),
    ('scenario: {staircase: {levels: [1, top], dwell_s: 2}}', "level 'top' must be"),
    ('scenario: {staircase: {levels: [1, -0.5], dwell_s: 2}}', 'level -0.5 must be'),
    ('scenario: {staircase: {levels: [], dwell_s: 2}}', 'non-empty list'),
    ('scenario: {staircase: {levels: [1], dwell_s: 0}}', 'dwell_s must be > 0'),
    ('scenario: {staircase: {levels: [1], dwell_s: 2, hold: 1}}', 'mapping with levels'),
    ('scenario: {staircase: {levels: [1], dwell_s: 2}, duration_s: 3}', 'no meaning for a '
                                                                       'staircase'),
    ('scenario: {duration_s: 2, reference_rad: 1, ramp_s: 3}', 'must not exceed duration_s'),
    ('scenario: {duration_s: 2, reference_rad: 1, compare_with: [a, 3]}', 'compare_with must'),
])
def test_malformed_scenarios_say_what_is_wrong(tmp_path, body, message):
    path = tmp_path / 'scenario_bad.yaml'
    path.write_text(body)
    with pytest.raises(ScenarioError, match=message):
        load_scenario(str(path))


def test_staircase_and_ramp_scenarios(tmp_path):
    stair = load_scenario('staircase')
    assert stair.kind == 'staircase' and stair.levels[5] is None      # 'max'
    assert stair.levels == (0.5, 1.0, 2.0, 3.0, 4.0, None, 2.5, 0.5)
    assert stair.duration_s == 8 * stair.dwell_s
    assert stair.compare_with == ('staircase_stand_in', 'staircase_pi')
    assert stair.followed_by == ('robust_exact',)
    assert controller_values(load_scenario('staircase_stand_in'))['design_model'] == 'hooke_fit'
    robust = load_scenario('robust_exact')
    assert robust.kind == 'ramp' and 0 < robust.ramp_s <= robust.duration_s
    assert robust.plant['static_model'] == 'exact'
    assert robust.plant['youngs_modulus_pa'] != stair.plant['youngs_modulus_pa']


def test_parameter_files_round_trip(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text(parameter_file_text('/**', {'kp': 0.5, 'mode': 'pi'}, 'generated'))
    assert parameters_in_file(path, 'controller') == {'kp': 0.5, 'mode': 'pi'}
    path.write_text(textwrap.dedent("""\
        controller:
          ros__parameters: {kp: 1.0, ki: 2.0}
        /**:
          ros__parameters: {kp: 3.0}
        """))
    assert parameters_in_file(path, 'controller') == {'kp': 1.0, 'ki': 2.0}


@pytest.mark.process
@pytest.mark.parametrize('ignore, stopped_by', [
    ([], 'SIGINT'), (['SIGINT'], 'SIGTERM'), (['SIGINT', 'SIGTERM'], 'SIGKILL')])
def test_stop_escalates_sigint_sigterm_sigkill(tmp_path, ignore, stopped_by):
    code = ('import signal, time\n'
            + ''.join(f'signal.signal(signal.{s}, signal.SIG_IGN)\n' for s in ignore)
            + 'print("ready", flush=True)\ntime.sleep(60)\n')
    proc = ManagedProcess('sleeper', [sys.executable, '-c', code], None, tmp_path / 'log')
    assert wait_for_output(proc, 'ready', 20.0)
    # A stage the sleeper ignores waits 1 s; the one that stops it has a loaded machine's
    # bound (Python's exit on SIGINT took over 1 s beside two busy processes).
    timeouts = {s: 1.0 if s in ignore else 20.0 for s in ('SIGINT', 'SIGTERM')}
    exit_code = proc.stop(sigint_timeout_s=timeouts['SIGINT'],
                          sigterm_timeout_s=timeouts['SIGTERM'], sigkill_timeout_s=20.0)
    assert proc.stopped_by == stopped_by and exit_code is not None and not proc.running()


@pytest.mark.process
def test_stop_all_runs_each_stage_for_every_process(tmp_path):
    from actuator_bringup.processes import stop_all
    code = ('import signal, sys, time\n'
            'if sys.argv[1] == "stubborn":\n'
            '    signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
            'print("ready", flush=True)\ntime.sleep(60)\n')
    procs = [ManagedProcess(name, [sys.executable, '-c', code, name], None, tmp_path / name)
             for name in ('polite', 'stubborn')]
    for proc in procs:
        assert wait_for_output(proc, 'ready', 20.0)
    # The SIGINT stage lasts its whole timeout (the stubborn one ignores it): long enough for
    # the polite one's exit, which a loaded machine slows, measured now on a third sleeper.
    reference = ManagedProcess('reference', [sys.executable, '-c', code, 'polite'], None,
                               tmp_path / 'reference')
    assert wait_for_output(reference, 'ready', 20.0)
    start_s = time.monotonic()
    assert reference.stop(sigint_timeout_s=20.0) is not None
    assert reference.stopped_by == 'SIGINT'
    results = stop_all(procs, sigint_timeout_s=1.0 + 5 * (time.monotonic() - start_s),
                       sigterm_timeout_s=20.0)
    assert results['polite'][1] == 'SIGINT' and results['stubborn'][1] == 'SIGTERM'
    assert all(code is not None for code, _sig in results.values())
    assert not any(p.running() for p in procs)


def test_node_commands_put_the_shipped_file_first_and_the_namespace_last(tmp_path):
    from actuator_bringup.graphs import node_commands, record_command
    from actuator_ros_utils.topics import CONTRACT_TOPICS
    commands = node_commands(load_scenario('baseline_pi'), tmp_path, '/arm1')
    controller = [str(a) for a in commands['controller']]
    files = [controller[i + 1] for i, a in enumerate(controller) if a == '--params-file']
    assert files[0].endswith('operator_controller/config/baseline_pi.yaml')
    assert files[1] == str(tmp_path / 'controller_scenario.yaml')
    assert parameters_in_file(tmp_path / 'controller_scenario.yaml', 'x') == {
        'sample_period_s': 0.1, 'mode': 'pi'}        # the plant camera's 10 Hz
    assert controller[-2:] == ['-r', '__ns:=/arm1']
    assert [str(a) for a in commands['estimator']][3].endswith(
        'angle_estimator/config/estimator.yaml')
    assert '-r' not in node_commands(load_scenario('paper'), tmp_path)['plant']
    record = [str(a) for a in record_command(CONTRACT_TOPICS, tmp_path / 'bag', 'mcap',
                                             '/arm1')]
    assert record[-3:] == ['--ros-args', '-r', '__ns:=/arm1']
    assert 'actuator/angle_ref' in record


@pytest.mark.parametrize('topic, namespace, expected', [
    ('/actuator/angle', '', 'actuator/angle'),
    ('/arm1/actuator/angle', '/arm1', 'actuator/angle'),
    ('/arm1/actuator/angle', 'arm1/', 'actuator/angle'),
    ('/arm2/actuator/angle', '/arm1', 'arm2/actuator/angle'),
])
def test_recorded_names_are_read_relative_to_the_namespace(topic, namespace, expected):
    from actuator_bringup.analysis import relative_name
    assert relative_name(topic, namespace) == expected
