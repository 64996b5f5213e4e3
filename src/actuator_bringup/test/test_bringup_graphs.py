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

"""What the experiment runner starts in simulation and on the bench (pure: command lines)."""

import math

import pytest
import yaml

from actuator_bringup import bench as bench_module
from actuator_bringup.graphs import (BENCH, DRY_RUN, SIM, BenchOptionError, BenchOptions,
                                     bench_graph, bench_options, sim_graph)
from actuator_bringup.scenario import load_scenario, package_config, parameters_in_file
from actuator_ros_utils import topics


def params_files(argv):
    argv = [str(a) for a in argv]
    return [argv[i + 1] for i, a in enumerate(argv) if a == '--params-file']


def overrides(argv):
    """-p key:=value pairs of a command line, the values read as YAML (as rcl reads them)."""
    argv = [str(a) for a in argv]
    pairs = (argv[i + 1].split(':=', 1) for i, a in enumerate(argv) if a == '-p')
    return {key: yaml.safe_load(value) for key, value in pairs}


def test_bench_graph_is_bench_nodes_with_the_scenario_namespace_and_calibration(tmp_path):
    calibration = tmp_path / 'estimator_bench.yaml'
    calibration.write_text('/**:\n  ros__parameters:\n    straight_length_px: 180.0\n')
    scenario = load_scenario('baseline_pi').replace(estimator={'warn_period_s': 4.0})
    options = BenchOptions(dry_run=False, device='/dev/video2', port='/dev/ttyUSB1',
                           frame_rate_hz=20.0, estimator_params=str(calibration))
    graph = bench_graph(scenario, tmp_path, tmp_path / 'bag', options, namespace='/arm1')
    assert graph.mode == BENCH and graph.watched == ('camera', 'regulator')
    assert list(graph.nodes) == ['camera', 'estimator', 'controller', 'regulator']
    for argv in graph.nodes.values():
        assert [str(a) for a in argv][-2:] == ['-r', '__ns:=/arm1']
    camera, estimator, controller, regulator = (graph.nodes[n] for n in graph.nodes)
    assert overrides(camera) == {'device': '/dev/video2', 'frame_rate_hz': 20.0}
    assert overrides(regulator) == {'backend': 'serial', 'port': '/dev/ttyUSB1'}
    # The controller steps at the camera's rate; its reference is the runner's step.
    assert overrides(controller) == {'reference': 0.0, 'sample_period_s': 0.05}
    # Installed file, the scenario's overrides, then the bench's calibration (later wins).
    files = params_files(estimator)
    assert files[0] == str(package_config('angle_estimator', 'estimator.yaml'))
    assert files[1:] == [str(tmp_path / 'estimator_scenario.yaml'), str(calibration)]
    assert parameters_in_file(files[1], 'estimator') == {'warn_period_s': 4.0}
    files = params_files(controller)
    assert files[0] == str(package_config('operator_controller', 'baseline_pi.yaml'))
    assert parameters_in_file(files[1], 'controller') == {'mode': 'pi'}
    assert params_files(regulator) == [str(package_config('actuator_drivers', 'regulator.yaml'))]
    # No simulator on the bench; the regulator stops after the controller, the recorder last.
    assert not any('plant' in str(a) for argv in graph.nodes.values() for a in argv)
    assert graph.stop_stages == (('camera', 'estimator', 'controller'), ('regulator',))
    assert set(graph.publishers) == set(bench_module.BENCH_TOPICS)
    assert graph.publishers[topics.PRESSURE_OUT] == 'regulator'
    assert topics.PRESSURE_MEASURED in graph.recorded
    assert topics.PRESSURE_MEASURED not in graph.awaited       # recorded when present
    assert topics.PRESSURE_OUT in graph.received
    recorder = [str(a) for a in graph.recorder]
    assert recorder[-3:] == ['--ros-args', '-r', '__ns:=/arm1']
    assert [t for t in recorder if t in bench_module.BENCH_TOPICS] == list(
        bench_module.BENCH_TOPICS)


