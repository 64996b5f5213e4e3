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

"""PlantNode over real rclpy (in-process): images, ground truth, bad commands, parameters."""

import math
import sys

import pytest
import testkit
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import Float64

from actuator_model import TABLE1, angle_from_pressure
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA
from plant_sim.parameters import build_parameters
from plant_sim.plant_node import PlantNode

# The peers in these tests are user code with default QoS (reliable, volatile, depth 10).
DEFAULT_QOS = 10
# What the test itself records: reliable and deep, so a stalled executor loses nothing.
DEEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE)

pytestmark = pytest.mark.node


class Probe:
    """A helper node: publishes pressure commands, records images and ground truth."""

    def __init__(self, context, executor):
        import rclpy
        self.node = rclpy.create_node('plant_probe', context=context)
        executor.add_node(self.node)
        self.images, self.angles, self.pressures = [], [], []
        self.node.create_subscription(Image, 'camera/image_raw', self.images.append,
                                      DEFAULT_QOS)
        self.node.create_subscription(Float64, 'plant/angle_true',
                                      lambda m: self.angles.append(m.data), DEFAULT_QOS)
        self.node.create_subscription(Float64, 'plant/pressure',
                                      lambda m: self.pressures.append(m.data), DEFAULT_QOS)
        self.command = self.node.create_publisher(Float64, 'actuator/pressure_cmd', DEFAULT_QOS)

    def send(self, pressure_pa):
        self.command.publish(Float64(data=pressure_pa))


def start(context, executor, **overrides):
    node = PlantNode(context=context, parameter_overrides=[
        Parameter(name, value=value) for name, value in overrides.items()])
    executor.add_node(node)
    return node


def test_plant_node_frames_reach_any_subscriber_and_are_the_renderers_pixels(ros_context):
    """A default-QoS and a best-effort subscriber get frames; they decode to render(angle)."""
    import numpy as np

    from actuator_ros_utils.qos import IMAGE_SUB_QOS
    from plant_sim.camera import CameraRenderer
    context, executor, spin_until = ros_context
    start(context, executor, camera_rate_hz=50.0)
    probe = Probe(context, executor)
    best_effort = []  # the Probe's own subscription has default QoS, as rviz2 and user code
    probe.node.create_subscription(Image, 'camera/image_raw', best_effort.append, IMAGE_SUB_QOS)
    assert spin_until(lambda: len(probe.images) >= 2 and best_effort, 10.0)
    image = probe.images[-1]
    assert (image.height, image.width, image.encoding) == (480, 640, 'rgb8')
    assert image.step == 640 * 3 and len(image.data) == 480 * 640 * 3
    assert image.header.frame_id == 'camera_optical_frame' and image.is_bigendian == 0
    assert image.header.stamp.sec > 0 or image.header.stamp.nanosec > 0
    assert spin_until(lambda: probe.angles, 15.0) and probe.angles[-1] == 0.0
    # Hold 8 kPa until the angle stands still (the frames are drawn into one reused
    # buffer all the while), then a frame must be exactly the renderer's.
    target = angle_from_pressure(8000.0, TABLE1.replace(dead_zone_pa=2000.0))

    def settled():
        probe.send(8000.0)
        a = probe.angles
        return len(a) > 2 and a[-1] > 0.95 * target and abs(a[-1] - a[-2]) < 1e-12
    assert spin_until(settled, 10.0)
    assert probe.pressures[-1] > 7900.0
    angle, count = probe.angles[-1], len(probe.images)
    assert spin_until(lambda: len(probe.images) > count or probe.send(8000.0), 15.0)
    frame = probe.images[-1]
    expected = CameraRenderer(build_parameters({})[1], TABLE1.length_m).render(angle).image
    got = np.frombuffer(frame.data, np.uint8).reshape(480, 640, 3)
    assert np.array_equal(got, expected)


def diagnostics_of(messages):
    """{key: value} and level of the plant's latest DiagnosticStatus, or None."""
    for array in reversed(messages):
        for status in array.status:
            if status.name.startswith('/plant:'):
                return status.level, status.message, {kv.key: kv.value for kv in status.values}
    return None


