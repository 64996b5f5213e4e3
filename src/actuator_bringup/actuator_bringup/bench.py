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

"""The bench graph: camera, estimator, controller and regulator instead of the plant.

One description of which executables the bench runs with which installed
parameter files and overrides, used by launch/bench.launch.py and meant for
the experiment runner's bench and dry-run modes (`bench_nodes`). Pure: no
rclpy, no launch.

- bench: `camera` on a real device, `regulator` with the `serial` backend.
- dry run: `camera` replays a video file (looping), `regulator` with the
  `dry_run` backend: the whole bench graph without hardware.

In both, the controller's sample period is the camera's frame period (the
controller steps once per angle, one angle per frame), and below 10 Hz the
controller's angle watchdog and the regulator's command timeout grow to
five frame periods, so that a slow camera does not trip them between frames.

`write_rehearsal_video` makes a dry run's video from plant_sim renders with
known angles (and a CSV of the truth beside it):

    ros2 run actuator_bringup bench_video rehearsal.avi --rate 10
"""

import argparse
import csv
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Sequence, Tuple

from actuator_ros_utils import topics

#: Executable that records the bench's topics.
RECORDER = ('actuator_bags', 'record')
#: What a bench run records: the contract topics a bench has, and what the regulator sent.
BENCH_TOPICS = (topics.IMAGE, topics.ANGLE, topics.PRESSURE_CMD, topics.ANGLE_REF,
                topics.PRESSURE_OUT, topics.PRESSURE_MEASURED)