def test_dry_run_graph_replays_the_video_through_the_dry_run_backend(tmp_path):
    options = BenchOptions(dry_run=True, video=str(tmp_path / 'v.avi'), frame_rate_hz=10.0)
    scenario = load_scenario('paper').replace(record_images=False)
    graph = bench_graph(scenario, tmp_path, tmp_path / 'bag', options)
    assert graph.mode == DRY_RUN
    assert overrides(graph.nodes['camera']) == {'device': str(tmp_path / 'v.avi'),
                                                'loop': True, 'frame_rate_hz': 10.0}
    assert overrides(graph.nodes['regulator']) == {'backend': 'dry_run'}
    assert '-r' in graph.nodes['camera'] and '__ns:=' not in ' '.join(
        map(str, graph.nodes['camera']))
    assert topics.IMAGE not in graph.awaited and '--exclude-images' in graph.recorder


@pytest.mark.parametrize('rate_hz, timeout_s', [(30.0, None), (10.0, None), (5.0, 1.0),
                                                (0.5, 10.0)])
def test_slow_cameras_stretch_the_watchdog_and_the_command_timeout(rate_hz, timeout_s):
    specs = {s.name: s for s in bench_module.bench_nodes(False, frame_rate_hz=rate_hz)}
    controller, regulator = specs['controller'].overrides, specs['regulator'].overrides
    assert controller['sample_period_s'] == pytest.approx(1.0 / rate_hz, rel=1e-12)
    assert controller.get('watchdog_timeout_s') == timeout_s
    assert regulator.get('command_timeout_s') == timeout_s


def test_the_shipped_timeouts_are_the_ones_bench_nodes_assumes():
    controller = parameters_in_file(package_config('operator_controller', 'operator.yaml'), 'c')
    regulator = parameters_in_file(package_config('actuator_drivers', 'regulator.yaml'), 'r')
    assert controller['watchdog_timeout_s'] == bench_module.TIMEOUT_S
    assert regulator['command_timeout_s'] == bench_module.TIMEOUT_S
    camera = parameters_in_file(package_config('actuator_drivers', 'camera.yaml'), 'camera')
    assert bench_module.TIMEOUT_PERIODS / camera['frame_rate_hz'] == bench_module.TIMEOUT_S
    with pytest.raises(ValueError, match='too slow'):
        bench_module.frame_timeouts_s(0.4)


def test_simulation_controller_steps_at_the_plant_camera_rate(tmp_path):
    fast = load_scenario('paper')
    fast = fast.replace(plant=dict(fast.plant, camera_rate_hz=30.0))
    graph = sim_graph(fast, tmp_path, tmp_path / 'bag')
    assert graph.mode == SIM and list(graph.nodes) == ['plant', 'estimator', 'controller']
    assert graph.watched == graph.commanded == ('plant',)
    written = parameters_in_file(tmp_path / 'controller_scenario.yaml', 'controller')
    assert written['sample_period_s'] == pytest.approx(1 / 30.0)
    explicit = fast.replace(controller={'mode': 'operator', 'sample_period_s': 0.05})
    sim_graph(explicit, tmp_path, tmp_path / 'bag')
    written = parameters_in_file(tmp_path / 'controller_scenario.yaml', 'controller')
    assert written['sample_period_s'] == 0.05                      # the scenario's own wins


def test_bench_options_defaults_come_from_the_installed_driver_files():
    options = bench_options(bench=True, dry_run=False)
    assert (options.device, options.port, options.frame_rate_hz) == ('0', '/dev/ttyACM0', 10.0)
    assert bench_options(bench=False, dry_run=False) is None
    assert bench_options(False, True).dry_run and bench_options(False, True).video == ''


def test_a_dry_run_video_sets_the_frame_rate_unless_given(tmp_path):
    video = tmp_path / 'v.avi'
    bench_module.write_rehearsal_video(video, (0.0, 1.0), hold_frames=2, rate_hz=25.0)
    assert bench_options(False, True, video=str(video)).frame_rate_hz == pytest.approx(25.0)
    assert bench_options(False, True, video=str(video), frame_rate_hz=10.0).frame_rate_hz == 10.0
    frames = tmp_path / 'frames'
    bench_module.write_rehearsal_video(frames, (0.0,), hold_frames=1)
    assert bench_options(False, True, video=str(frames)).frame_rate_hz == 10.0  # camera.yaml