def test_plant_node_command_timeout_falls_to_zero_says_so_once_and_resumes(ros_context, capfd):
    """Commands at 20 Hz hold the setpoint; 0.3 s after the last one it falls to 0 Pa.

    The timeout counts from when the plant's callback ran, which a loaded machine delays.
    So each command differs from the one before (8000 and 8001 Pa by turns) and the next
    is sent only once the plant applied it: the poll that first sees it applied dates the
    plant's receipt, to within one gap between polls; every bound allows the longest gap
    between polls that this run measured.
    """
    import time

    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    timeout_s, check_period_s = 0.3, 0.3 / 5
    context, executor, spin_until = ros_context
    plant = start(context, executor, camera_rate_hz=20.0, command_timeout_s=timeout_s)
    probe = Probe(context, executor)
    diagnostics = []
    probe.node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append,
                                   DEFAULT_QOS)
    assert spin_until(lambda: plant.simulator.command_pa == 8000.0 or probe.send(8000.0), 15.0)
    polls, samples, received = [time.monotonic()], [], [time.monotonic()]

    def poll():
        executor.spin_once(timeout_sec=0.01)
        polls.append(time.monotonic())
        samples.append((polls[-1], plant.simulator.command_pa))
        return samples[-1][1]
    # Commands at about 20 Hz for 1 s (5 at least), each once the plant applied the one before.
    end, k = time.monotonic() + 1.0, 0
    while time.monotonic() < end or k < 5:
        k += 1
        value = 8000.0 + k % 2
        probe.send(value)
        assert testkit.wait_for(lambda: poll() == value, 15.0), samples[-3:]
        received.append(polls[-1])
        testkit.wait_for(lambda: time.monotonic() - received[-1] >= 0.05 and poll() is not None,
                         1.0)

    def gap_s():
        return max(b - a for a, b in zip(polls, polls[1:]))

    def since_command(t_s):
        return t_s - max(r for r in received if r <= t_s)
    assert k >= 5 and {v for _, v in samples} <= {8000.0, 8001.0, 0.0}
    # Never 0 Pa while commands were arriving within the timeout.
    early = [(t, since_command(t)) for t, v in samples
             if v == 0.0 and since_command(t) < timeout_s - gap_s()]
    assert not early, (early, gap_s())
    # After the last command: 0 Pa once the timeout (and one check period) has passed.
    assert testkit.wait_for(lambda: poll() == 0.0, 15.0)
    fall_s = polls[-1]
    safe_s = since_command(fall_s)
    assert timeout_s - gap_s() <= safe_s <= timeout_s + check_period_s + 2 * gap_s() + 0.02, \
        (safe_s, gap_s())
    assert spin_until(lambda: probe.pressures[-1] < 80.0 and abs(probe.angles[-1]) < 0.01, 15.0)
    figures = (f'setpoint 0 Pa {safe_s:.3f} s after the last command; chamber < 1 % and angle'
               f' < 0.01 rad {time.monotonic() - (fall_s - safe_s):.3f} s')
    assert spin_until(lambda: (d := diagnostics_of(diagnostics)) is not None
                      and d[2]['command_timed_out'] == 'true', 15.0)
    level, message, values = diagnostics_of(diagnostics)
    assert level == DiagnosticStatus.WARN and 'no command for 0.3 s' in message
    assert values['setpoint_pa'] == '0'
    assert values['safety_cap_pa'] == f'{NOMINAL_RATED_PRESSURE_PA:.6g}'
    assert spin_until(lambda: plant.simulator.command_pa == 5000.0 or probe.send(5000.0), 15.0)
    diagnostics.clear()
    assert spin_until(lambda: (d := diagnostics_of(diagnostics)) is not None
                      and d[2]['command_timed_out'] == 'false' or probe.send(5000.0), 15.0)
    level, _, values = diagnostics_of(diagnostics)
    assert level == DiagnosticStatus.OK and 0.0 < float(values['frame_rate_hz']) <= 30.0
    for key in ('frames_dropped', 'simulation_lag_s', 'last_command_clamped', 'command_age_s'):
        assert key in values
    log = capfd.readouterr().err
    # Once each; a stall longer than the timeout during the 20 Hz phase is one trip more.
    trips = log.count('no pressure command for 0.3 s')
    assert trips == log.count('pressure commands are back') >= 1, log
    assert trips == 1 or any(v == 0.0 for _, v in samples), log
    print(figures)


def test_plant_node_ignores_nan_and_clamps_out_of_range(ros_context):
    context, executor, spin_until = ros_context
    plant = start(context, executor, camera_rate_hz=20.0)
    probe = Probe(context, executor)
    assert spin_until(lambda: plant.simulator.command_pa == 5000.0 or probe.send(5000.0), 15.0)
    probe.send(math.nan)
    probe.send(math.inf)
    count = len(probe.angles)
    assert spin_until(lambda: len(probe.angles) > count + 2, 15.0)  # still publishing
    assert plant.simulator.command_pa == 5000.0
    probe.send(1e7)
    assert spin_until(lambda: plant.simulator.command_pa == NOMINAL_RATED_PRESSURE_PA, 15.0)
    probe.send(-50.0)
    assert spin_until(lambda: plant.simulator.command_pa == 0.0, 15.0)


