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

"""What one experiment run starts, and what the runner waits for and checks (no rclpy).

Two graphs share one runner (experiment.py), one recording, one analysis:

- **simulation** (`sim_graph`): the recorder, `plant_sim plant` (the true
  actuator and its camera), `angle_estimator estimator` and
  `operator_controller controller`;
- **bench** (`bench_graph`, `--bench` / `--dry-run`): the recorder and the
  four nodes of `actuator_bringup.bench.bench_nodes` (camera, estimator,
  controller, regulator driver), the same description that
  launch/bench.launch.py starts; the dry run replays a video through the
  `dry_run` regulator backend.

Every node gets its package's installed parameter file, then a file written
from the scenario's overrides (later files win), then the namespace. In both
graphs the controller's sample period is the camera's frame period.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from actuator_bringup.bench import BENCH_TOPICS, RECORDER, bench_nodes
from actuator_bringup.scenario import (package_config, parameter_file_text, parameters_in_file,
                                       plant_values)
from actuator_ros_utils import topics

SIM, BENCH, DRY_RUN = 'simulation', 'bench', 'dry run'
#: The runner's own node (publishes the reference).
RUNNER_NODE = 'experiment_runner'
#: Who publishes each topic of a simulated run: exactly one publisher each.
SIM_PUBLISHERS = {topics.IMAGE: 'plant', topics.ANGLE: 'estimator',
                  topics.PRESSURE_CMD: 'controller', topics.ANGLE_REF: RUNNER_NODE,
                  topics.ANGLE_TRUE: 'plant', topics.PRESSURE_TRUE: 'plant'}
#: ... and of a bench run.
BENCH_PUBLISHERS = {topics.IMAGE: 'camera', topics.ANGLE: 'estimator',
                    topics.PRESSURE_CMD: 'controller', topics.ANGLE_REF: RUNNER_NODE,
                    topics.PRESSURE_OUT: 'regulator', topics.PRESSURE_MEASURED: 'regulator'}


@dataclass(frozen=True)
class BenchOptions:
    """The bench's hardware (or the dry run's video), as bench_nodes takes it."""

    dry_run: bool
    device: str = '0'
    video: str = ''
    port: str = '/dev/ttyACM0'
    frame_rate_hz: float = 10.0
    estimator_params: str = ''


@dataclass(frozen=True)
class Graph:
    """One run: its processes and what the runner judges it by.

    nodes: name -> argv, all started together with the recorder.
    stop_stages: node names stopped stage after stage (each stage together),
      the recorder after the last, so that it records what the nodes send
      when they stop.
    recorded: topics the recorder records; awaited: those it must have
      subscribed before the step (a topic recorded "when present" is not).
    received: topics whose messages must reach the runner before the step
      (the loop is closed).
    publishers: topic -> the one node that publishes it (cross-talk check).
    watched: nodes that must report on /diagnostics, and not ERROR, before
      the step and during the run (the hardware drivers; the plant).
    commanded: nodes that apply the pressure: their /diagnostics must count
      commands received (`commands` > 0) before the step.
    controlling: nodes that run the control loop: their /diagnostics must say it runs
      (commands applied, the first command no longer held) before the time at rest
      that precedes the step, and all through it.
    """

    mode: str
    nodes: dict
    stop_stages: tuple
    recorder: list
    recorded: tuple
    awaited: tuple
    received: tuple
    publishers: dict
    watched: tuple = ()
    commanded: tuple = ()
    controlling: tuple = ()


#: The process of `--composed` runs: estimator and controller in one (its nodes keep their names).
COMPOSED = 'estimator_controller'


def compose(commands: dict) -> dict:
    """Merge the estimator's and controller's argv into one COMPOSED process in the commands.

    Each argv is [executable, '--ros-args', ...]; the merged one is
    actuator_bringup's estimator_controller with the estimator's ROS
    arguments, then the controller's (its files after the estimator's: the
    two nodes declare no name in common, so the order only matters within
    one node's files), without their `-r __node:=` (the executable names its
    two nodes estimator and controller itself). Insertion order is kept,
    COMPOSED where the estimator was.
    """
    from actuator_bringup.executables import resolve_executable
    estimator, controller = commands['estimator'], commands['controller']
    assert estimator[1] == controller[1] == '--ros-args', (estimator, controller)
    merged = [resolve_executable('actuator_bringup', COMPOSED), '--ros-args',
              *_without_node_name(estimator[2:]), *_without_node_name(controller[2:])]
    out = {}
    for name, argv in commands.items():
        if name == 'estimator':
            out[COMPOSED] = merged
        elif name != 'controller':
            out[name] = argv
    return out


def _without_node_name(ros_args: list) -> list:
    """ROS arguments without `-r __node:=NAME`: in one process it would rename every node."""
    out, i = [], 0
    while i < len(ros_args):
        if ros_args[i] in ('-r', '--remap') and i + 1 < len(ros_args) \
                and ros_args[i + 1].startswith(('__node:=', '__name:=')):
            i += 2
            continue
        out.append(ros_args[i])
        i += 1
    return out


def composed_stages(stages: tuple) -> tuple:
    """stop_stages with estimator and controller replaced by the COMPOSED process."""
    out = []
    for stage in stages:
        names = []
        for name in stage:
            name = COMPOSED if name in ('estimator', 'controller') else name
            if name not in names:
                names.append(name)
        out.append(tuple(names))
    return tuple(out)


def namespace_args(namespace: str) -> list:
    """ROS arguments that put a node into `namespace` ('' = the root namespace)."""
    return ['-r', f'__ns:={namespace}'] if namespace else []


def record_command(recorded, bag_dir: Path, storage: str, namespace: str = '',
                   images: bool = True, image_decimation: int = 1) -> list:
    """Return the recorder's argv: the topics, into bag_dir, in the namespace."""
    from actuator_bringup.executables import resolve_executable
    command = [resolve_executable(*RECORDER), *recorded, '-o', bag_dir, '--storage', storage]
    if not images:
        command.append('--exclude-images')
    elif image_decimation > 1:
        command += ['--image-decimation', str(image_decimation)]
    return command + (['--ros-args', *namespace_args(namespace)] if namespace else [])


