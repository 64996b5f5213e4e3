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

"""The bench graph: its description, its launch file, and a dry run over real processes.

launch/launch_ros are not installable here, so the launch file is compiled
and parsed (as test_bringup_launch.py does for experiment.launch.py) and the
graph it builds is checked through `bench_nodes`, the pure description it
calls. The dry run is the experiment runner's (`experiment --dry-run`), which
starts the very command lines `bench_nodes` gives (camera replaying a video
of plant_sim renders with known angles, estimator, controller, dry-run
regulator); the estimated angles in its bag are compared with the truth.
"""

import ast
import csv
import json
import os
import pathlib
import re
import subprocess
import time

import pytest

from actuator_bringup.bench import (BENCH_TOPICS, RECORDER, bench_nodes,
                                    write_rehearsal_video)
from actuator_bringup.executables import resolve_executable
from actuator_bringup.scenario import package_config
from actuator_ros_utils.topics import ANGLE, IMAGE, PRESSURE_OUT

LAUNCH = pathlib.Path(__file__).resolve().parents[1] / 'launch' / 'bench.launch.py'
ANGLE_TOLERANCE_RAD = 0.02


def declared_parameters(package, executable):
    """Names the node declares (its SPECS), to check every override against."""
    if package == 'actuator_drivers':
        from actuator_drivers.camera_node import SPECS as camera
        from actuator_drivers.regulator import SPECS as regulator
        return {spec.name for spec in {'camera': camera, 'regulator': regulator}[executable]}
    if package == 'operator_controller':
        from operator_controller.controller_node import SPECS
        return {spec.name for spec in SPECS}
    from angle_estimator.estimator_node import SPECS
    return {spec.name for spec in SPECS}


@pytest.fixture(scope='module')
def tree():
    source = LAUNCH.read_text()
    compile(source, str(LAUNCH), 'exec')  # a syntax error fails here
    return ast.parse(source, filename=str(LAUNCH))


def test_launch_file_builds_its_nodes_from_bench_nodes(tree):
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert 'generate_launch_description' in functions
    called = {getattr(n.func, 'id', getattr(n.func, 'attr', None))
              for n in ast.walk(tree) if isinstance(n, ast.Call)}
    assert {'bench_nodes', 'Node', 'OpaqueFunction', 'DeclareLaunchArgument'} <= called
    arguments = next(n for n in tree.body if isinstance(n, ast.Assign)
                     and n.targets[0].id == 'ARGUMENTS')
    names = [item[0] for item in ast.literal_eval(arguments.value)]
    assert {'dry_run', 'video', 'device', 'port', 'reference', 'record'} <= set(names)
    assert 'plant' not in LAUNCH.read_text().split('"""', 2)[2]  # no simulator on the bench


def test_launch_file_passes_every_bench_option_to_bench_nodes_and_the_namespace(tree):
    """One description: the launch file hands its arguments to bench_nodes.

    As the experiment runner does; every node and the recorder are in `namespace`.
    """
    import inspect
    call = next(n for n in ast.walk(tree) if isinstance(n, ast.Call)
                and getattr(n.func, 'id', None) == 'bench_nodes')
    passed = {k.arg for k in call.keywords}
    assert passed == set(inspect.signature(bench_nodes).parameters)
    nodes = [n for n in ast.walk(tree) if isinstance(n, ast.Call)
             and getattr(n.func, 'id', None) == 'Node']
    assert len(nodes) == 2                      # one per bench node (in a loop), the recorder
    for node in nodes:
        namespace = {k.arg: k.value for k in node.keywords}['namespace']
        assert ast.literal_eval(namespace.args[0]) == 'namespace'