def test_plant_node_rejects_bad_parameters_and_applies_good_ones(ros_context):
    context, executor, spin_until = ros_context
    plant = start(context, executor, camera_rate_hz=20.0)
    probe = Probe(context, executor)
    before = plant.simulator.params
    bad = plant.set_parameters([Parameter('damping_ratio', value=-1.0)])[0]
    assert not bad.successful and bad.reason
    cross = plant.set_parameters_atomically([Parameter('regulator_min_pa', value=1e3),
                                              Parameter('regulator_max_pa', value=1e3)])
    assert not cross.successful and 'regulator_max_pa' in cross.reason
    assert plant.get_parameter('regulator_min_pa').value == 0.0
    assert plant.simulator.params == before
    good = plant.set_parameters([Parameter('encoding', value='bgr8'),
                                 Parameter('tube_delay_s', value=0.05)])[0]
    assert good.successful
    assert plant.simulator.params.tube_delay_s == 0.05
    probe.images.clear()
    assert spin_until(lambda: probe.images and probe.images[-1].encoding == 'bgr8', 15.0)


def test_plant_node_loads_parameters_from_yaml(ros_context, tmp_path):
    context, executor, spin_until = ros_context
    path = tmp_path / 'plant.yaml'
    path.write_text('plant:\n  ros__parameters:\n    width_px: 320\n    height_px: 240\n'
                    '    youngs_modulus_pa: 1.2e6\n    frame_id: cam\n')
    plant = PlantNode(context=context, cli_args=['--ros-args', '--params-file', str(path)])
    executor.add_node(plant)
    probe = Probe(context, executor)
    assert plant.simulator.params.actuator.youngs_modulus_pa == 1.2e6
    assert spin_until(lambda: probe.images, 15.0)
    image = probe.images[-1]
    assert (image.width, image.height, image.step, image.header.frame_id) == (320, 240, 960, 'cam')


def test_plant_node_refuses_to_start_with_invalid_override(ros_context):
    context, _, _ = ros_context
    with pytest.raises(Exception, match='regulator'):
        PlantNode(context=context, parameter_overrides=[
            Parameter('regulator_min_pa', value=50e3), Parameter('regulator_max_pa', value=10e3)])


def test_plant_node_shipped_config_matches_declared_defaults(ros_context):
    import pathlib

    import yaml

    from plant_sim.plant_node import SPECS
    path = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'plant.yaml'
    values = yaml.safe_load(path.read_text())['/**']['ros__parameters']
    assert set(values) == {spec.name for spec in SPECS}
    for spec in SPECS:
        assert values[spec.name] == pytest.approx(spec.default) if isinstance(
            spec.default, float) else values[spec.name] == spec.default
    context, executor, _ = ros_context
    plant = PlantNode(context=context, cli_args=['--ros-args', '--params-file', str(path)])
    executor.add_node(plant)
    assert plant.simulator.params.actuator.dead_zone_pa == 2000.0


def test_plant_node_every_parameter_is_documented():
    import pathlib

    from plant_sim.plant_node import SPECS
    docs = pathlib.Path(__file__).resolve().parents[3] / 'docs' / 'plant_sim.md'
    text = docs.read_text()
    missing = [spec.name for spec in SPECS if f'| `{spec.name}` |' not in text]
    assert not missing, f'not in docs/plant_sim.md: {missing}'


def test_plant_node_static_model_parameter_reaches_the_simulator():
    from plant_sim.plant_node import SPECS, build_parameters
    values = {spec.name: spec.default for spec in SPECS}
    assert build_parameters(values)[0].static_model == 'bellows'
    values['static_model'] = 'exact'
    assert build_parameters(values)[0].static_model == 'exact'


