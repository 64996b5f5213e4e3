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

"""DDS set-up of a benchmark's processes: an own domain, localhost discovery, the profile.

No rclpy import: the environment and the child processes only.
"""

import json
import os
import pathlib
import subprocess

#: The shipped Fast DDS profile (16 MB shared-memory segment + UDPv4).
PROFILE = (pathlib.Path(__file__).resolve().parents[2] / 'src' / 'actuator_bringup' / 'config'
           / 'fastdds_shm.xml')


def dds_env(profile=True, domain=None) -> dict:
    """os.environ with localhost discovery, an own ROS_DOMAIN_ID and the profile (or none)."""
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    # 0..101 keeps Fast DDS ports out of Linux's ephemeral range
    env['ROS_DOMAIN_ID'] = str(domain if domain is not None else 1 + (os.getpid() + 50) % 100)
    env.pop('ROS_LOCALHOST_ONLY', None)
    if profile:
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(PROFILE)
    else:
        env.pop('FASTRTPS_DEFAULT_PROFILES_FILE', None)
    return env


def json_out(proc: subprocess.Popen, timeout_s: float) -> dict:
    """Return the last JSON line a child printed on stdout (killed after timeout_s).

    RuntimeError if it printed none, with the end of its stderr.
    """
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    lines = [line for line in out.splitlines() if line.startswith('{')]
    if not lines:
        raise RuntimeError(f'no result from child: {err[-500:]}')
    return json.loads(lines[-1])