def _override_file(tmp: Path, scenario, node: str, values: dict) -> Path:
    path = tmp / f'{node}_scenario.yaml'
    path.write_text(parameter_file_text('/**', values,
                                        f'scenario {scenario.name}: {node} overrides'))
    return path


def plant_camera_rate_hz(scenario) -> float:
    """Return the simulated camera's rate: the scenario's camera_rate_hz, else plant.yaml's."""
    return float(plant_values(scenario)['camera_rate_hz'])


def node_commands(scenario, tmp: Path, namespace: str = '', composed: bool = False) -> dict:
    """Node name -> argv (executable, --ros-args, --params-file ...) of the simulation's nodes.

    Each node gets its package's shipped parameter file (plant_sim's
    plant.yaml, angle_estimator's estimator.yaml, the scenario's
    operator_controller file), then a file written into `tmp` from the
    scenario's overrides: later files win, as with `--params-file a
    --params-file b`. The shipped files are keyed `/**`, so they apply in any
    namespace. The controller's sample period is the plant camera's period
    unless the scenario sets sample_period_s itself. composed: estimator and
    controller as one process (`compose`).
    """
    from actuator_bringup.executables import resolve_executable
    controller = {'sample_period_s': 1.0 / plant_camera_rate_hz(scenario), **scenario.controller}
    overrides = {node: _override_file(tmp, scenario, node, values)
                 for node, values in (('plant', scenario.plant),
                                      ('estimator', scenario.estimator),
                                      ('controller', controller))}
    shipped = {'plant': [package_config('plant_sim', 'plant.yaml')],
               'estimator': [package_config('angle_estimator', 'estimator.yaml')],
               'controller': ([package_config('operator_controller', scenario.controller_config)]
                              if scenario.controller_config else [])}
    executables = {'plant': ('plant_sim', 'plant'), 'estimator': ('angle_estimator', 'estimator'),
                   'controller': ('operator_controller', 'controller')}
    commands = {}
    for node, (package, executable) in executables.items():
        files = [*shipped[node], overrides[node]]
        commands[node] = ([resolve_executable(package, executable), '--ros-args']
                          + [arg for f in files for arg in ('--params-file', f)])
    if composed:
        commands = compose(commands)
    return {node: argv + namespace_args(namespace) for node, argv in commands.items()}


