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

"""The bench on a real Jazzy install: `ros2 launch actuator_bringup bench.launch.py`.

Starts the camera, the estimator, the controller and the regulator driver
instead of the simulated plant, with the installed parameter files
(actuator_drivers/config/camera.yaml and regulator.yaml,
angle_estimator/config/estimator.yaml, operator_controller/config/<controller>)
and the shipped Fast DDS profile; records a bag unless record:=false. Which
nodes with which files and overrides: actuator_bringup.bench.bench_nodes,
the one description the experiment runner uses too.

Arguments:
  dry_run:=false|true   true: replay `video` (looping) and the dry_run regulator
                        backend, so the whole graph runs without hardware
  video:=FILE           the recording a dry run replays (make one with
                        `ros2 run actuator_bringup bench_video rehearsal.avi`)
  device:=0             the bench camera (index, /dev/video* or /dev/v4l/by-id/...)
  port:=/dev/ttyACM0    the regulator microcontroller's serial port
  reference:=0.0        the controller's angle reference [rad] until actuator/angle_ref
  controller:=operator.yaml   operator_controller config file
  estimator_params:=FILE      extra estimator parameters (from `ros2 run angle_estimator
                              calibrate`), applied after estimator.yaml
  frame_rate_hz:=10.0   camera (or replay) rate; also the controller's sample period
  namespace:=NS         namespace of every node and the recorder (default: the root)
  record:=true|false, bag:=<directory to create>

The domain is the shell's ROS_DOMAIN_ID: for a domain of its own, the
recording, metrics and plots, use `ros2 run actuator_bringup experiment
--bench` (or `--dry-run`), which starts the same nodes.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

ARGUMENTS = (
    ('dry_run', 'false', 'true: replay `video` and use the dry_run regulator backend'),
    ('video', '', 'video file (or image folder) a dry run replays'),
    ('device', '0', 'bench camera: index, /dev/video* or /dev/v4l/by-id/... path'),
    ('port', '/dev/ttyACM0', 'serial port of the regulator microcontroller'),
    ('reference', '0.0', 'controller angle reference [rad] until actuator/angle_ref'),
    ('controller', 'operator.yaml', 'operator_controller config file'),
    ('estimator_params', '', 'extra estimator params file (from angle_estimator calibrate)'),
    ('frame_rate_hz', '10.0', 'camera (or replay) frame rate [Hz]; the controller period'),
    ('namespace', '', 'namespace of every node and the recorder'),
    ('record', 'true', 'record a bag'),
    ('bag', 'bench_bag', 'bag directory to create (never overwritten)'),
)


def _share_config(package, filename):
    return PathJoinSubstitution([FindPackageShare(package), 'config', filename])


def _nodes(context):
    from actuator_bringup.bench import bench_nodes

    def arg(name):
        return LaunchConfiguration(name).perform(context)

    specs = bench_nodes(
        dry_run=arg('dry_run').lower() in ('true', '1', 'yes'), device=arg('device'),
        video=arg('video'), port=arg('port'), reference_rad=float(arg('reference')),
        controller_config=arg('controller'), frame_rate_hz=float(arg('frame_rate_hz')),
        estimator_params=arg('estimator_params'))
    nodes = []
    for spec in specs:
        parameters = [_share_config(package, filename) for package, filename in spec.config]
        parameters += list(spec.params_files)
        parameters.append(dict(spec.overrides))
        nodes.append(Node(package=spec.package, executable=spec.executable, name=spec.name,
                          namespace=LaunchConfiguration('namespace'), output='screen',
                          parameters=parameters))
    return nodes


def _recorder(context):
    from actuator_bringup.bench import BENCH_TOPICS, RECORDER
    package, executable = RECORDER
    return [Node(package=package, executable=executable, name='recorder', output='screen',
                 namespace=LaunchConfiguration('namespace'),
                 arguments=list(BENCH_TOPICS) + ['-o', LaunchConfiguration('bag')],
                 condition=IfCondition(LaunchConfiguration('record')))]


def generate_launch_description():
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=description)
          for name, default, description in ARGUMENTS),
        SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE',
                               _share_config('actuator_bringup', 'fastdds_shm.xml')),
        OpaqueFunction(function=_nodes),
        OpaqueFunction(function=_recorder),
    ])
