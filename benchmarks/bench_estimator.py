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

"""angle_estimator: frames/s through the node's path on static and moving frames; accuracy; JPEG.

Speed: 640x480 plant_sim frames (noise, blur, uneven light), pre-serialized
as the plant publishes them (image_cdr.ImageCdrWriter), and per frame what
the node does with a raw subscription: decode_image (a zero-copy view into
the CDR bytes), message_view, estimate_view with the header stamp. Three
sequences: static (the same pose: the tracking windows hit every frame),
and moving at 0.1-0.3 rad per frame (steps varying smoothly, and random),
where a window at the previous position misses. Baseline: a bare np.sum
pass over the frame's bytes in the same run. cv2.setNumThreads(1): one core.
Times are CPU times of this process (`cpu_time_s`), medians of 9 rounds.

Node process: the real `estimator` executable (run_node, its malloc tuning,
a raw subscription, the shipped Fast DDS profile) is fed the same moving
frames by this process in lock-step (publish a frame, wait for its angle or
its rejection, the next): the estimator's CPU time per frame, read from
/proc, is the node's whole path (take the serialized bytes, decode, estimate,
publish actuator/angle and joint_states, the executor around it). Also with
image_transport:=compressed (JPEG at the default quality 95). The round
trip (publish -> angle back here) is wall time, reported beside it.

The node's target (>= 1000 frames/s on moving frames, the node's message
conversion included) is on the row marked "node target": the node's
path from the CDR bytes (decode_image's view + estimate, what the callback
does per frame). The whole process row has the same target for reference;
it cannot meet it while rclpy's own cost per frame (the echo node, same
run) plus that path exceed 1 ms of CPU, and its note says by how much.

Accuracy: -5.5..5.5 rad in 0.25 rad steps, 5 noise seeds, both methods, on
raw frames and on JPEG frames through actuator_ros_utils.compressed_image
(image_transport's compressed plugin) at qualities 50..95.
"""

import math
import os
import pathlib
import statistics
import subprocess
import sys
import time

import cv2
import numpy as np
from benchlib import median_time_s

from actuator_model import TABLE1
from actuator_ros_utils.compressed_image import DEFAULT_JPEG_QUALITY, decode, encode
from actuator_ros_utils.image_cdr import ImageCdrWriter, decode_image
from angle_estimator.estimator import AngleEstimator, EstimationError, EstimatorParameters
from angle_estimator.image_conversion import message_view
from plant_sim.camera import CameraParameters, CameraRenderer

LOOKS = dict(noise_std=5.0, blur_sigma_px=1.0, illumination_gradient=0.5,
             illumination_angle_rad=0.5)
CONDITIONS = {
    'clean': dict(),
    'noise 5, blur 1 px, light +-25 %': LOOKS,
    'noise 8, blur 1.5 px, light +-30 %': dict(noise_std=8.0, blur_sigma_px=1.5,
                                               illumination_gradient=0.6,
                                               illumination_angle_rad=2.0),
}
VARIANTS = {
    'hsv (default: gate, tracking)': dict(),
    'hsv without tracking (region search every frame)': dict(track=False),
    'hsv without the gate (largest blobs, as before the gate)': dict(geometry_gate=False),
    'paper (§3.1 steps in the gated regions)': dict(method='paper'),
}
ANGLES = np.round(np.arange(-5.5, 5.51, 0.25), 2)
JPEG_QUALITIES = (50, 70, 80, 90, 95)
FRAME_DT_S = 0.01  # 100 Hz stamps: the gate's rate limit is active (1.15 rad per frame)
CONFIG = pathlib.Path(__file__).resolve().parents[1] / 'src' / 'angle_estimator' / 'config' \
    / 'estimator.yaml'
PROFILE = pathlib.Path(__file__).resolve().parents[1] / 'src' / 'actuator_bringup' / 'config' \
    / 'fastdds_shm.xml'


