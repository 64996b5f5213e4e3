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

"""plant_sim: camera frames/s, the node's per-frame publish path, compression, real-time factor."""


import warnings

import numpy as np
from benchlib import median_time_s

from actuator_model import TABLE1, pressure_from_angle
from plant_sim.camera import CameraParameters, CameraRenderer
from plant_sim.dynamics import PlantParameters, PlantSimulator


def _render_rate(params, angles):
    renderer = CameraRenderer(params, TABLE1.length_m)
    index = [0]

    def one():
        renderer.render(angles[index[0] % angles.size])
        index[0] += 1
    return 1.0 / median_time_s(one, repeat=7, number=60)


_SUBSCRIBER = """
import sys, time, rclpy
from sensor_msgs.msg import Image
from actuator_ros_utils.qos import IMAGE_SUB_QOS
rclpy.init(domain_id=int(sys.argv[1]))
node = rclpy.create_node('bench_plant_subscriber')
node.create_subscription(Image, 'camera/image_raw', lambda b: None, IMAGE_SUB_QOS, raw=True)
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
"""


def _frame_path_costs(angles, frames=300):
    """Median per-frame cost [s] of the plant node's frame path, before and after image_cdr.

    before: render() into a new array, an Image message with tobytes(), publish
    (rclpy converts and serializes it): what plant_node did until render_into/FrameOutput.
    after: render_into() the reused outgoing buffer, FrameOutput.publish (one
    copy into the bytes that publish takes). One subscriber in another process
    (raw take, best effort, as the estimator), over the shared-memory profile
    when FASTRTPS_DEFAULT_PROFILES_FILE names it; malloc tuned as in every node
    process (actuator_ros_utils.node_main). The two paths alternate frame by
    frame, 4 ms apart, so that load changes hit both alike.
    """
    import os
    import subprocess
    import sys
    import time

    import rclpy
    from sensor_msgs.msg import Image

    from actuator_ros_utils.process_tuning import tune_malloc_for_frames
    from actuator_ros_utils.qos import IMAGE_PUB_QOS
    from plant_sim.frame_output import FrameOutput
    from plant_sim.parameters import NodeSettings
    tune_malloc_for_frames()
    params = CameraParameters()
    old_renderer, new_renderer = (CameraRenderer(params, TABLE1.length_m) for _ in range(2))
    domain = 200 + os.getpid() % 30
    subscriber = subprocess.Popen([sys.executable, '-c', _SUBSCRIBER, str(domain), '120'])
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        node = rclpy.create_node('bench_plant_frames', context=context)
        # Both paths publish camera/image_raw, so the same subscriber takes both.
        old_pub = node.create_publisher(Image, 'camera/image_raw', IMAGE_PUB_QOS)
        output = FrameOutput(node)
        output.configure(params, NodeSettings())
        deadline = time.monotonic() + 30.0
        while old_pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)

        def before(angle, k):
            image = old_renderer.render(angle).image
            msg = Image(height=480, width=640, encoding='rgb8', is_bigendian=0, step=1920)
            msg.header.stamp.sec = k
            msg.header.frame_id = 'camera_optical_frame'
            msg.data = image.tobytes()
            old_pub.publish(msg)

        def after(angle, k):
            new_renderer.render_into(angle, output.pixels)
            output.publish(k * 1_000_000_000)
        costs = {'before': [], 'after': []}
        for k in range(frames):
            for name, path in (('before', before), ('after', after)):
                start = time.perf_counter()
                path(float(angles[k % angles.size]), k)
                costs[name].append(time.perf_counter() - start)
                time.sleep(0.004)
        matched = old_pub.get_subscription_count()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        subscriber.terminate()
        subscriber.wait(timeout=10)
    return {key: float(np.median(value)) for key, value in costs.items()}, matched