@pytest.mark.parametrize('rate_hz', [10.0, 2.0])   # 2 Hz: the timeouts are overridden too
@pytest.mark.parametrize('dry_run', [False, True], ids=['bench', 'dry_run'])
def test_every_node_resolves_with_installed_files_and_declared_overrides(dry_run, rate_hz):
    specs = bench_nodes(dry_run, video='/tmp/rehearsal.avi', frame_rate_hz=rate_hz)
    assert [s.executable for s in specs] == ['camera', 'estimator', 'controller', 'regulator']
    for spec in specs:
        assert resolve_executable(spec.package, spec.executable)
        for package, filename in spec.config:
            assert package_config(package, filename).is_file()
        unknown = set(spec.overrides) - declared_parameters(spec.package, spec.executable)
        assert not unknown, f'{spec.executable} does not declare {unknown}'
    camera, regulator = specs[0].overrides, specs[3].overrides
    if dry_run:
        assert camera['device'] == '/tmp/rehearsal.avi' and camera['loop'] is True
        assert regulator['backend'] == 'dry_run' and 'port' not in regulator
    else:
        assert camera['device'] == '0' and regulator['backend'] == 'serial'
    assert resolve_executable(*RECORDER) and 'actuator/pressure_out' in BENCH_TOPICS


NODE_SPECS = {'camera': ('actuator_drivers.camera_node', 'SPECS'),
              'regulator': ('actuator_drivers.regulator', 'SPECS'),
              'estimator': ('angle_estimator.estimator_node', 'SPECS'),
              'controller': ('operator_controller.controller_node', 'SPECS')}


@pytest.mark.node
@pytest.mark.parametrize('dry_run', [False, True], ids=['bench', 'dry_run'])
def test_command_lines_give_each_node_the_intended_values(dry_run, tmp_path):
    """Each command line's --ros-args (files, then -p) reach the node as rcl parses them.

    Every value is accepted by the node's own ParamSpecs, and a camera index stays the
    string parameter `device` ('-p device:=0' is an integer).
    """
    import importlib

    import rclpy
    from actuator_ros_utils.parameters import declare_parameters
    calibration = tmp_path / 'calibration.yaml'
    calibration.write_text('/**:\n  ros__parameters:\n    straight_length_px: 150.0\n')
    specs = bench_nodes(dry_run, video='/tmp/it\'s.avi', reference_rad=1.0,
                        frame_rate_hz=2.0, estimator_params=str(calibration))
    for spec in specs:
        argv = spec.argv(resolve_executable, package_config)
        module, name = NODE_SPECS[spec.name]
        context = rclpy.Context()
        rclpy.init(args=['node', *argv[1:]], context=context)
        try:
            node = rclpy.create_node('unnamed', context=context)
            assert node.get_name() == spec.name                  # -r __node:=<name>
            values = declare_parameters(node, getattr(importlib.import_module(module), name))
            node.destroy_node()
        finally:
            rclpy.try_shutdown(context=context)
        for key, value in spec.overrides.items():
            assert values[key] == value and type(values[key]) is type(value), key
        if spec.name == 'estimator':
            assert values['straight_length_px'] == 150.0     # the calibration file applies
    assert specs[0].overrides['device'] == ("/tmp/it's.avi" if dry_run else '0')


def test_a_dry_run_needs_a_video():
    with pytest.raises(ValueError, match='video'):
        bench_nodes(dry_run=True)


def test_rehearsal_png_folder_and_truth_csv(tmp_path):
    truth = write_rehearsal_video(tmp_path / 'frames', angles_rad=(0.0, 1.0), hold_frames=2)
    assert truth == [0.0, 0.0, 1.0, 1.0]
    assert sorted(p.name for p in (tmp_path / 'frames').iterdir())[0] == 'frame_0000.png'
    with open(tmp_path / 'frames.csv', newline='') as stream:
        rows = list(csv.DictReader(stream))
    assert [float(r['angle_rad']) for r in rows] == truth


def plateaus(values):
    """Collapse runs of equal values to one value each: [0, 0, 1, 1, 0] -> [0, 1, 0]."""
    return [v for i, v in enumerate(values) if i == 0 or v != values[i - 1]]


def in_cyclic_order(seen, cycle):
    """Tell whether `seen` is a contiguous stretch of `cycle` repeated (a looping video)."""
    return any(all(seen[i] == cycle[(k + i) % len(cycle)] for i in range(len(seen)))
               for k in range(len(cycle)))


