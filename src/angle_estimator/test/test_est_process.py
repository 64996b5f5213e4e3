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

"""The real `estimator` executable, started as `ros2 run` would, fed over DDS.

One graph serves several checks: a default-QoS publisher of images drives
the estimator, then the real plant does, with two estimators: one on
camera/image_raw, one with image_transport:=compressed on the plant's
camera/image_raw/compressed (JPEG at the default quality 95). Both give
angles and joint_states at the camera rate within 0.02 rad of the truth;
the plant's image size changes at run time and back, and both resume within
3 frames; /diagnostics reports what each estimator saw.
"""

import bisect
import pathlib
import statistics
import subprocess
import time

import pytest
import rclpy
from sensor_msgs.msg import Image

from actuator_model import TABLE1
from actuator_ros_utils.executables import resolve_executable
from actuator_ros_utils.image_cdr import decode_image
import testkit
from testkit import stop_process
from plant_sim.camera import DEFAULT_SCALE_PX_PER_M, CameraParameters, CameraRenderer

DEFAULT_QOS = 10  # the user publisher of images: default QoS
PROBE_DEPTH = 200  # the probe keeps every sample even when a loaded machine stalls it
CAMERA_RATE_HZ = 10.0  # the plant's default
PRESSURE_PA = 10e3
RESUME_WITHIN_FRAMES = 3
ACCURACY_RAD = 0.02  # against the plant's true angle, steady at a constant pressure
#: the two estimators: node name -> its joint_states topic
ESTIMATORS = {'estimator': 'joint_states', 'estimator_jpeg': 'jpeg/joint_states'}
NS = 1_000_000_000

pytestmark = pytest.mark.process

CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'estimator.yaml'


