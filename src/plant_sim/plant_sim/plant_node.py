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

"""`ros2 run plant_sim plant`: the simulated actuator and its camera as a ROS 2 node.

Subscribes actuator/pressure_cmd (Float64, Pa). Per frame it advances the
PlantSimulator, renders into the outgoing image buffer and publishes
camera/image_raw (stamped with the capture time; also /compressed when
asked), plant/angle_true, plant/pressure and plant/grip_force_true (Float64,
the object's contact force [N], 0 without one; object_* parameters). No command for
command_timeout_s -> the setpoint falls to 0 Pa. Time: the node's ROS clock,
or with publish_clock the plant's own simulation time, published on /clock.
/diagnostics about once a second. The logic lives in plain modules
(dynamics, camera, parameters, sim_clock, plant_status); this file glues them.
"""

import collections
import sys

from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64

from actuator_model import ActuatorParameters
from actuator_model.overrides import effective_values, refused_update
from actuator_ros_utils import topics
from actuator_ros_utils.command_timeout import CommandTimeout
from actuator_ros_utils.diagnostics import DiagnosticsPublisher
from actuator_ros_utils.node_main import run_node
from actuator_ros_utils.parameters import (changed, declare_parameters,
                                           make_set_parameters_callback)
from actuator_ros_utils.qos import STATE_PUB_QOS, STATE_SUB_QOS

from .camera import CameraRenderer
from .clock_output import ClockOutput
from .dynamics import PlantSimulator
from .frame_output import FrameOutput
from .parameters import SPECS, build_parameters, node_settings
from .plant_status import PlantStatus
from .sim_clock import ClockFollower

SUMMARY = ('Simulated pneumatic bending actuator (regulator lag, tube delay, dead zone, '
           'bending dynamics) with a rendered camera.')
THROTTLE_S = 2.0
MAX_CATCH_UP_S = 5.0
SAFE_PRESSURE_PA = 0.0