def test_plant_node_publish_clock_drives_its_own_simulation_time(ros_context):
    import time

    import rclpy
    from rosgraph_msgs.msg import Clock
    context, executor, spin_until = ros_context
    # 5 Hz frames: at 2x each is rendered and sent at 10 Hz of wall time in this process
    # (20 Hz, 40 a second, held the plant under 0.91x for 30 s beside two CPU-bound
    # processes and two more test workers).
    frame_ns = 200_000_000
    plant = start(context, executor, camera_rate_hz=1e9 / frame_ns, publish_clock=True,
                  clock_rate_hz=100.0, real_time_factor=2.0, command_timeout_s=0.5)
    probe = Probe(context, executor)
    follower = rclpy.create_node('sim_time_follower', context=context, parameter_overrides=[
        Parameter('use_sim_time', value=True)])
    executor.add_node(follower)
    clocks = []
    # Deep: a stalled executor must not lose a /clock message in this process's queue.
    follower.create_subscription(Clock, '/clock', lambda m: clocks.append(
        m.clock.sec * 10**9 + m.clock.nanosec), DEEP_QOS)
    assert spin_until(lambda: len(probe.images) >= 5 and len(clocks) >= 20, 30.0)
    assert plant.get_parameter('use_sim_time').value is True
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in probe.images]
    # Frames exactly on the 200 ms grid of simulated time, the clock on its 10 ms grid.
    assert all(t % frame_ns == 0 and t > 0 for t in stamps)
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    assert all(t % 10_000_000 == 0 for t in clocks)
    assert all(b - a == 10_000_000 for a, b in zip(clocks, clocks[1:])), 'a clock step missing'
    assert stamps[-1] <= clocks[-1] + frame_ns
    # Whoever uses sim time follows the plant's clock, not the wall clock (its own /clock
    # subscription may be a message ahead of the test's: bounded by the plant's time).
    assert clocks[0] <= follower.get_clock().now().nanoseconds \
        <= plant.simulator.time_s * 1e9 + 1e3
    # Faster than real time, 2x asked: never more than that (one step of slack per
    # window); at least 1.05x in some 0.5 s window (late ticks slow it down on a loaded
    # machine: then a later window, up to 30 s).
    step_s, ratios = 0.01, []

    def window():
        wall0, sim0 = time.monotonic(), plant.simulator.time_s
        spin_until(lambda: time.monotonic() - wall0 >= 0.5, 5.0)
        wall_s = time.monotonic() - wall0
        ratios.append(((plant.simulator.time_s - sim0) / wall_s, step_s / wall_s))
        return ratios[-1][0] > 1.05
    found = testkit.wait_for(window, 30.0)
    print('simulated/wall time in 0.5 s windows: '
          + ', '.join(f'{r:.2f}' for r, _ in ratios), file=sys.stderr)
    assert found, ratios
    assert all(r <= 2.0 + 2 * slack for r, slack in ratios), ratios
    # The command timeout counts simulated time too: one command, applied at a sim time;
    # 0 Pa at the first tick 0.5 s of simulated time later, whatever the wall clock did.
    assert spin_until(lambda: probe.command.get_subscription_count() > 0, 30.0)
    probe.send(6000.0)
    assert spin_until(lambda: plant.simulator.command_pa == 6000.0, 30.0)
    sent_s = plant.simulator.time_s
    assert spin_until(lambda: plant.simulator.command_pa == 0.0, 30.0)
    assert 0.5 - step_s <= plant.simulator.time_s - sent_s <= 0.5 + 2 * step_s, \
        plant.simulator.time_s - sent_s


def test_plant_node_compressed_only_while_subscribed_and_decodes_to_the_raw_frame(ros_context):
    import numpy as np
    from sensor_msgs.msg import CompressedImage

    from actuator_ros_utils.compressed_image import decode
    context, executor, spin_until = ros_context
    plant = start(context, executor, camera_rate_hz=20.0, compressed=True,
                  compressed_format='png')
    probe = Probe(context, executor)
    assert spin_until(lambda: len(probe.images) >= 3, 10.0)
    assert plant.status.frames_published >= 3
    assert plant.status.compressed_frames == 0  # nobody asked: nothing encoded
    compressed = []
    probe.node.create_subscription(CompressedImage, 'camera/image_raw/compressed',
                                   compressed.append, DEFAULT_QOS)
    assert spin_until(lambda: len(compressed) >= 2, 10.0)

    def stamp(m):
        return (m.header.stamp.sec, m.header.stamp.nanosec)
    raw = {stamp(m): m for m in probe.images}
    message = next(m for m in reversed(compressed) if stamp(m) in raw)
    assert message.format == 'rgb8; png compressed bgr8'
    assert message.header.frame_id == 'camera_optical_frame'
    decoded = decode(bytes(message.data), message.format)
    pixels = np.frombuffer(raw[stamp(message)].data, np.uint8).reshape(480, 640, 3)
    assert decoded.encoding == 'rgb8' and np.array_equal(decoded.pixels, pixels)  # lossless
    assert plant.set_parameters([Parameter('compressed_format', value='jpeg'),
                                 Parameter('jpeg_quality', value=80)])[0].successful
    compressed.clear()
    assert spin_until(lambda: compressed and 'jpeg' in compressed[-1].format, 15.0)
    assert compressed[-1].format == 'rgb8; jpeg compressed bgr8'
    jpeg = decode(bytes(compressed[-1].data), compressed[-1].format).pixels
    assert np.abs(jpeg.astype(int) - pixels.astype(int)).mean() < 2.0
    assert not plant.set_parameters([Parameter('jpeg_quality', value=0)])[0].successful
    assert plant.status.compressed_frames >= 3