def test_help_answers_without_starting_ros():
    result = subprocess.run([resolve_executable('angle_estimator', 'estimator'), '--help'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0
    for words in ('min_blob_area_px', 'actuator/angle', 'image_transport', 'joint_states'):
        assert words in result.stdout


def test_bad_parameter_file_value_stops_the_node_with_the_reason(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('estimator:\n  ros__parameters:\n    blue_hue_min: 140\n')
    result = subprocess.run([resolve_executable('angle_estimator', 'estimator'), '--ros-args',
                             '--params-file', str(bad)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and 'only the red range may wrap' in result.stderr


class Helper:
    """The test's node: records joint_states, frames, truth and diagnostics."""

    def __init__(self, context, executor, spin_until):
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64, UInt64
        self.spin_until = spin_until
        self.node = rclpy.create_node('est_process_helper', context=context)
        executor.add_node(self.node)
        self.angles, self.frames, self.truth = [], [], []
        self.joints = {name: [] for name in ESTIMATORS}      # (stamp [ns], angle [rad])
        self.statuses = {name: [] for name in ESTIMATORS}    # {key: value} per report
        sub = self.node.create_subscription
        sub(Float64, 'actuator/angle', lambda m: self.angles.append(m.data), PROBE_DEPTH)
        for name, topic in ESTIMATORS.items():
            sub(JointState, topic, lambda m, joints=self.joints[name]: joints.append(
                (m.header.stamp.sec * NS + m.header.stamp.nanosec, m.position[0])), PROBE_DEPTH)
        sub(Float64, 'plant/angle_true', self._on_truth, PROBE_DEPTH)
        self.truth_arrivals = []       # system time [ns] at which each truth[k] arrived
        # Every frame the plant sends, read from its CDR bytes: (stamp [ns], width [px]).
        sub(Image, 'camera/image_raw', self._on_frame, 50, raw=True)  # 50 frames: 46 MB at most
        sub(DiagnosticArray, '/diagnostics', self._on_diagnostics, PROBE_DEPTH)
        # The running count of rejected frames of each estimator.
        self.rejected = {name: [] for name in ESTIMATORS}
        for name, topic in (('estimator', 'angle_estimator/rejected_frames'),
                            ('estimator_jpeg', 'jpeg/rejected_frames')):
            sub(UInt64, topic, lambda m, r=self.rejected[name]: r.append(m.data), PROBE_DEPTH)

    def _on_truth(self, msg):
        self.truth.append(msg.data)
        self.truth_arrivals.append(time.time_ns())

    def truth_of_frame(self, stamp_ns: int) -> float:
        """Return the true angle the plant published with the frame stamped stamp_ns [rad].

        The plant publishes it right after that frame, stamped on the same (system) clock:
        the first one to arrive after the stamp. A loaded machine can delay the test's own
        commands (every 0.1 s, sent only while it spins) past the plant's command timeout,
        so the angle can dip meanwhile:
        each frame is judged against its own truth, not the latest.
        """
        k = bisect.bisect_right(self.truth_arrivals, stamp_ns)
        return self.truth[min(k, len(self.truth) - 1)]

    def _on_frame(self, buffer):
        frame = decode_image(buffer)
        self.frames.append((frame.stamp.nanoseconds, frame.width))

    def _on_diagnostics(self, msg):
        for status in msg.status:
            name = status.name.split(':')[0].lstrip('/')
            if name in self.statuses:
                self.statuses[name].append({v.key: v.value for v in status.values})

    def subscribed(self, node_name, topic):
        return any(info.node_name == node_name
                   for info in self.node.get_subscriptions_info_by_topic(topic))

    def wait(self, condition, timeout_s, what):
        assert self.spin_until(condition, timeout_s), what

    def set_plant(self, **values):
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient
        client = AsyncParameterClient(self.node, '/plant')
        self.wait(client.services_are_ready, 30.0, 'no parameter services on /plant')
        future = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        self.wait(future.done, 10.0, 'set_parameters on /plant timed out')
        assert all(r.successful for r in future.result().results), future.result()


def _resumed_within(helper, name, width_px, since_frame):
    """(frames of the new size up to the first one measured, its angle, its stamp [ns]).

    After `since_frame`; (None, None, None) if none was measured yet.
    """
    new = sorted(stamp for stamp, width in helper.frames[since_frame:] if width == width_px)
    measured = dict(helper.joints[name])
    for k, stamp in enumerate(new):
        if stamp in measured:
            return k + 1, measured[stamp], stamp
    return None, None, None


def _start(argv, log_path):
    log = open(log_path, 'w+')
    return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT), log


def test_user_publisher_and_plant_drive_the_estimators_which_recover_from_a_new_size(
        ros_context, tmp_path):
    from std_msgs.msg import Float64
    context, executor, spin_until = ros_context
    helper = Helper(context, executor, spin_until)
    estimator = resolve_executable('angle_estimator', 'estimator')
    started = []
    try:
        started.append(_start([estimator, '--ros-args', '--params-file', str(CONFIG)],
                              tmp_path / 'estimator.log'))
        started.append(_start([estimator, '--ros-args', '--params-file', str(CONFIG), '-p',
                               'image_transport:=compressed', '-r', '__node:=estimator_jpeg',
                               '-r', 'actuator/angle:=jpeg/angle', '-r',
                               'joint_states:=jpeg/joint_states', '-r',
                               'angle_estimator/rejected_frames:=jpeg/rejected_frames'],
                              tmp_path / 'estimator_jpeg.log'))
        # 1. A default-QoS publisher of sensor_msgs/Image (user code, rviz2-like peers).
        pub = helper.node.create_publisher(Image, 'camera/image_raw', DEFAULT_QOS)
        helper.wait(lambda: helper.subscribed('estimator', '/camera/image_raw')
                    or started[0][0].poll() is not None, 30.0, 'the estimator did not subscribe')
        assert started[0][0].poll() is None, 'estimator exited early'
        renderer = CameraRenderer(CameraParameters(noise_std=4.0, blur_sigma_px=1.0,
                                                   encoding='bgr8'), TABLE1.length_m)
        for angle in (0.5, -4.5):
            image = renderer.render(angle).image
            msg = Image(height=image.shape[0], width=image.shape[1], encoding='bgr8',
                        step=image.shape[1] * 3, data=image.tobytes())

            def measured(angle=angle, msg=msg):
                pub.publish(msg)  # best effort on the estimator's side: publish again
                return spin_until(lambda: helper.angles and abs(helper.angles[-1] - angle)
                                  < 0.02, 0.3)
            helper.wait(measured, 30.0, f'no angle near {angle} rad')
        helper.node.destroy_publisher(pub)

        # 2. The real plant (raw and compressed frames) at a constant pressure.
        command = helper.node.create_publisher(Float64, 'actuator/pressure_cmd', DEFAULT_QOS)
        helper.node.create_timer(0.1, lambda: command.publish(Float64(data=PRESSURE_PA)))
        started.append(_start([resolve_executable('plant_sim', 'plant'), '--ros-args', '-p',
                               f'camera_rate_hz:={CAMERA_RATE_HZ}', '-p', 'compressed:=true'],
                              tmp_path / 'plant.log'))
        helper.wait(lambda: len(helper.truth) > 10 and abs(helper.truth[-1] - helper.truth[-5])
                    < 1e-3 and all(helper.joints.values()), 30.0, 'the plant did not settle')
        # A window of 12 frames, each estimator measuring at least 10: the next window if a
        # loaded machine made one skip more (its subscription keeps the newest frame only).
        windows = []

        def in_window(name, stamps):
            return sorted((s, a) for s, a in helper.joints[name] if s in stamps)

        def steady_window():
            first = len(helper.frames)
            helper.wait(lambda: len(helper.frames) >= first + 12, 30.0, 'the plant stopped')
            stamps = {stamp for stamp, _ in helper.frames[first:first + 12]}
            # The angles of the window's frames may still be on their way: poll for them.
            spin_until(lambda: all(len(in_window(n, stamps)) >= len(stamps)
                                   for n in ESTIMATORS), 5.0)
            windows.append({n: len(in_window(n, stamps)) for n in ESTIMATORS})
            return stamps if min(windows[-1].values()) >= 10 else None
        stamps = testkit.wait_for(steady_window, 60.0)
        assert stamps, f'frames measured of 12 per window: {windows}'
        truth = helper.truth[-1]
        assert truth > 1.0  # the plant really bent (the check means something)
        rates, worst = {}, {}
        for name in ESTIMATORS:
            measured = in_window(name, stamps)
            rates[name] = 1.0 / statistics.median(
                (b[0] - a[0]) / NS for a, b in zip(measured, measured[1:]))
            assert rates[name] == pytest.approx(CAMERA_RATE_HZ, rel=0.05)
            errors = [abs(a - helper.truth_of_frame(s)) for s, a in measured]
            assert max(errors) <= ACCURACY_RAD, (name, errors)
            worst[name] = max(errors)

        # 3. A new image size at run time, and back: angles resume within 3 frames, i.e. at
        # most 2 frames of the new size rejected before the first measured one (a frame the
        # estimator never got, on a loaded machine, is no failure to resume).
        resumed = {}
        for width, height, scale in ((320, 240, 0.5), (640, 480, 1.0)):
            since = len(helper.frames)
            rejected_before = {n: helper.rejected[n][-1] if helper.rejected[n] else 0
                               for n in ESTIMATORS}
            helper.set_plant(width_px=width, height_px=height,
                             scale_px_per_m=DEFAULT_SCALE_PX_PER_M * scale)
            helper.wait(lambda: sum(w == width for _, w in helper.frames[since:]) >= 4, 30.0,
                        f'no {width} px frames from the plant')
            for name in ESTIMATORS:
                spin_until(lambda: _resumed_within(helper, name, width, since)[0], 30.0)
                frames, angle, stamp = _resumed_within(helper, name, width, since)
                assert frames is not None, f'{name}, {width}x{height}: no angle'
                rejected = (helper.rejected[name][-1] if helper.rejected[name] else 0) \
                    - rejected_before[name]
                assert rejected <= RESUME_WITHIN_FRAMES - 1, \
                    f'{name}, {width}x{height}: {rejected} frames rejected before resuming'
                assert angle == pytest.approx(helper.truth_of_frame(stamp), abs=ACCURACY_RAD)
                resumed[(name, width)] = (frames, rejected)

        # 4. /diagnostics: what each estimator saw, the gate calibrated again at 640x480.
        for name, topic in (('estimator', '/camera/image_raw'),
                            ('estimator_jpeg', '/camera/image_raw/compressed')):
            # A report made after every angle the probe got so far counts at least those:
            # the window's, the resumes', the settling's (how many a loaded machine lets
            # through varies; the count must not fall short of what was seen).
            seen = len(helper.joints[name])
            assert seen >= 12, (name, seen)

            def status(name=name, seen=seen):
                return next((v for v in reversed(helper.statuses[name])
                             if int(v['frames measured']) >= seen), None)
            helper.wait(status, 30.0, f'no diagnostics from {name} counting its {seen} angles '
                        f'(last: {helper.statuses[name][-1:]})')
            values = status()
            assert values['topic'] == topic and values['gate'].startswith('calibrated')
            assert float(values['stamp rate [Hz]']) == pytest.approx(CAMERA_RATE_HZ, rel=0.05)
        print(f'joint_states {rates} Hz; max error {worst} rad; resumed after (frames, rejected) '
              f'{resumed}')
    finally:
        helper.node.destroy_node()
        outputs = []
        for process, log in started:
            stop_process(process)
            log.seek(0)
            outputs.append(log.read())
            log.close()
    for output in outputs:
        assert 'Traceback' not in output, output