def cpu_time_s(fn, repeat=9, number=1):
    """`median_time_s` in CPU time of this process (time.process_time), per call [s].

    On the shared 2-core machine other jobs' load stretched wall times by
    2-3x between runs while the work done per frame stays the same.
    """
    return median_time_s(fn, repeat=repeat, number=number, clock=time.process_time)


def moving_angles(kind: str, count: int = 120, seed: int = 0):
    """Angles [rad] moving 0.1-0.3 rad per frame ('smooth': the step varies slowly; 'random')."""
    rng = np.random.default_rng(seed)
    angle, direction, out = 0.0, 1.0, []
    for k in range(count):
        step = rng.uniform(0.1, 0.3) if kind == 'random' else 0.2 + 0.1 * math.sin(k / 7.0)
        if abs(angle + direction * step) > 5.5:
            direction = -direction  # turn at the ends of the range
        angle += direction * step
        out.append(angle)
    return out


def serialized(frames):
    """Each frame as the CDR bytes of a sensor_msgs/Image with a 100 Hz header stamp."""
    writer = ImageCdrWriter(480, 640, 'rgb8', frame_id='camera_optical_frame')
    out = []
    for k, image in enumerate(frames):
        writer.set_stamp_ns(int(round(k * FRAME_DT_S * 1e9)))
        np.copyto(writer.pixels, image)
        out.append(writer.to_bytes())
    return out


def node_path(estimator, buffers):
    """Do what the node does per raw frame; return the number of rejected frames."""
    rejected = 0
    for buffer in buffers:
        frame = decode_image(buffer)
        try:
            estimator.estimate_view(message_view(frame), frame.stamp.nanoseconds * 1e-9)
        except EstimationError:
            rejected += 1
    return rejected


def accuracy_table(seeds=range(5), quality=None):
    """{condition: {method: (max |error|, rms, rejected)}} over ANGLES [rad].

    quality: JPEG quality of the frames (None: raw frames).
    """
    table = {}
    for name, looks in CONDITIONS.items():
        table[name] = {}
        for method in ('hsv', 'paper'):
            worst, squares, rejected = 0.0, [], 0
            for seed in seeds:
                renderer = CameraRenderer(CameraParameters(seed=seed, **looks), TABLE1.length_m)
                est = AngleEstimator(EstimatorParameters(method=method))
                for angle in ANGLES:
                    image = renderer.render(float(angle)).image
                    if quality is not None:
                        payload = encode(image, 'rgb8', 'jpeg', jpeg_quality=quality)
                        image = decode(payload.data, payload.format).pixels
                    try:
                        error = est.estimate(image).angle_rad - angle
                    except EstimationError:
                        rejected += 1
                        continue
                    worst = max(worst, abs(error))
                    squares.append(error ** 2)
            table[name][method] = (worst, float(np.sqrt(np.mean(squares))), rejected)
    return table


def _speed(report, section, sum_s):
    renderer = CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m)
    sequences = {
        'static (2.0 rad)': [2.0] * 100,
        'moving 0.1-0.3 rad/frame, smooth': moving_angles('smooth'),
        'moving 0.1-0.3 rad/frame, random steps': moving_angles('random'),
    }
    baseline = dict(baseline='np.sum over the frame bytes, passes/s', baseline_value=1.0 / sum_s)
    figures = {}
    for sequence, angles in sequences.items():
        buffers = serialized(renderer.render(a).image for a in angles)
        for variant, changes in VARIANTS.items():
            params = EstimatorParameters(**changes)
            rejected = []
            per_frame_s = cpu_time_s(
                lambda: rejected.append(node_path(AngleEstimator(params), buffers))) / len(buffers)
            default = not changes
            moving = sequence.startswith('moving')
            figures[(sequence, variant)] = 1.0 / per_frame_s
            target_row = default and moving
            label = (f'node target: node path from the CDR bytes, {sequence}: {variant}'
                     if target_row else f'{sequence}: {variant}')
            report.add(section, f'{label}: frames/s', 1.0 / per_frame_s,
                       'frames/s', **baseline,
                       target='>= 1000 frames/s' if target_row else '',
                       met=(1.0 / per_frame_s >= 1000.0) if target_row else None,
                       note=f'{sequence}, {variant}: {per_frame_s * 1e6:.0f} us/frame '
                            f'(CDR decode + view + estimate), {max(rejected)} of '
                            f'{len(buffers)} frames rejected; load average '
                            f'{os.getloadavg()[0]:.2f}')
    return figures