def sim_record_command(scenario, bag_dir: Path, storage: str = 'mcap',
                       namespace: str = '') -> list:
    """Return the simulation's recorder: the contract topics, images as the scenario says."""
    return record_command(topics.CONTRACT_TOPICS, bag_dir, storage, namespace,
                          scenario.record_images, scenario.image_decimation)


def sim_graph(scenario, tmp: Path, bag_dir: Path, storage: str = 'mcap',
              namespace: str = '', composed: bool = False) -> Graph:
    recorded = topics.CONTRACT_TOPICS
    stages = (('plant', 'estimator', 'controller'),)
    return Graph(
        mode=SIM, nodes=node_commands(scenario, tmp, namespace, composed),
        stop_stages=composed_stages(stages) if composed else stages,
        recorder=sim_record_command(scenario, bag_dir, storage, namespace),
        recorded=recorded, awaited=_awaited(recorded, scenario.record_images),
        received=(topics.ANGLE, topics.PRESSURE_CMD), publishers=dict(SIM_PUBLISHERS),
        watched=('plant',), commanded=('plant',), controlling=('controller',))


def bench_commands(scenario, tmp: Path, bench: BenchOptions, namespace: str = '',
                   composed: bool = False) -> dict:
    """Node name -> argv of the bench's nodes: bench_nodes, plus the scenario's overrides.

    The controller's reference parameter stays 0: the step is the runner's
    first message on actuator/angle_ref, as in simulation. The scenario's
    estimator and controller overrides come after the installed files and
    before the calibration file and bench_nodes' own values (sample period,
    device, backend); its plant section has no meaning on a bench.
    """
    from actuator_bringup.executables import resolve_executable
    specs = bench_nodes(dry_run=bench.dry_run, device=bench.device, video=bench.video,
                        port=bench.port, reference_rad=0.0,
                        controller_config=scenario.controller_config or 'operator.yaml',
                        frame_rate_hz=bench.frame_rate_hz,
                        estimator_params=bench.estimator_params)
    extra = {'estimator': scenario.estimator, 'controller': scenario.controller}
    commands = {}
    for spec in specs:
        files = ([_override_file(tmp, scenario, spec.name, extra[spec.name])]
                 if extra.get(spec.name) else [])
        commands[spec.name] = spec.argv(resolve_executable, package_config, files)
    if composed:
        commands = compose(commands)
    return {node: argv + namespace_args(namespace) for node, argv in commands.items()}


def bench_graph(scenario, tmp: Path, bag_dir: Path, bench: BenchOptions,
                storage: str = 'mcap', namespace: str = '', composed: bool = False) -> Graph:
    recorded = BENCH_TOPICS
    # The controller sends 0 Pa when it stops; the regulator, which applies the
    # pressure, stops after it (and falls to 0 Pa itself), the recorder last.
    stages = (('camera', 'estimator', 'controller'), ('regulator',))
    return Graph(
        mode=DRY_RUN if bench.dry_run else BENCH,
        nodes=bench_commands(scenario, tmp, bench, namespace, composed),
        stop_stages=composed_stages(stages) if composed else stages,
        recorder=record_command(recorded, bag_dir, storage, namespace, scenario.record_images,
                                scenario.image_decimation),
        recorded=recorded,
        awaited=_awaited([t for t in recorded if t != topics.PRESSURE_MEASURED],
                         scenario.record_images),
        received=(topics.ANGLE, topics.PRESSURE_CMD, topics.PRESSURE_OUT),
        publishers=dict(BENCH_PUBLISHERS), watched=('camera', 'regulator'),
        controlling=('controller',))


