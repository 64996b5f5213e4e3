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

"""The executor of a node process: rclpy's EventsExecutor, or the single-threaded one.

`ACTUATOR_ROS_EXECUTOR=single` in the environment selects the
SingleThreadedExecutor (to rule the executor out when something behaves
oddly); unset or `events` selects the EventsExecutor (`rclpy.experimental`)
where this rclpy has it. Any other value is refused. docs/latency.md gives
the reasons and the measured difference.
"""

import os

from rclpy.executors import SingleThreadedExecutor

#: Environment variable naming the executor of a node process (EXECUTORS).
EXECUTOR_ENV = 'ACTUATOR_ROS_EXECUTOR'
EXECUTORS = ('events', 'single')


def executor_choice(environ=None) -> str:
    """'events' or 'single' from EXECUTOR_ENV (default 'events'); ValueError names the choices."""
    value = (os.environ if environ is None else environ).get(EXECUTOR_ENV, '') or 'events'
    if value not in EXECUTORS:
        raise ValueError(f'{EXECUTOR_ENV}={value!r} is not one of: {", ".join(EXECUTORS)}')
    return value


def make_executor(choice: str, context=None):
    """Return the executor for `choice`; 'events' falls back to single-threaded on older rclpy."""
    if choice == 'events':
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # an rclpy without it (Jazzy before 7.1.4)
            pass
        else:
            return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)