def _compression_costs(angles):
    """{(label, codec): (mean size [B], median encode time [s])} on rendered frames."""
    from actuator_ros_utils import compressed_image
    results = {}
    for label, params in (('clean', CameraParameters()),
                          ('noise 3', CameraParameters(noise_std=3.0))):
        renderer = CameraRenderer(params, TABLE1.length_m)
        frames = [renderer.render(float(a)).image for a in angles[::8]]
        for codec, kwargs in (('jpeg', {'jpeg_quality': compressed_image.DEFAULT_JPEG_QUALITY}),
                              ('png', {'png_level': compressed_image.DEFAULT_PNG_LEVEL})):
            sizes = [len(compressed_image.encode(f, 'rgb8', codec, **kwargs).data) for f in frames]
            index = [0]

            def one():
                index[0] += 1
                compressed_image.encode(frames[index[0] % len(frames)], 'rgb8', codec, **kwargs)
            results[(label, codec)] = (float(np.mean(sizes)),
                                       median_time_s(one, repeat=5, number=10))
    return results


def run(report):
    angles = np.linspace(-5.7, 5.7, 97)
    clean = CameraParameters()
    frame = CameraRenderer(clean, TABLE1.length_m).render(1.0).image
    copy_rate = 1.0 / median_time_s(lambda: np.copy(frame), repeat=7, number=60)
    for label, params in (
            ('clean', clean),
            ('noise 3 + blur 1 px + illumination 0.4',
             clean.replace(noise_std=3.0, blur_sigma_px=1.0, illumination_gradient=0.4))):
        rate = _render_rate(params, angles)
        report.add('plant_sim', f'render 640x480, {label}', rate, 'frames/s',
                   baseline='np.copy of one 640x480x3 frame', baseline_value=copy_rate,
                   target='>= 200 frames/s', met=rate >= 200.0,
                   note='ratio = render rate / copy rate (a copy is the floor of any render).')

    costs, matched = _frame_path_costs(angles)
    report.add('plant_sim', 'plant node frame path (render + publish camera/image_raw), 640x480',
               costs['after'] * 1e3, 'ms/frame',
               baseline='before: render() + Image message with tobytes() + publish',
               baseline_value=costs['before'] * 1e3, target='< the path before', met=(
                   costs['after'] < costs['before']),
               note=f'before {costs["before"] * 1e3:.3f} ms; after: render_into the reused '
                    'image_cdr buffer + publish(to_bytes()), no Python Image message, no '
                    f'rclpy serialization; {matched} subscriber process(es), medians of 300 '
                    'alternating frames.')
    raw_b = 480 * 640 * 3
    for (label, codec), (size_b, encode_s) in _compression_costs(angles).items():
        report.add('plant_sim', f'camera/image_raw/compressed {codec} ({label}), 640x480',
                   size_b, 'B/frame', baseline='raw rgb8 frame (921,600 B)',
                   baseline_value=raw_b,
                   note=f'encode {encode_s * 1e3:.2f} ms/frame (image_transport defaults: '
                        'jpeg_quality 95, png_level 3).')

    plant = PlantSimulator(PlantParameters(actuator=TABLE1.replace(dead_zone_pa=2000.0)))
    simulated_s = 20.0

    def simulate():
        plant.reset()
        plant.set_command(pressure_from_angle(3.0, plant.params.actuator))
        plant.advance(simulated_s / 2)
        plant.set_command(30e3)  # above p_crit: the saturated branch too
        plant.advance(simulated_s / 2)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        wall_s = median_time_s(simulate, repeat=5)
    steps = simulated_s / plant.params.internal_step_s
    factor = simulated_s / wall_s
    report.add('plant_sim', 'dynamics real-time factor, 1 ms step', factor, 'x real time',
               baseline='real time (1 s simulated per 1 s wall)', baseline_value=1.0,
               target='>= 100x', met=factor >= 100.0,
               note=f'{steps / wall_s / 1e6:.2f} M internal steps/s; 20 s simulated per run '
                    f'(regulator lag + tube delay + eq. (10) + 2nd-order bending).')