@pytest.mark.process
def test_experiment_dry_run_rehearses_the_bench_graph(tmp_path):
    """`experiment --dry-run` runs the bench graph on a video and records it.

    Camera (the runner's rehearsal video, 10 Hz), estimator, controller and the dry-run
    regulator in a namespace and a domain of their own, recorded, with metrics on the
    estimate and a plot; every estimated angle is one of the video's known angles, in the
    video's order; what the regulator sent stays in [0, 60 kPa] and its last message,
    after the run stopped, is 0 Pa.
    """
    from actuator_bags.bag_reader import bag_summary, decoded_messages
    result = subprocess.run(
        [resolve_executable('actuator_bringup', 'experiment'), '--dry-run', '--duration', '2',
         '--namespace', 'rig', '--image-decimation', '5', '--out', str(tmp_path)],
        capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    domain = re.search(r'ROS domain (\d+) \(free on this host', result.stdout)
    assert domain and domain.group(1) != os.environ['ROS_DOMAIN_ID'], result.stdout
    bag = tmp_path / 'paper_dry_run'
    counts = {t.name: t.count for t in bag_summary(bag).topics}
    assert not [t for t in counts if '/plant/' in t], counts           # no simulator
    assert all(t.startswith('/rig/') for t in counts), counts
    for name in ('paper_dry_run.csv', 'paper_dry_run.png', 'run/rehearsal.avi',
                 'run/regulator.log', 'run/camera.log'):
        assert (bag / name).is_file(), name
    metrics = json.loads((bag / 'metrics.json').read_text())['paper_dry_run']
    assert metrics['signals'] == {'angle': 'actuator/angle', 'pressure': 'actuator/pressure_cmd'}
    assert metrics['mode'] == 'dry run' and metrics['peak_pressure_pa'] <= 60e3

    with open(bag / 'run' / 'rehearsal.avi.csv', newline='') as stream:
        truth = [float(row['angle_rad']) for row in csv.DictReader(stream)]
    assert len(truth) >= 20                                              # a few seconds at 10 Hz
    known = sorted(set(truth))

    def values(topic):
        return [m.data for _t, _s, m in decoded_messages(bag, topics={f'/rig/{topic}'})]
    estimates = values(ANGLE)
    assert len(estimates) >= 20, len(estimates)
    nearest = [min(known, key=lambda a, e=e: abs(a - e)) for e in estimates]
    errors = [abs(e - a) for e, a in zip(estimates, nearest)]
    print(f'dry run: {len(estimates)} angles, largest error {max(errors):.4f} rad')
    assert max(errors) < ANGLE_TOLERANCE_RAD
    assert metrics['rehearsal']['largest_error_rad'] == pytest.approx(max(errors), abs=1e-12)
    seen = plateaus(nearest)
    assert len(seen) >= 2 and in_cyclic_order(seen, plateaus(truth)), (seen, plateaus(truth))

    sent = values(PRESSURE_OUT)
    print(f'dry run: pressure_out {min(sent):.0f}..{max(sent):.0f} Pa, last {sent[-1]:.0f} Pa')
    assert sent and all(0.0 <= p <= 60e3 for p in sent)
    assert max(sent) > 0.0 and sent[-1] == 0.0                           # it did command
    assert 'shut down: 0 Pa sent' in (bag / 'run' / 'regulator.log').read_text()

    frames = [m for _t, _s, m in decoded_messages(bag, topics={f'/rig/{IMAGE}'})]
    assert len(frames) >= 2 and counts[f'/rig/{IMAGE}'] == len(frames)
    frame = frames[-1]
    assert frame.encoding == 'bgr8' and (frame.width, frame.height) == (640, 480)
    assert frame.header.frame_id == 'camera_optical_frame'
    stamps = [f.header.stamp.sec + 1e-9 * f.header.stamp.nanosec for f in frames]
    assert stamps == sorted(stamps) and abs(stamps[-1] - time.time()) < 120.0
    # Every 5th frame: the camera stamps at capture, 0.1 s apart, so the recorded ones are
    # 0.5 s apart or more (a lost frame only widens a gap). Counting them against the
    # estimates instead depends on when the estimator came up (CI, loaded: 12 frames and
    # 23 estimates, the estimator's first frames later than the recorder's).
    # A loaded machine can capture one frame up to a period late and the next on time.
    gaps = [later - earlier for earlier, later in zip(stamps, stamps[1:])]
    assert min(gaps) >= 4.0 * 0.1, gaps
    assert sorted(gaps)[len(gaps) // 2] >= 4.9 * 0.1, gaps   # the median: every 5th frame
