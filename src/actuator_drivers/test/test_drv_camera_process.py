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

"""The real `camera` executable: a missing camera is retried, never a crash loop."""

import re
import signal
import subprocess
import time

import pytest

from actuator_ros_utils.executables import resolve_executable

pytestmark = pytest.mark.process


def test_missing_camera_is_retried_with_back_off_until_stopped(tmp_path):
    log_path = tmp_path / 'camera.log'
    with open(log_path, 'w') as log:
        process = subprocess.Popen(
            [resolve_executable('actuator_drivers', 'camera'), '--ros-args',
             '-p', 'device:=/dev/video97', '-p', 'retry_initial_s:=0.2'],
            stdout=log, stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + 30.0
            while time.monotonic() < deadline and process.poll() is None:
                if 'retrying in 0.8 s' in log_path.read_text():
                    break
                time.sleep(0.05)
            assert process.poll() is None, log_path.read_text()  # alive: no crash loop
            process.send_signal(signal.SIGINT)
            assert process.wait(timeout=20.0) == 0
        finally:
            if process.poll() is None:
                process.kill()
                process.wait()
    output = log_path.read_text()
    delays = [float(d) for d in re.findall(r'retrying in ([\d.]+) s', output)]
    assert delays[:3] == [0.2, 0.4, 0.8], output
    assert 'is it plugged in' in output and 'Traceback' not in output


def test_a_video_that_does_not_exist_stops_start_up_with_one_line(tmp_path):
    result = subprocess.run([resolve_executable('actuator_drivers', 'camera'), '--ros-args',
                             '-p', f'device:={tmp_path / "missing.avi"}'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert 'no such file or folder' in result.stderr and 'Traceback' not in result.stderr
