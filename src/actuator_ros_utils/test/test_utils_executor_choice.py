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

"""Check executor_choice: the executor of a node process.

run_node's processes are in test_utils_node_main.py.
"""

import pytest

from actuator_ros_utils import executor_choice


@pytest.mark.parametrize('environ, choice', [
    ({}, 'events'), ({'ACTUATOR_ROS_EXECUTOR': ''}, 'events'),
    ({'ACTUATOR_ROS_EXECUTOR': 'events'}, 'events'),
    ({'ACTUATOR_ROS_EXECUTOR': 'single'}, 'single'),
])
def test_executor_choice(environ, choice):
    assert executor_choice.executor_choice(environ) == choice


@pytest.mark.parametrize('value', ['multi', 'Events', ' single'])
def test_an_unknown_executor_names_the_choices(value):
    with pytest.raises(ValueError, match=r"ACTUATOR_ROS_EXECUTOR=.* is not one of: events, "
                                         r"single"):
        executor_choice.executor_choice({'ACTUATOR_ROS_EXECUTOR': value})


@pytest.mark.process
def test_make_executor(ros_context):
    from rclpy.executors import SingleThreadedExecutor
    context, _executor, _spin = ros_context
    single = executor_choice.make_executor('single', context)
    events = executor_choice.make_executor('events', context)
    try:
        assert type(single) is SingleThreadedExecutor
        assert not isinstance(events, SingleThreadedExecutor)  # rclpy's C++ EventsExecutor
        assert type(events).__name__ == 'EventsExecutor'
    finally:
        single.shutdown()
        events.shutdown()