@pytest.mark.parametrize('kwargs, message', [
    ({'bench': False, 'dry_run': False, 'port': '/dev/ttyUSB0'}, 'only with --bench'),
    ({'bench': False, 'dry_run': False, 'frame_rate_hz': 30.0}, '--frame-rate'),
    ({'bench': False, 'dry_run': True, 'device': '0'}, 'dry run replays'),
    ({'bench': True, 'dry_run': False, 'video': 'x.avi'}, '--device'),
    ({'bench': False, 'dry_run': True, 'video': '/nonexistent/x.avi'}, 'no such file'),
    ({'bench': True, 'dry_run': False, 'estimator_params': '/nonexistent.yaml'}, 'no such'),
    ({'bench': True, 'dry_run': False, 'frame_rate_hz': 0.1}, 'too slow'),
    ({'bench': True, 'dry_run': False, 'frame_rate_hz': math.nan}, 'must be > 0'),
])
def test_bad_bench_options_say_what_is_wrong(kwargs, message):
    with pytest.raises(BenchOptionError, match=message):
        bench_options(**kwargs)


@pytest.mark.parametrize('name, namespace, owner', [
    ('/regulator: regulator', '', 'regulator'),
    ('/rig/camera: camera', '/rig', 'camera'),
    ('/rig/camera: camera', 'rig/', 'camera'),
    ('/other/regulator: regulator', '/rig', None),      # another arm's driver
    ('/regulator: regulator', '/rig', None),
    ('/rig/regulator_x: regulator', '/rig', None),
    ('/rig/controller: control loop', '/rig', None),     # not watched
])
def test_diagnostics_status_owner(name, namespace, owner):
    from actuator_bringup.runner_node import status_owner
    assert status_owner(name, namespace, ('camera', 'regulator')) == owner


@pytest.mark.node
def test_runner_node_sees_a_driver_report_error(ros_context, wait):
    """The runner's readiness and run checks read the drivers' /diagnostics levels."""
    import os

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from actuator_bringup.runner_node import RunnerNode
    from actuator_ros_utils.qos import DIAGNOSTICS_QOS
    context, executor, spin_until = ros_context
    driver = RunnerNode(dict(os.environ), '/rig', watched=('camera', 'regulator'))
    try:
        helper = rclpy.create_node('fake_drivers', context=context)
        executor.add_node(helper)
        pub = helper.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, DIAGNOSTICS_QOS)

        def report(regulator_level):
            pub.publish(DiagnosticArray(status=[
                DiagnosticStatus(name='/rig/camera: camera', level=DiagnosticStatus.OK,
                                 message='capturing'),
                DiagnosticStatus(name='/rig/regulator: regulator', level=regulator_level,
                                 message='backend fault, 0 Pa: port gone',
                                 values=[KeyValue(key='commands', value='12'),
                                         KeyValue(key='state', value='safe')]),
                DiagnosticStatus(name='/other/camera: camera', level=DiagnosticStatus.ERROR,
                                 message='not ours')]))
        assert driver.unreported() == ['camera', 'regulator'] and not driver.faults()

        def seen(level):
            report(level)
            spin_until(lambda: False, 0.05)
            driver.spin_for(0.05)
            return driver.statuses.get('regulator', (None,))[0] == level[0]
        assert wait(lambda: seen(DiagnosticStatus.WARN), 15.0)
        assert driver.unreported() == [] and driver.faults() == []
        assert wait(lambda: seen(DiagnosticStatus.ERROR), 15.0)
        assert driver.faults() == ['regulator: backend fault, 0 Pa: port gone']
        assert driver.reported_number('regulator', 'commands') == 12.0
        assert math.isnan(driver.reported_number('regulator', 'state'))
        assert math.isnan(driver.reported_number('camera', 'commands'))
    finally:
        driver.close()


@pytest.mark.node
def test_runner_node_reads_the_controller_loop_without_judging_it(ros_context, wait):
    """loop_running() follows the controller's keys; its level is no driver fault."""
    import os

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from actuator_bringup.runner_node import RunnerNode
    from actuator_ros_utils.qos import DIAGNOSTICS_QOS
    context, executor, spin_until = ros_context
    driver = RunnerNode(dict(os.environ), '/rig', watched=('plant',),
                        controlling=('controller',))
    try:
        helper = rclpy.create_node('fake_controller', context=context)
        executor.add_node(helper)
        pub = helper.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, DIAGNOSTICS_QOS)

        def seen(applied, held):
            pub.publish(DiagnosticArray(status=[DiagnosticStatus(
                name='/rig/controller: control loop', level=DiagnosticStatus.ERROR,
                message='watchdog', values=[KeyValue(key='commands_applied', value=applied),
                                            KeyValue(key='first_command_held', value=held)])]))
            spin_until(lambda: False, 0.05)
            driver.spin_for(0.05)
            values = driver.reported.get('controller', {})
            return (values.get('commands_applied'), values.get('first_command_held')) == (
                applied, held)
        assert not driver.loop_running('controller')            # nothing reported yet
        assert wait(lambda: seen('true', 'true'), 15.0)
        assert not driver.loop_running('controller')            # its first command held
        assert wait(lambda: seen('false', 'false'), 15.0)
        assert not driver.loop_running('controller')            # frozen
        assert wait(lambda: seen('true', 'false'), 15.0)
        assert driver.loop_running('controller')
        assert driver.faults() == [] and driver.unreported() == ['plant']
    finally:
        driver.close()


