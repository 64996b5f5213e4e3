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

"""The experiment on a real Jazzy install: `ros2 launch actuator_bringup experiment.launch.py`.

Starts the same executables with the same parameter files as
`ros2 run actuator_bringup experiment` (plant_sim/config/plant.yaml,
angle_estimator/config/estimator.yaml, the scenario's operator_controller
config file, then the scenario's overrides), with the shipped Fast DDS
profile, and records into a bag unless record:=false. The reference is the
controller's `reference` parameter (the scenario's reference_rad), so the
step starts as soon as the controller sees its first angle.

Arguments: scenario:=paper|paper_sim|paper_experiment|baseline_pi (or a YAML
path of a step scenario; a staircase or a ramp is refused: it needs the
runner, which publishes the reference over time), namespace:=<ns> (every
node and the recorder; the shipped parameter files are keyed `/**` and apply
in any namespace), record:=true|false, bag:=<directory to create>,
composed:=true|false (estimator and controller in one process: `ros2 run
actuator_bringup estimator_controller`). The domain is the shell's
ROS_DOMAIN_ID (the experiment runner picks a free one by itself).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from actuator_ros_utils.topics import CONTRACT_TOPICS


def _share_config(package, filename):
    return PathJoinSubstitution([FindPackageShare(package), 'config', filename])


def _nodes(context):
    from actuator_bringup.scenario import load_scenario
    scenario = load_scenario(LaunchConfiguration('scenario').perform(context))
    if scenario.kind != 'step':
        # A parameter holds one value: a staircase or a ramp needs a publisher over time.
        raise RuntimeError(f'scenario {scenario.name} is a {scenario.kind}: the launch file can '
                           'only hold a step (the controller\'s reference parameter); run it '
                           'with `ros2 run actuator_bringup experiment --scenario '
                           f'{scenario.name}`')
    namespace = LaunchConfiguration('namespace')
    controller_params = [dict(scenario.controller, reference=scenario.reference_rad)]
    if scenario.controller_config:
        controller_params.insert(0, _share_config('operator_controller',
                                                  scenario.controller_config))
    plant = Node(package='plant_sim', executable='plant', name='plant', namespace=namespace,
                 output='screen',
                 parameters=[_share_config('plant_sim', 'plant.yaml'), scenario.plant])
    estimator_params = [_share_config('angle_estimator', 'estimator.yaml'), scenario.estimator]
    if LaunchConfiguration('composed').perform(context).lower() in ('true', '1', 'yes'):
        # One process, both nodes (named estimator and controller by the executable): no
        # name= here, which would rename both; each node takes its own names from the files.
        return [plant, Node(package='actuator_bringup', executable='estimator_controller',
                            namespace=namespace, output='screen',
                            parameters=[*estimator_params, *controller_params])]
    return [
        plant,
        Node(package='angle_estimator', executable='estimator', name='estimator',
             namespace=namespace, output='screen', parameters=estimator_params),
        Node(package='operator_controller', executable='controller', name='controller',
             namespace=namespace, output='screen', parameters=controller_params),
    ]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value='paper',
                              description='scenario name (config/scenario_<name>.yaml) or path'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of every node and of the recorder '
                                          '(e.g. arm1); empty: the root namespace'),
        DeclareLaunchArgument('composed', default_value='false',
                              description='true: estimator and controller in one process '
                                          '(actuator_bringup estimator_controller, the angle '
                                          'handed over without a middleware hop)'),
        DeclareLaunchArgument('record', default_value='true', description='record a bag'),
        DeclareLaunchArgument('bag', default_value='experiment_bag',
                              description='bag directory to create (never overwritten)'),
        SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE',
                               _share_config('actuator_bringup', 'fastdds_shm.xml')),
        OpaqueFunction(function=_nodes),
        Node(package='actuator_bags', executable='record', name='recorder',
             namespace=LaunchConfiguration('namespace'), output='screen',
             arguments=list(CONTRACT_TOPICS) + ['-o', LaunchConfiguration('bag')],
             condition=IfCondition(LaunchConfiguration('record'))),
    ])