def not_ready(graph: Graph, driver) -> list:
    """List what keeps the run from starting, one line each ([] = ready).

    driver: the runner's node (runner_node.RunnerNode) or anything with its
    received, reference_matched(), recorder_has(), unreported(), faults(),
    reported_number() and loop_running().
    """
    lines = []
    silent = [t for t, n in driver.received.items() if n == 0]
    if silent:
        lines.append(f'no message yet on {", ".join(silent)}')
    if not driver.reference_matched():
        lines.append(f'{topics.ANGLE_REF}: not every subscriber matched yet')
    missing = [t for t in graph.awaited if not driver.recorder_has(t)]
    if missing:
        lines.append(f'not recorded yet: {", ".join(missing)}')
    if driver.unreported():
        lines.append(f'not reporting on /diagnostics: {", ".join(driver.unreported())}')
    if driver.faults():
        lines.append(f'reporting ERROR: {"; ".join(driver.faults())}')
    uncommanded = [n for n in graph.commanded if not driver.reported_number(n, 'commands') > 0]
    if uncommanded:
        lines.append(f'no command has reached {", ".join(uncommanded)} yet (its /diagnostics)')
    idle = [n for n in graph.controlling if not driver.loop_running(n)]
    if idle:
        lines.append(f'control loop of {", ".join(idle)} not running yet (commands not '
                     'applied, or its first command still held; its /diagnostics)')
    return lines


def _awaited(recorded, images: bool) -> tuple:
    return tuple(t for t in recorded if t != topics.IMAGE or images)


class BenchOptionError(ValueError):
    """A bench option is missing, misplaced or names a file that does not exist."""


def video_rate_hz(video: str):
    """Return the frame rate a video file declares (OpenCV), or None (a folder, or none)."""
    path = Path(video)
    if not path.is_file():
        return None
    import cv2
    capture = cv2.VideoCapture(str(path))
    try:
        rate = float(capture.get(cv2.CAP_PROP_FPS)) if capture.isOpened() else 0.0
    finally:
        capture.release()
    return rate if 0.0 < rate < 1e3 else None


def bench_options(bench: bool, dry_run: bool, device=None, port=None, video=None,
                  frame_rate_hz=None, estimator_params=None) -> BenchOptions | None:
    """Turn the experiment runner's bench options into BenchOptions (None: a simulated run).

    Defaults come from the installed driver files (camera.yaml's device and
    frame rate, regulator.yaml's port); a dry run's video file sets the
    frame rate by its own when --frame-rate is not given. BenchOptionError
    names what is wrong.
    """
    given = {'--device': device, '--port': port, '--video': video,
             '--frame-rate': frame_rate_hz, '--estimator-params': estimator_params}
    if not (bench or dry_run):
        misplaced = [flag for flag, value in given.items() if value is not None]
        if misplaced:
            raise BenchOptionError(f'{", ".join(misplaced)}: only with --bench or --dry-run '
                                   "(in simulation the scenario's plant section sets the "
                                   'camera)')
        return None
    if dry_run and (device is not None or port is not None):
        raise BenchOptionError('--device and --port drive hardware: a dry run replays --video '
                               "and uses the regulator's dry_run backend")
    if not dry_run and video is not None:
        raise BenchOptionError('--video is what a dry run replays (--dry-run); the bench '
                               'camera is --device (a recording also works there)')
    for flag, path in (('--video', video), ('--estimator-params', estimator_params)):
        if path is not None and not Path(path).exists():
            raise BenchOptionError(f'{flag} {path}: no such file')
    camera = parameters_in_file(package_config('actuator_drivers', 'camera.yaml'), 'camera')
    regulator = parameters_in_file(package_config('actuator_drivers', 'regulator.yaml'),
                                   'regulator')
    rate = frame_rate_hz
    if rate is None:
        rate = (video_rate_hz(video) if video else None) or float(camera['frame_rate_hz'])
    from actuator_bringup.bench import frame_timeouts_s
    try:
        frame_timeouts_s(rate)
    except ValueError as exc:
        raise BenchOptionError(f'--frame-rate: {exc}') from exc
    return BenchOptions(
        dry_run=dry_run, device=str(camera['device'] if device is None else device),
        video=str(Path(video).resolve()) if video else '',
        port=str(regulator['port'] if port is None else port), frame_rate_hz=float(rate),
        estimator_params=str(Path(estimator_params).resolve()) if estimator_params else '')