def test_only_applied_commands_with_no_held_start_read_as_a_running_loop():
    from actuator_bringup.runner_node import reports_loop_running
    assert reports_loop_running({'commands_applied': 'true', 'first_command_held': 'false'})
    for values in ({}, {'commands_applied': 'true'}, {'first_command_held': 'false'},
                   {'commands_applied': 'false', 'first_command_held': 'false'},
                   {'commands_applied': 'true', 'first_command_held': 'true'}):
        assert not reports_loop_running(values), values


class FakeDriver:
    """What not_ready reads of the runner's node, set by hand."""

    def __init__(self, **changes):
        self.received = {topics.ANGLE: 5, topics.PRESSURE_CMD: 5}
        self.matched, self.recorded, self.numbers = True, True, {('plant', 'commands'): 3.0}
        self.running = {'controller'}
        self.__dict__.update(changes)

    def loop_running(self, node):
        return node in self.running

    def reference_matched(self):
        return self.matched

    def recorder_has(self, _topic):
        return self.recorded

    def unreported(self):
        return [n for n, _k in [('plant', '')] if ('plant', 'commands') not in self.numbers]

    def faults(self):
        return []

    def reported_number(self, node, key):
        return self.numbers.get((node, key), math.nan)


def test_the_plant_must_have_received_commands_before_the_step(tmp_path):
    """The plant's /diagnostics count decides readiness, not the runner's own reception.

    The runner receiving the controller's commands is not enough: the plant's own
    subscription can match seconds later, and the first step would then start from 0 Pa.
    """
    from actuator_bringup.graphs import not_ready
    graph = sim_graph(load_scenario('paper'), tmp_path, tmp_path / 'bag')
    assert not_ready(graph, FakeDriver()) == []
    waiting = not_ready(graph, FakeDriver(numbers={('plant', 'commands'): 0.0}))
    assert waiting == ['no command has reached plant yet (its /diagnostics)']
    assert 'not reporting on /diagnostics: plant' in not_ready(graph, FakeDriver(numbers={}))
    silent = FakeDriver(received={topics.ANGLE: 3, topics.PRESSURE_CMD: 0})
    assert not_ready(graph, silent) == [f'no message yet on {topics.PRESSURE_CMD}']
    assert len(not_ready(graph, FakeDriver(matched=False, recorded=False))) == 2


def test_the_controller_must_report_its_loop_running_before_the_rest_before_the_step(
        tmp_path):
    """A controller that is frozen or still holds its first command keeps the run waiting.

    On a loaded machine the plant's pressure reports can lag so far that the controller
    freezes once at its start; a step started meanwhile starts from another state.
    """
    from actuator_bringup.graphs import not_ready
    graph = sim_graph(load_scenario('paper'), tmp_path, tmp_path / 'bag')
    assert graph.controlling == ('controller',)
    assert not_ready(graph, FakeDriver(running=set())) == [
        'control loop of controller not running yet (commands not applied, or its first '
        'command still held; its /diagnostics)']
    options = BenchOptions(dry_run=True, video=str(tmp_path / 'v.avi'), frame_rate_hz=10.0)
    assert bench_graph(load_scenario('paper'), tmp_path, tmp_path / 'bag2',
                       options).controlling == ('controller',)


def _ros_args(argv):
    argv = [str(a) for a in argv]
    return argv[argv.index('--ros-args') + 1:]