def _rclpy_path(report, section, sum_s):
    """Run the same moving frames through today's path: deserialize_message + message_view."""
    try:
        from rclpy.serialization import deserialize_message
        from sensor_msgs.msg import Image
    except ImportError as exc:  # pragma: no cover - the workspace has rclpy
        print(f'  rclpy path skipped: {exc}')
        return
    renderer = CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m)
    buffers = serialized(renderer.render(a).image for a in moving_angles('smooth', 100))

    def run():
        est = AngleEstimator()
        for buffer in buffers:
            msg = deserialize_message(buffer, Image)
            stamp_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            est.estimate_view(message_view(msg), stamp_s)
    per_frame_s = cpu_time_s(run, repeat=5) / len(buffers)
    report.add(section, 'moving 0.1-0.3 rad/frame, smooth: hsv default through '
               'deserialize_message (rclpy Image): frames/s', 1.0 / per_frame_s, 'frames/s',
               baseline='np.sum over the frame bytes, passes/s', baseline_value=1.0 / sum_s,
               note=f'rclpy message path: {per_frame_s * 1e6:.0f} us/frame, of which the '
                    'deserialization is the larger part')


def _process_cpu_s(pid: int) -> float:
    """User + system CPU time [s] of a process so far (/proc/<pid>/stat, clock ticks)."""
    with open(f'/proc/{pid}/stat', encoding='ascii') as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def echo_main():
    """Measure the floor of the node path: a node answering each raw frame with a Float64 0.0.

    Same executor, QoS, malloc tuning and topics as the estimator, no decode and
    no estimate: `python bench_estimator.py --echo`.
    """
    from rclpy.node import Node
    from sensor_msgs.msg import Image
    from std_msgs.msg import Float64

    from actuator_ros_utils.node_main import run_node
    from actuator_ros_utils.qos import IMAGE_SUB_QOS, STATE_PUB_QOS

    class Echo(Node):
        def __init__(self):
            super().__init__('estimator')
            pub = self.create_publisher(Float64, 'actuator/angle', STATE_PUB_QOS)
            self.create_subscription(Image, 'camera/image_raw',
                                     lambda _buffer: pub.publish(Float64(data=0.0)),
                                     IMAGE_SUB_QOS, raw=True)
    return run_node(Echo, 'bench_estimator.py --echo', 'echo', [], ['bench'])