def test_plant_node_actuator_file_values_are_read_back_and_defaults_refused(ros_context,
                                                                            tmp_path):
    path = tmp_path / 'true.yaml'
    TABLE1.replace(youngs_modulus_pa=1.3e6, dead_zone_pa=2500.0).to_yaml(path)
    context, executor, _ = ros_context
    plant = start(context, executor, actuator_yaml=str(path))
    assert plant.get_parameter('youngs_modulus_pa').value == 1.3e6
    assert plant.get_parameter('dead_zone_pa').value == 2500.0
    assert plant.simulator.params.actuator.dead_zone_pa == 2500.0
    refused = plant.set_parameters([Parameter('dead_zone_pa', value=2000.0)])[0]
    assert not refused.successful and 'actuator_yaml' in refused.reason
    assert plant.set_parameters([Parameter('dead_zone_pa', value=3000.0)])[0].successful
    assert plant.simulator.params.actuator.dead_zone_pa == 3000.0
    assert plant.simulator.params.actuator.youngs_modulus_pa == 1.3e6


def test_plant_node_follows_someone_elses_clock_with_use_sim_time(ros_context, capfd):
    """Without publish_clock, use_sim_time: the plant runs on a /clock it does not own."""
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock

    from actuator_ros_utils.qos import CLOCK_PUB_QOS
    context, executor, spin_until = ros_context
    plant = start(context, executor, camera_rate_hz=20.0, use_sim_time=True)
    probe = Probe(context, executor)
    clock = probe.node.create_publisher(Clock, '/clock', CLOCK_PUB_QOS)
    now_ns = [1000 * 10**9]  # a bag recorded far from 0

    def tick():
        now_ns[0] += 10_000_000
        clock.publish(Clock(clock=Time(sec=now_ns[0] // 10**9, nanosec=now_ns[0] % 10**9)))
        return len(probe.images) >= 5
    assert spin_until(tick, 10.0)
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in probe.images]
    assert all(1000.0 < t <= now_ns[0] * 1e-9 for t in stamps)
    # The simulation runs with that clock from the first time it saw, skipping nothing.
    behind_s = now_ns[0] * 1e-9 - 1000.0 - plant.simulator.time_s
    assert 0.0 <= behind_s <= 0.15, behind_s  # the last tick or two, not 1000 s
    assert 'skipped ahead' not in capfd.readouterr().err



def test_plant_node_camera_latency_shows_the_state_d_frames_back(ros_context):
    """camera_latency_frames = 2: the image of tick k renders the true angle of tick k - 2.

    It carries that tick's capture stamp; ground truth stays current; no image before the
    pipeline holds a capture that old.
    """
    import numpy as np

    from plant_sim.camera import CameraRenderer
    context, _executor, _ = ros_context
    node = PlantNode(context=context, parameter_overrides=[
        Parameter('camera_latency_frames', value=2)])  # not spun: ticks driven by hand
    renderer = CameraRenderer(build_parameters({})[1], TABLE1.length_m)
    node.simulator.set_command(12000.0)
    ticks = []
    for k in range(8):
        node.simulator.advance(0.05)
        stamp, _dropped, angle, _pressure, capture, _force = node._render(
            1_000_000_000 + k * 50_000_000)
        ticks.append((stamp, angle, capture, node._frames.pixels.copy()))
    assert ticks[0][2] is None and ticks[1][2] is None  # pipeline filling: nothing published
    for k in range(2, 8):
        stamp, angle, capture, pixels = ticks[k]
        assert capture == ticks[k - 2][0]
        assert np.array_equal(pixels.reshape(480, 640, 3),
                              renderer.render(ticks[k - 2][1]).image)
        assert not np.array_equal(pixels.reshape(480, 640, 3), renderer.render(angle).image)
    assert node.simulator.angle_rad == ticks[-1][1]
    node.destroy_node()
    with pytest.raises(Exception):
        PlantNode(context=context, parameter_overrides=[
            Parameter('camera_latency_frames', value=9)])