def test_composed_simulation_runs_estimator_and_controller_as_one_process(tmp_path):
    """--composed: one estimator_controller argv, the estimator's files then the controller's.

    The namespace appears once; it is stopped together with the plant.
    """
    scenario = load_scenario('paper')
    (tmp_path / 'a').mkdir()
    (tmp_path / 'c').mkdir()
    apart = sim_graph(scenario, tmp_path / 'a', tmp_path / 'bag', namespace='/arm1')
    graph = sim_graph(scenario, tmp_path / 'c', tmp_path / 'bag', namespace='/arm1',
                      composed=True)
    assert list(graph.nodes) == ['plant', 'estimator_controller']
    argv = [str(a) for a in graph.nodes['estimator_controller']]
    assert argv[0].endswith('estimator_controller') and argv[1] == '--ros-args'
    expected = [*_ros_args(apart.nodes['estimator'])[:-2],
                *_ros_args(apart.nodes['controller'])[:-2]]
    assert [a.replace(str(tmp_path / 'c'), str(tmp_path / 'a')) for a in argv[2:-2]] == expected
    assert argv[-2:] == ['-r', '__ns:=/arm1'] and argv.count('__ns:=/arm1') == 1
    assert _ros_args(graph.nodes['plant'])[-2:] == ['-r', '__ns:=/arm1']
    assert graph.stop_stages == (('plant', 'estimator_controller'),)
    # The nodes keep their names: the cross-talk check's publishers are the same.
    assert graph.publishers == apart.publishers


def test_composed_bench_graph_drops_the_node_name_remaps(tmp_path):
    """On the bench the composed argv has no `-r __node:=NAME`; the regulator stops last.

    Each node argv has `-r __node:=NAME`; in one process that would rename both nodes.
    """
    options = BenchOptions(dry_run=False, device='0', port='/dev/ttyUSB1', frame_rate_hz=20.0)
    graph = bench_graph(load_scenario('baseline_pi'), tmp_path, tmp_path / 'bag', options,
                        composed=True)
    assert list(graph.nodes) == ['camera', 'estimator_controller', 'regulator']
    argv = [str(a) for a in graph.nodes['estimator_controller']]
    assert not any(a.startswith('__node:=') for a in argv)
    assert any(a.startswith('__node:=') for a in map(str, graph.nodes['camera']))
    # The controller's -p overrides and both nodes' files are there.
    assert overrides(argv) == {'reference': 0.0, 'sample_period_s': 0.05}
    files = params_files(argv)
    assert files[0] == str(package_config('angle_estimator', 'estimator.yaml'))
    assert str(package_config('operator_controller', 'baseline_pi.yaml')) in files
    assert graph.stop_stages == (('camera', 'estimator_controller'), ('regulator',))


def test_the_runner_sends_each_change_of_the_reference_again_soon_after():
    """A best-effort controller that lost a step's first message gets it CHANGE_REPEAT_S later."""
    from actuator_bringup.experiment import (CHANGE_REPEAT_S, CHANGE_REPEATS,
                                             REFERENCE_REPEAT_S, publish_plan)
    from actuator_bringup.reference_plan import ReferencePlan
    from plant_sim.staircase import Schedule

    class Driver:
        def __init__(self):
            self.now_s, self.sent = 0.0, []

        def publish_reference(self, value):
            self.sent.append((round(self.now_s, 6), value))

        def spin_for(self, seconds):
            self.now_s += seconds

    driver = Driver()
    plan = ReferencePlan('staircase', 4.0, 0.5, None,
                         schedule=Schedule((0.0, 2.0), (0.5, 1.0), 0.0, 4.0))
    publish_plan(driver, plan, clock=lambda: driver.now_s)
    for step_s, level in ((0.0, 0.5), (2.0, 1.0)):
        burst = [(round(step_s + k * CHANGE_REPEAT_S, 6), level)
                 for k in range(CHANGE_REPEATS + 1)]
        at = driver.sent.index(burst[0])
        assert driver.sent[at:at + CHANGE_REPEATS + 1] == burst
    # Between the bursts, every REFERENCE_REPEAT_S; never a level before its step.
    gaps = [b[0] - a[0] for a, b in zip(driver.sent, driver.sent[1:])]
    assert max(gaps) <= REFERENCE_REPEAT_S + 1e-9
    assert all(v == (0.5 if t < 2.0 else 1.0) for t, v in driver.sent)
    # Per level: its burst, then 0.65, 1.15, 1.65 s after the step (the next is the change).
    assert len(driver.sent) == 2 * (CHANGE_REPEATS + 1) + 2 * 3