def node_process(images, transport='raw', rounds=3, env=None, timeout_s=60.0, echo=False):
    """(estimator CPU s per frame, median round trip s, rejected, resent) over the real node.

    `echo`: run `echo_main` instead of the estimator (the floor of the path).
    `images`: RGB frames (HxWx3 uint8), sent `rounds` times with 100 Hz
    stamps, each frame only after the previous one was answered (an angle
    or a rejection). `env`: the estimator's environment (default: this one,
    localhost discovery, an own domain, the shipped profile).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import CompressedImage, Image
    from std_msgs.msg import Float64, UInt64

    from actuator_ros_utils.qos import IMAGE_PUB_QOS

    domain = 1 + (os.getpid() + 30) % 100
    env = dict(os.environ if env is None else env, ROS_DOMAIN_ID=str(domain),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               FASTRTPS_DEFAULT_PROFILES_FILE=str(PROFILE))
    env.pop('ROS_LOCALHOST_ONLY', None)
    command = [sys.executable, __file__, '--echo'] if echo else [
        sys.executable, '-m', 'angle_estimator.estimator_node', '--ros-args', '--params-file',
        str(CONFIG), '-p', f'image_transport:={transport}']
    process = subprocess.Popen(command, env=env,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    answers = []
    try:
        node = rclpy.create_node('bench_estimator_feed', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        compressed = transport == 'compressed'
        pub = node.create_publisher(CompressedImage if compressed else Image,
                                    'camera/image_raw' + '/compressed' * compressed,
                                    IMAGE_PUB_QOS)
        node.create_subscription(Float64, 'actuator/angle', lambda m: answers.append(1), 10)
        node.create_subscription(UInt64, 'angle_estimator/rejected_frames',
                                 lambda m: answers.append(0), 10)
        writer = ImageCdrWriter(480, 640, 'rgb8', frame_id='camera_optical_frame')
        sent = [0]

        def message(image):
            stamp_ns = int(round((1 + sent[0]) * FRAME_DT_S * 1e9))
            sent[0] += 1
            if compressed:
                coded = encode(image, 'rgb8', 'jpeg', jpeg_quality=DEFAULT_JPEG_QUALITY)
                msg = CompressedImage(format=coded.format, data=coded.data)
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
                return msg
            np.copyto(writer.pixels, image)
            writer.set_stamp_ns(stamp_ns)
            return writer.to_bytes()

        def exchange(msg):
            """Publish until answered (best effort on the node's side); (round trip, resent)."""
            count, start = len(answers), time.perf_counter()
            for attempt in range(int(timeout_s / 0.5)):
                pub.publish(msg)
                deadline = time.monotonic() + 0.5
                while len(answers) == count and time.monotonic() < deadline:
                    executor.spin_once(timeout_sec=0.05)
                if len(answers) > count:
                    return time.perf_counter() - start, attempt
                if process.poll() is not None:
                    raise RuntimeError(f'the estimator exited with {process.returncode}')
            raise RuntimeError('the estimator does not answer')
        exchange(message(images[0]))  # discovery, first frame
        per_frame, trips, rejected, resent = [], [], 0, 0
        for _ in range(rounds):
            prepared = [message(image) for image in images]
            before, answered = _process_cpu_s(process.pid), len(answers)
            for msg in prepared:
                trip, again = exchange(msg)
                trips.append(trip)
                resent += again
            per_frame.append((_process_cpu_s(process.pid) - before) / len(prepared))
            rejected += answers[answered:].count(0)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        process.terminate()
        process.wait(timeout=10)
    return statistics.median(per_frame), statistics.median(trips), rejected, resent


def _node_rows(report, section, figures):
    renderer = CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m)
    images = [renderer.render(a).image for a in moving_angles('smooth', 120)]
    pure = figures[('moving 0.1-0.3 rad/frame, smooth', 'hsv (default: gate, tracking)')]
    floor_s, floor_trip_s, _, _ = node_process(images, echo=True)
    floor = 'echo node (raw take + publish Float64, same executor), frames/s of its CPU'
    report.add(section, 'node process floor: ' + floor, 1.0 / floor_s, 'frames/s',
               note=f'echo: {floor_s * 1e6:.0f} us of CPU per frame, round trip median '
                    f'{floor_trip_s * 1e3:.2f} ms: what rclpy and Fast DDS cost a Python node '
                    'per 640x480 frame before any image work')
    for transport, what in (('raw', 'serialized Image'),
                            ('compressed', f'JPEG q{DEFAULT_JPEG_QUALITY}')):
        cpu_s, trip_s, rejected, resent = node_process(images, transport)
        raw = transport == 'raw'
        bound = 1.0 / (floor_s + 1.0 / pure)
        note = (f'{what}: {cpu_s * 1e6:.0f} us of estimator CPU per frame (take, decode, '
                f'estimate, publish angle + joint_states, executor, DDS), of which '
                f'{1e6 / pure:.0f} us the pure path (decode + estimate) and '
                f'{floor_s * 1e6:.0f} us the echo floor (same run); lock-step round trip '
                f'median {trip_s * 1e3:.2f} ms wall; {rejected} rejected, {resent} resent of '
                f'{3 * len(images)}; load average {os.getloadavg()[0]:.2f}')
        if raw:
            note += (f'. The whole process cannot reach 1000 frames/s here: rclpy and Fast DDS '
                     f'alone (the echo node) take {floor_s * 1e6:.0f} us of CPU per frame, so '
                     f'even with the pure path\'s {1e6 / pure:.0f} us on top the process is '
                     f'bounded by {bound:.0f} frames/s; the target holds for the node path '
                     'from the CDR bytes (the row marked "node target")')
        report.add(section, f'whole estimator process, {what} (image_transport {transport}), '
                   'moving smooth: frames/s of its CPU', 1.0 / cpu_s, 'frames/s',
                   baseline=floor, baseline_value=1.0 / floor_s,
                   target='>= 1000 frames/s (bounded by the echo floor)' if raw else '',
                   met=(1.0 / cpu_s >= 1000.0) if raw else None, note=note)