#: Default staircase of a rehearsal video [rad]: up to the paper's 3 rad step and back.
REHEARSAL_ANGLES_RAD = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 2.0, 1.0, -0.5)
#: The shipped timeouts (operator_controller's watchdog_timeout_s, regulator.yaml's
#: command_timeout_s) [s], five periods of the 10 Hz camera, and how many frame periods
#: they span at lower rates.
TIMEOUT_S = 0.5
TIMEOUT_PERIODS = 5
#: The regulator's longest command timeout (its parameter range) [s]: sets the slowest camera.
MAX_TIMEOUT_S = 10.0


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph: executable, node name, installed params files, overrides.

    `config` lists (package, file name) of files under <package share>/config,
    applied in order, then the user's `params_files` (paths, e.g. the
    estimator's calibration), then `overrides` ({parameter: value}).
    """

    package: str
    executable: str
    name: str
    config: Tuple[Tuple[str, str], ...] = ()
    overrides: Dict[str, object] = field(default_factory=dict)
    params_files: Tuple[str, ...] = ()

    def argv(self, resolve_executable, config_path, extra_params_files=()) -> list:
        """Return the command line `ros2 run` would run: exe --ros-args --params-file ... -p k:=v.

        Order (later wins): installed config files, the caller's
        `extra_params_files` (the experiment runner's scenario overrides),
        the spec's own `params_files`, the `-p` overrides.
        """
        args = [resolve_executable(self.package, self.executable), '--ros-args',
                '-r', f'__node:={self.name}']
        for package, filename in self.config:
            args += ['--params-file', str(config_path(package, filename))]
        for path in (*extra_params_files, *self.params_files):
            args += ['--params-file', str(path)]
        for key, value in self.overrides.items():
            args += ['-p', f'{key}:={_yaml_value(value)}']
        return args


def _yaml_value(value) -> str:
    """Format a `-p name:=value` value that rcl reads back as the same type.

    rcl parses the value as YAML: a bare `0` is an integer, so strings are
    always single-quoted (YAML doubles a quote inside), which rcl keeps as a
    string (a camera index '0' stays the string parameter `device`).
    """
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return str(value)


def frame_timeouts_s(frame_rate_hz: float) -> float:
    """Return the controller watchdog and regulator command timeout for a camera rate [s].

    TIMEOUT_S (five periods of the 10 Hz camera) at 10 Hz and faster,
    TIMEOUT_PERIODS frame periods below; ValueError for a camera so slow that
    this exceeds the regulator's longest timeout (MAX_TIMEOUT_S).
    """
    if not (math.isfinite(frame_rate_hz) and frame_rate_hz > 0):
        raise ValueError(f'frame_rate_hz must be > 0, got {frame_rate_hz!r}')
    timeout_s = max(TIMEOUT_S, TIMEOUT_PERIODS / frame_rate_hz)
    if timeout_s > MAX_TIMEOUT_S:
        raise ValueError(f'frame_rate_hz {frame_rate_hz:g} is too slow: the controller and '
                         f'the regulator would wait {timeout_s:g} s for the next frame '
                         f'(at most {MAX_TIMEOUT_S:g} s); use at least '
                         f'{TIMEOUT_PERIODS / MAX_TIMEOUT_S:g} Hz')
    return timeout_s


def bench_nodes(dry_run: bool, device: str = '0', video: str = '', port: str = '/dev/ttyACM0',
                reference_rad: float = 0.0, controller_config: str = 'operator.yaml',
                frame_rate_hz: float = 10.0, estimator_params: str = '') -> Tuple[NodeSpec, ...]:
    """List the four nodes of the bench (or of its dry run); ValueError: a dry run lacks a video.

    device: the camera of the bench; video: the recording a dry run replays;
    port: the microcontroller's serial port; reference_rad: the controller's
    reference until actuator/angle_ref says otherwise; frame_rate_hz: the
    camera (or replay) rate, which also sets the controller's sample period
    (1 / frame_rate_hz) and, below 10 Hz, its watchdog and the regulator's
    command timeout (frame_timeouts_s); estimator_params: a parameter file
    applied after estimator.yaml (the camera calibration from
    `ros2 run angle_estimator calibrate`).
    """
    if dry_run and not video:
        raise ValueError('a dry run replays a video: give its path (video:=FILE)')
    timeout_s = frame_timeouts_s(frame_rate_hz)
    camera = {'device': video, 'loop': True} if dry_run else {'device': device}
    regulator = {'backend': 'dry_run'} if dry_run else {'backend': 'serial', 'port': port}
    controller = {'reference': float(reference_rad), 'sample_period_s': 1.0 / frame_rate_hz}
    if timeout_s > TIMEOUT_S:  # else the shipped files' values stand
        regulator['command_timeout_s'] = timeout_s
        controller['watchdog_timeout_s'] = timeout_s
    return (
        NodeSpec('actuator_drivers', 'camera', 'camera', (('actuator_drivers', 'camera.yaml'),),
                 dict(camera, frame_rate_hz=float(frame_rate_hz))),
        NodeSpec('angle_estimator', 'estimator', 'estimator',
                 (('angle_estimator', 'estimator.yaml'),),
                 params_files=(str(estimator_params),) if estimator_params else ()),
        NodeSpec('operator_controller', 'controller', 'controller',
                 (('operator_controller', controller_config),), controller),
        NodeSpec('actuator_drivers', 'regulator', 'regulator',
                 (('actuator_drivers', 'regulator.yaml'),), regulator),
    )


def write_rehearsal_video(path, angles_rad: Sequence[float] = REHEARSAL_ANGLES_RAD,
                          hold_frames: int = 10, rate_hz: float = 10.0, camera=None,
                          length_m: float = None) -> list:
    """Write plant_sim renders of `angles_rad` (each held `hold_frames` frames); the truth.

    `path` ending in .avi: MJPG video (OpenCV's own writer); any other path:
    a folder of PNG frames (frame_0000.png ...). A CSV `<path>.csv` gets
    `frame,angle_rad`. Returns the true angle of every frame [rad].
    """
    import cv2
    from actuator_model import TABLE1
    from plant_sim.camera import CameraParameters, CameraRenderer

    camera = camera or CameraParameters(encoding='bgr8')
    if camera.encoding != 'bgr8':
        raise ValueError('OpenCV writes BGR frames: use CameraParameters(encoding="bgr8")')
    renderer = CameraRenderer(camera, TABLE1.length_m if length_m is None else length_m)
    truth = [float(a) for a in angles_rad for _ in range(hold_frames)]
    path = Path(path)
    if path.suffix.lower() == '.avi':
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'MJPG'), rate_hz,
                                 (camera.width_px, camera.height_px))
        if not writer.isOpened():
            raise OSError(f'OpenCV cannot write an MJPG video to {path}')
        try:
            for angle in truth:
                writer.write(renderer.render(angle).image)
        finally:
            writer.release()
    else:
        path.mkdir(parents=True, exist_ok=True)
        for index, angle in enumerate(truth):
            if not cv2.imwrite(str(path / f'frame_{index:04d}.png'), renderer.render(angle).image):
                raise OSError(f'cannot write {path / f"frame_{index:04d}.png"}')
    with open(f'{path}.csv', 'w', newline='', encoding='utf-8') as stream:
        out = csv.writer(stream)
        out.writerow(['frame', 'angle_rad'])
        out.writerows(enumerate(truth))
    return truth


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog='ros2 run actuator_bringup bench_video',
        description='Write a rehearsal video of plant_sim renders with known angles for the '
                    'bench dry run (ros2 run actuator_bringup experiment --dry-run --video FILE, '
                    'or ros2 launch actuator_bringup bench.launch.py dry_run:=true '
                    'video:=FILE).')
    parser.add_argument('output', help='FILE.avi (MJPG) or a folder for PNG frames')
    parser.add_argument('--angles', type=float, nargs='+', default=list(REHEARSAL_ANGLES_RAD),
                        help='angles to show, in rad (default: a staircase to 3 rad and back)')
    parser.add_argument('--hold', type=int, default=10, help='frames per angle (default 10)')
    parser.add_argument('--rate', type=float, default=10.0, help='frame rate of the video [Hz]')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.hold < 1 or not args.rate > 0:
        parser.error('--hold must be >= 1 and --rate > 0')
    try:
        truth = write_rehearsal_video(args.output, args.angles, args.hold, args.rate)
    except (OSError, ValueError) as exc:
        print(f'bench: {exc}', file=sys.stderr)
        return 1
    print(f'bench: {len(truth)} frames -> {args.output} (truth in {args.output}.csv)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