class PlantNode(Node):
    """Holds a PlantSimulator and a CameraRenderer; publishes frames and ground truth."""

    def __init__(self, **kwargs):
        super().__init__('plant', **kwargs)
        self._values = declare_parameters(self, SPECS)
        path = self._values['actuator_yaml']
        self._file_actuator = ActuatorParameters.from_yaml(path) if path else None
        plant_params, camera_params = build_parameters(self._values, self._file_actuator)
        self._settings = s = node_settings(self._values)
        self._read_back(plant_params.actuator)
        self._plant = PlantSimulator(plant_params, on_warning=self.get_logger().warning)
        self._camera = CameraRenderer(camera_params, plant_params.actuator.length_m,
                                      plant_params.grip_object)
        self._frames = FrameOutput(self)
        self._frames.configure(camera_params, s)
        self._angle_pub = self.create_publisher(Float64, topics.ANGLE_TRUE, STATE_PUB_QOS)
        self._pressure_pub = self.create_publisher(Float64, topics.PRESSURE_TRUE, STATE_PUB_QOS)
        self._force_pub = self.create_publisher(Float64, topics.GRIP_FORCE_TRUE, STATE_PUB_QOS)
        self.create_subscription(Float64, topics.PRESSURE_CMD, self._on_command, STATE_SUB_QOS)
        self._timeout = CommandTimeout(s.command_timeout_s)
        self._status = PlantStatus(s.camera_rate_hz,
                                   s.real_time_factor if s.publish_clock else 1.0)
        self._sim_clock = self._timer = self._timeout_timer = self._pending = None
        self._captures = collections.deque()  # (stamp_ns, angle) of recent frames (latency)
        if s.publish_clock:
            # We are the clock, never waiting on /clock ourselves; our own node clock
            # (diagnostics) follows what we publish.
            self.set_parameters([Parameter('use_sim_time', value=True)])
            self._sim_clock = ClockOutput(self, s, self._on_sim_tick)
        else:
            self._follower = ClockFollower(self.get_clock().now().nanoseconds * 1e-9,
                                           MAX_CATCH_UP_S)
            self._start_timers()
        DiagnosticsPublisher(self, 'simulated plant', self._diagnostics, hardware_id=(
            f'simulated actuator on {self.resolve_topic_name(topics.PRESSURE_CMD)}'))
        self.add_on_set_parameters_callback(make_set_parameters_callback(SPECS, self._apply))
        self.get_logger().info(
            f'plant: E = {plant_params.actuator.youngs_modulus_pa:.4g} Pa, p_dead = '
            f'{plant_params.actuator.dead_zone_pa:.4g} Pa, camera {camera_params.width_px}x'
            f'{camera_params.height_px} {camera_params.encoding} at {s.camera_rate_hz:g} Hz, '
            f'command timeout {s.command_timeout_s:g} s'
            + (f', publishing /clock x{s.real_time_factor:g}' if s.publish_clock else ''))

    @property
    def simulator(self) -> PlantSimulator:
        return self._plant

    @property
    def status(self) -> PlantStatus:
        return self._status

    def _read_back(self, actuator):
        """Show the actuator in force in our parameters (the file's values, if one is used)."""
        changed = [Parameter(name, value=value) for name, value in
                   effective_values(actuator).items() if value != self._values[name]]
        if changed:
            self.set_parameters(changed)
            self._values.update({p.name: p.value for p in changed})

    def _start_timers(self):
        for timer in (self._timer, self._timeout_timer):
            if timer is not None:
                self.destroy_timer(timer)
        s = self._settings
        self._timer = self.create_timer(s.frame_period_s, self._on_tick)
        self._timeout_timer = self.create_timer(min(s.command_timeout_s / 5.0, 0.1),
                                                lambda: self._check_timeout(self._catch_up()))

    def _apply(self, updates: dict):
        updates = changed(updates, self._values)
        if not updates:
            return None   # the values in force (a dump loaded back): nothing to do
        values = dict(self._values, **updates)
        plant_params, camera_params = build_parameters(values, self._file_actuator)
        settings = node_settings(values)  # ValueError -> rejected, nothing changed
        refused = refused_update(updates, plant_params.actuator)
        if refused:
            return refused
        self._catch_up()
        self._pending = None  # rendered into the buffer that configure() may replace
        self._plant.retune(plant_params)
        if (camera_params != self._camera.params
                or plant_params.grip_object != self._camera.grip_object):
            self._camera = CameraRenderer(camera_params, plant_params.actuator.length_m,
                                          plant_params.grip_object)
        self._frames.configure(camera_params, settings)
        self._timeout.timeout_s = settings.command_timeout_s
        self._status.camera_rate_hz = settings.camera_rate_hz
        rate_changed = settings.camera_rate_hz != self._settings.camera_rate_hz
        timeout_changed = settings.command_timeout_s != self._settings.command_timeout_s
        self._values, self._settings = values, settings
        if self._sim_clock is not None:
            self._sim_clock.pacer.set_camera_rate(settings.camera_rate_hz)
        elif rate_changed or timeout_changed:
            self._start_timers()
        return None

    def _catch_up(self) -> int:
        """Advance the simulator to the node's time (bounded after a stall); that time [ns]."""
        if self._sim_clock is not None:
            now_ns = self._sim_clock.now_ns()
            self._advance_sim(now_ns)
            return now_ns
        now_ns = self.get_clock().now().nanoseconds
        skipped = self._follower.skipped_s
        self._plant.advance(self._follower.advance_s(now_ns * 1e-9, self._plant.time_s))
        if self._follower.skipped_s > skipped:
            self.get_logger().warning(f'simulation more than {MAX_CATCH_UP_S:g} s behind the '
                                      'clock; skipped ahead', throttle_duration_sec=THROTTLE_S)
        return now_ns

    def _check_timeout(self, now_ns: int):
        if self._timeout.check(now_ns * 1e-9) == 'timeout':
            self._plant.set_command(SAFE_PRESSURE_PA)
            self.get_logger().warning(
                f'no pressure command for {self._timeout.timeout_s:g} s: setpoint set to the '
                f'safe pressure ({self._plant.command_pa:g} Pa) until commands are back')

    def _on_command(self, msg: Float64):
        try:
            now_ns = self._catch_up()
            status = self._plant.set_command(msg.data)
            self._status.command(status.clamped, status.ignored, now_ns * 1e-9)
            if status.ignored:
                self.get_logger().warning(
                    f'ignoring non-finite pressure command {msg.data!r}; keeping '
                    f'{status.setpoint_pa:.6g} Pa', throttle_duration_sec=THROTTLE_S)
                return
            if status.clamped:
                self.get_logger().warning(
                    f'pressure command {msg.data:.6g} Pa outside the regulator range; '
                    f'clamped to {status.setpoint_pa:.6g} Pa', throttle_duration_sec=THROTTLE_S)
            if self._timeout.command(now_ns * 1e-9) == 'resumed':
                self.get_logger().info(f'pressure commands are back: setpoint '
                                       f'{status.setpoint_pa:.6g} Pa')
        except Exception as exc:  # noqa: BLE001 - a callback must never take the node down
            self.get_logger().error(f'pressure command failed: {exc}',
                                    throttle_duration_sec=THROTTLE_S)

    def _on_tick(self):
        try:
            now_ns = self._catch_up()  # the frame shows the plant at this time
            self._check_timeout(now_ns)
            self._publish(*self._render(now_ns))
        except Exception as exc:  # noqa: BLE001
            self.get_logger().error(f'simulation tick failed: {exc}',
                                    throttle_duration_sec=THROTTLE_S)

    def _on_sim_tick(self):
        try:
            now_ns = self._sim_clock.tick()
            self._advance_sim(now_ns)
            self._sim_clock.publish(now_ns)
            if self._pending is not None:
                self._publish(*self._pending)
                self._pending = None
            self._check_timeout(now_ns)
        except Exception as exc:  # noqa: BLE001
            self.get_logger().error(f'simulation tick failed: {exc}',
                                    throttle_duration_sec=THROTTLE_S)

    def _advance_sim(self, t_ns: int):
        """Advance the physics to t_ns, rendering a frame due on the way at its time.

        The frame is published by the next tick, after the /clock message that reaches its
        time.
        """
        frame_ns = self._sim_clock.pacer.due_frame(t_ns)
        if frame_ns is not None:
            self._plant.advance(max(frame_ns * 1e-9 - self._plant.time_s, 0.0))
            self._pending = self._render(frame_ns)
        self._plant.advance(max(t_ns * 1e-9 - self._plant.time_s, 0.0))

    def _render(self, stamp_ns: int):
        angle, pressure = self._plant.angle_rad, self._plant.pressure_pa
        # Camera latency: the image shows (and is stamped at) the capture d frames back.
        # While the pipeline fills (fewer than d earlier frames) no image is published.
        captures = self._captures
        latency = self._settings.camera_latency_frames
        captures.append((stamp_ns, angle))
        while len(captures) > latency + 1:
            captures.popleft()
        force = self._plant.grip_force_n
        if len(captures) <= latency:
            return stamp_ns, False, angle, pressure, None, force
        capture_ns, shown = captures[0]
        frame = self._camera.render_into(shown, self._frames.pixels)
        return stamp_ns, frame.dropped, angle, pressure, capture_ns, force

    def _publish(self, stamp_ns: int, dropped: bool, angle: float, pressure: float,
                 capture_ns: int, force: float = 0.0):
        """capture_ns: stamp of the image (camera latency); None: no image yet."""
        if capture_ns is not None:
            self._status.frame(stamp_ns * 1e-9, dropped)
        if capture_ns is not None and not dropped:
            self._frames.publish(capture_ns)  # first: the loop's latency starts here
        self._angle_pub.publish(Float64(data=float(angle)))
        self._pressure_pub.publish(Float64(data=float(pressure)))
        self._force_pub.publish(Float64(data=float(force)))
        compressed = None if dropped or capture_ns is None else self._frames.publish_compressed()
        if compressed is not None:
            self._status.compressed(*compressed)

    def _diagnostics(self):
        if self._sim_clock is not None:
            now_s, lag_s, skipped_s = self._sim_clock.now_ns() * 1e-9, self._sim_clock.lag_s(), 0
        else:
            now_s = self.get_clock().now().nanoseconds * 1e-9
            lag_s = self._follower.lag_s(now_s, self._plant.time_s)
            skipped_s = self._follower.skipped_s
        level, message, values = self._status.report(
            now_s, lag_s=lag_s, safety_cap_pa=self._plant.params.safety_cap_pa,
            setpoint_pa=self._plant.command_pa, timed_out=self._timeout.timed_out,
            command_age_s=self._timeout.age_s(now_s), timeout_s=self._timeout.timeout_s)
        values['time_skipped_s'] = skipped_s
        values['object'] = self._plant.params.grip_object is not None
        values['grip_force_true_n'] = self._plant.grip_force_n
        values['in_contact'] = self._plant.in_contact
        return level, message, values


def main(args=None):
    return run_node(PlantNode, 'ros2 run plant_sim plant', SUMMARY, SPECS, args)


if __name__ == '__main__':
    sys.exit(main())