def run(report):
    cv2.setNumThreads(1)
    frame = CameraRenderer(CameraParameters(**LOOKS), TABLE1.length_m).render(1.0).image
    sum_s = cpu_time_s(lambda: frame.sum(dtype=np.uint64), repeat=15, number=20)
    copy_s = cpu_time_s(frame.copy, repeat=15, number=50)
    section = 'angle_estimator speed (640x480, one core, node path from CDR bytes, CPU time)'
    figures = _speed(report, section, sum_s)
    _rclpy_path(report, section, sum_s)
    _node_rows(report, section, figures)
    report.add(section, 'frame.copy(): passes/s', 1.0 / copy_s, 'passes/s',
               baseline='np.sum over the frame bytes, passes/s', baseline_value=1.0 / sum_s,
               note='the cheapest pass over the 921,600 bytes (memcpy)')

    accuracy = 'angle_estimator accuracy (plant_sim renders, -5.5..5.5 rad, 5 seeds)'
    for condition, by_method in accuracy_table().items():
        hsv_max, hsv_rms, hsv_rejected = by_method['hsv']
        paper_max, paper_rms, paper_rejected = by_method['paper']
        report.add(accuracy, f'{condition}: hsv max abs error', hsv_max, 'rad',
                   baseline='paper method max abs error, same images', baseline_value=paper_max,
                   target='<= 0.02 rad', met=hsv_max <= 0.02,
                   note=f'{condition}: rms hsv {hsv_rms:.4f} rad, paper {paper_rms:.4f} rad; '
                        f'rejected hsv {hsv_rejected}, paper {paper_rejected} of '
                        f'{5 * len(ANGLES)}')
    jpeg = 'angle_estimator accuracy on JPEG frames (compressed plugin path, 2 seeds)'
    for quality in JPEG_QUALITIES:
        for condition, by_method in accuracy_table(seeds=range(2), quality=quality).items():
            if condition.startswith('noise 8'):
                continue  # two conditions: with and without noise
            hsv_max, hsv_rms, hsv_rejected = by_method['hsv']
            paper_max, paper_rms, _ = by_method['paper']
            default = quality == DEFAULT_JPEG_QUALITY
            report.add(jpeg, f'quality {quality}, {condition}: hsv max abs error', hsv_max,
                       'rad', baseline='paper method max abs error, same images',
                       baseline_value=paper_max,
                       target='<= 0.02 rad' if default else '',
                       met=hsv_max <= 0.02 if default else None,
                       note=f'JPEG {quality}, {condition}: rms hsv {hsv_rms:.4f}, paper '
                            f'{paper_rms:.4f} rad; hsv rejected {hsv_rejected}')


if __name__ == '__main__' and sys.argv[1:2] == ['--echo']:
    sys.exit(echo_main())
