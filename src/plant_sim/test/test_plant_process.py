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

"""The real `plant` executable (as `ros2 run plant_sim plant` starts it) over DDS."""

import subprocess
import sys

import pytest
from sensor_msgs.msg import Image
from std_msgs.msg import Float64

from actuator_ros_utils.executables import resolve_executable
from testkit import stop_process

# The peers in these tests are user code with default QoS (reliable, volatile, depth 10).
DEFAULT_QOS = 10

pytestmark = pytest.mark.process


def test_plant_process_help_exits_zero_without_ros():
    result = subprocess.run([resolve_executable('plant_sim', 'plant'), '--help'],
                            capture_output=True, text=True, timeout=30)
    assert result.returncode == 0
    assert 'camera_rate_hz' in result.stdout and 'dead_zone_pa' in result.stdout


def test_plant_process_rejects_invalid_parameter_with_message():
    result = subprocess.run([resolve_executable('plant_sim', 'plant'), '--ros-args', '-p',
                             'encoding:=mono8'], capture_output=True, text=True, timeout=30)
    assert result.returncode != 0
    assert 'encoding' in result.stderr


def test_plant_process_publishes_images_and_falls_to_zero_when_commands_stop(ros_context):
    """Frames to a default-QoS subscriber; the last command +0.5 s -> 0 Pa, timed."""
    import time

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    context, executor, spin_until = ros_context
    process = subprocess.Popen(
        [resolve_executable('plant_sim', 'plant'), '--ros-args', '-p', 'camera_rate_hz:=20.0',
         '-p', 'encoding:=bgr8'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL)
    try:
        node = rclpy.create_node('plant_process_probe', context=context)
        executor.add_node(node)
        images, samples, diagnostics = [], [], []
        node.create_subscription(Image, 'camera/image_raw', images.append, DEFAULT_QOS)
        # (arrival time, angle, pressure): the two topics come from the same tick.
        node.create_subscription(Float64, 'plant/angle_true', lambda m: samples.append(
            [time.monotonic(), m.data, None]), DEFAULT_QOS)
        node.create_subscription(Float64, 'plant/pressure', lambda m: samples and samples[-1]
                                 .__setitem__(2, m.data), DEFAULT_QOS)
        node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append,
                                 DEFAULT_QOS)
        command = node.create_publisher(Float64, 'actuator/pressure_cmd', DEFAULT_QOS)
        assert spin_until(lambda: images, 20.0), 'no image from the plant process'
        image = images[-1]
        assert (image.width, image.height, image.encoding, image.step) == (640, 480, 'bgr8', 1920)
        assert len(image.data) == 640 * 480 * 3
        assert spin_until(lambda: (samples and samples[-1][1] > 1.0 and samples[-1][2])
                          or command.publish(Float64(data=9000.0)), 20.0)
        for _ in range(10):  # a last few commands, then silence
            command.publish(Float64(data=9000.0))
            # The timeout runs from the last command, not from the end of the spin after it
            # (a loaded machine can spend 10-20 ms in that spin: seen 0.497 s).
            last_s = time.monotonic()
            executor.spin_once(timeout_sec=0.02)
        # The pressure held: the newest tick whose pressure has arrived (the angle of the
        # newest may come first).
        held_pa = next(s[2] for s in reversed(samples) if s[2] is not None)
        assert spin_until(lambda: samples[-1][2] is not None and samples[-1][2] < 0.01 * held_pa
                          and abs(samples[-1][1]) < 0.01, 30.0)
        after = [s for s in samples if s[0] > last_s and s[2] is not None]
        # The plant's stalls in this run: the longest gap between its ticks as they arrived.
        stall_s = max(b[0] - a[0] for a, b in zip(after, after[1:]))
        falling_s = next(t for t, _, p in after if p < 0.99 * held_pa) - last_s
        pressure_s = next(t for t, _, p in after if p < 0.01 * held_pa) - last_s
        angle_s = next(t for t, a, p in after if abs(a) < 0.01) - last_s
        # Timeout 0.5 s + a check period (0.1 s) + a frame (50 ms) + the tube (20 ms);
        # the upper bounds are loose for a loaded machine, and looser by the stalls it caused.
        assert 0.5 <= falling_s <= 0.5 + 0.17 + 1.0 + 2 * stall_s, (falling_s, stall_s)
        assert pressure_s <= falling_s + 0.3 + 1.0 + 2 * stall_s, (pressure_s, stall_s)
        assert spin_until(lambda: any(kv.key == 'command_timed_out' and kv.value == 'true'
                                      for a in diagnostics for s in a.status for kv in s.values),
                          15.0)
        assert process.poll() is None
    finally:
        stop_process(process)
    output = process.stdout.read().decode(errors='replace')
    assert 'Traceback' not in output, output
    assert process.returncode == 0, output
    assert output.count('no pressure command for 0.5 s') == 1, output
    print(f'after the last command: chamber pressure falling {falling_s:.3f} s, below 1 % '
          f'{pressure_s:.3f} s, angle below 0.01 rad {angle_s:.3f} s', file=sys.stderr)

