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

"""Grasps over DDS: plant (with an object), angle estimator and the controller in mode grasp.

The real executables, as a user starts them: `plant_sim plant` with a rigid
disc the tip meets head-on at 2 rad and a 10 Hz camera, `angle_estimator
estimator` on its images, and `operator_controller grasp` (or `controller
--ros-args -p mode:=grasp`, the same node) on the estimated angle and the
plant's chamber pressure. The test publishes the angle reference, the force
set points and the grasp switch, and records the true contact force
(plant/grip_force_true), the estimate, the contact flag, the commands and
the chamber pressure.

The grasp: contact within 0.3 s of touch (touch = the first true-force
sample > 0; both sampled at 10 Hz, so the figure has a 0.1 s resolution),
each force step within +-5 % after 1.0 s, the estimate within 10 % of the
true force, a set point above the force limit held at the limit, released to
0 N. The safety cases of docs/safety.md in grasp mode: the controller killed
(SIGKILL) or stopped (SIGINT) mid-grip, the estimator killed mid-grip, the
object removed mid-grip. In every run every command is in [0, p_max_pa].
Figures printed (docs/grip.md).
"""

import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from std_msgs.msg import Bool, Float64

from actuator_model import TABLE1
from actuator_model.grip import head_on_disc
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA
from actuator_ros_utils.executables import resolve_executable
from testkit import stop_process
from actuator_ros_utils.qos import REFERENCE_PUB_QOS, STATE_PUB_QOS, STATE_SUB_QOS

pytestmark = pytest.mark.process

FORCE_STEPS_N = (0.3e-3, 0.5e-3)
HOLD_S = 3.0
FORCE_LIMIT_N = 0.5e-3
#: A set point above the force limit: the grasp holds the limit.
ABOVE_LIMIT_N = 0.7e-3
CONTACT_RAD = 2.0
REPEAT_S = 0.2      # the probe's requests go out again this often [s]
#: How long after the contact flag the true force may take to show a touch [s]: the
#: contact comes within 0.3 s of it, either way, both sampled at 10 Hz.
TOUCH_WAIT_S = 3.0
#: Approaches at most, when a starved loop's watchdog abandoned one (test_grasp_over_dds).
APPROACHES = 3
#: The estimate a step ends with: the mean of its last this many samples (0.5 s at 10 Hz).
ESTIMATE_SAMPLES = 5
#: The controller node in grasp mode, either way it can be started.
GRASP = ('operator_controller', 'grasp')
CONTROLLER_IN_GRASP_MODE = ('operator_controller', 'controller', '-p', 'mode:=grasp')


def _commands(namespace, controller=GRASP):
    obj = head_on_disc(CONTACT_RAD, 1e-3, TABLE1.length_m)
    ns = ['-r', f'__ns:={namespace}']
    package, executable, *extra = controller
    return {
        'plant': [resolve_executable('plant_sim', 'plant'), '--ros-args', *ns,
                  '-p', 'object_enabled:=true', '-p', f'object_along_m:={obj.centre_along_m}',
                  '-p', f'object_lateral_m:={obj.centre_lateral_m}',
                  '-p', f'object_radius_m:={obj.radius_m}'],
        'estimator': [resolve_executable('angle_estimator', 'estimator'), '--ros-args', *ns],
        'grasp': [resolve_executable(package, executable), '--ros-args', *ns, *extra,
                  '-p', f'grasp.force_limit_n:={FORCE_LIMIT_N}'],
    }


class _Record:
    def __init__(self, node, namespace):
        self.true, self.estimate, self.contact, self.commands = [], [], [], []
        self.pressures, self.angles = [], []
        for topic, kind, store in (('plant/grip_force_true', Float64, self.true),
                                   ('actuator/grip_force', Float64, self.estimate),
                                   ('actuator/contact', Bool, self.contact),
                                   ('actuator/pressure_cmd', Float64, self.commands),
                                   ('plant/pressure', Float64, self.pressures),
                                   ('plant/angle_true', Float64, self.angles)):
            node.create_subscription(kind, f'{namespace}/{topic}', lambda m, s=store: s.append(
                (time.monotonic(), float(m.data))), STATE_SUB_QOS)

    @staticmethod
    def between(samples, start, end=math.inf):
        return [(t, v) for t, v in samples if start <= t < end]


def _runs(times_s, gap_s):
    """[(first, last)] of the runs of sorted times_s whose neighbours are at most gap_s apart."""
    runs = []
    for t in times_s:
        if runs and t - runs[-1][1] <= gap_s:
            runs[-1] = (runs[-1][0], t)
        else:
            runs.append((t, t))
    return runs


def test_plant_stall_counts_the_gaps_beyond_the_period_inside_the_window():
    record = _Record.__new__(_Record)
    record.pressures = [(t, 0.0) for t in (0.0, 0.1, 0.2, 0.6, 0.7, 1.2)]
    assert _plant_stall_s(record, 0.0, 0.7) == pytest.approx(0.3)
    assert _plant_stall_s(record, 0.0) == pytest.approx(0.7)
    assert _plant_stall_s(record, 0.65, 0.75) == pytest.approx(0.0)


def test_runs_join_times_closer_than_the_gap():
    assert _runs([0.0, 0.1, 0.2, 0.6, 0.7, 1.5], 0.15) == [(0.0, 0.2), (0.6, 0.7), (1.5, 1.5)]
    assert _runs([], 0.15) == []


class _Graph:
    """The three processes in one namespace and the probe's publishers."""

    def __init__(self, ros_context, tmp_path, namespace, controller=GRASP):
        import rclpy
        self.context, executor, self.spin_until = ros_context
        self.node = rclpy.create_node('grasp_dds_probe', context=self.context)
        executor.add_node(self.node)
        self.namespace, self.tmp_path = namespace, tmp_path
        self.record = _Record(self.node, namespace)
        self.reference = self.node.create_publisher(
            Float64, f'{namespace}/actuator/angle_ref', REFERENCE_PUB_QOS)
        self.force_ref = self.node.create_publisher(
            Float64, f'{namespace}/actuator/grip_force_ref', STATE_PUB_QOS)
        self.grasp = self.node.create_publisher(Bool, f'{namespace}/actuator/grasp',
                                                STATE_PUB_QOS)
        # What the probe asks for, sent again every REPEAT_S as a user's command stream is:
        # the controller subscribes best effort (REP 2003), and a loaded machine can drop
        # the one message of a request (seen: no contact within 15 s).
        self.wanted, self._grasp_asked_s = {}, math.inf
        self.node.create_timer(REPEAT_S, self._send_wanted)
        self.processes, self.logs = {}, {}
        for name, argv in _commands(namespace, controller).items():
            self.logs[name] = open(tmp_path / f'{name}.log', 'w+')
            self.processes[name] = subprocess.Popen(
                argv, stdout=self.logs[name], stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL, env=dict(os.environ))

    def send(self, force_n=None, reference_rad=None, grasp=None):
        """Ask for a force [N], an angle reference [rad] and/or a grasp; kept and repeated."""
        for key, value in (('force', force_n), ('reference', reference_rad), ('grasp', grasp)):
            if value is not None:
                self.wanted[key] = value
        if grasp is not None:
            self._grasp_asked_s = time.monotonic()
        self._send_wanted()

    def _send_wanted(self):
        # A grasp ends when its contact is lost: a grasp request goes out again only until
        # the contact it asked for was made, or it would ask for a new grasp after that.
        if self.wanted.get('grasp') is True and any(
                v > 0.5 for t, v in self.record.contact if t >= self._grasp_asked_s):
            del self.wanted['grasp']
        if 'force' in self.wanted:
            self.force_ref.publish(Float64(data=float(self.wanted['force'])))
        if 'reference' in self.wanted:
            self.reference.publish(Float64(data=float(self.wanted['reference'])))
        if 'grasp' in self.wanted:
            self.grasp.publish(Bool(data=bool(self.wanted['grasp'])))

    def ready(self):
        record = self.record
        self.reference.publish(Float64(data=0.0))
        assert self.spin_until(lambda: len(record.commands) >= 10 and self.force_ref
                               .get_subscription_count() and self.grasp
                               .get_subscription_count(), 60.0), len(record.commands)

    def grip(self, force_n):
        """Grasp towards the contact angle + 1 rad; return once the true force is held."""
        self.ready()
        self.send(force_n=force_n, reference_rad=CONTACT_RAD + 1.0, grasp=True)
        true = self.record.true
        assert self.spin_until(lambda: true and abs(true[-1][1] - force_n) < 0.05 * force_n,
                               20.0), true[-3:]

    def hold(self, seconds):
        end = time.monotonic() + seconds
        self.spin_until(lambda: time.monotonic() > end, seconds + 2.0)

    def close(self, show=('grasp',)):
        for process in self.processes.values():
            stop_process(process)
        for name, log in self.logs.items():
            log.seek(0)
            text = log.read()
            log.close()
            if name in show:
                print(text[-3000:], file=sys.stderr)

    def watchdog_trips(self) -> int:
        """How often the grasp node's log says its angle watchdog sent the safe pressure."""
        return (self.tmp_path / 'grasp.log').read_text(errors='replace').count(
            'no plausible angle for')

    def commands_in_limits(self):
        values = [v for _, v in self.record.commands]
        return values and all(0.0 <= v <= NOMINAL_RATED_PRESSURE_PA for v in values)


def test_grasp_over_dds(ros_context, tmp_path):
    graph = _Graph(ros_context, tmp_path, '/grip')
    record = graph.record
    try:
        graph.ready()
        for attempt in range(1, APPROACHES + 1):
            start = time.monotonic()
            trips = graph.watchdog_trips()
            graph.send(force_n=FORCE_STEPS_N[0], reference_rad=CONTACT_RAD + 1.0, grasp=True)
            assert graph.spin_until(lambda: any(v > 0.5 for t, v in record.contact
                                                if t >= start), 15.0), 'no contact'
            contact_s = next(t for t, v in record.contact if t >= start and v > 0.5)
            touched = graph.spin_until(lambda: any(v > 0.0 for t, v in record.true
                                                   if t >= start), TOUCH_WAIT_S)
            if touched:
                touch_s = next(t for t, v in record.true if t >= start and v > 0.0)
                break
            # A contact without a touch is a false contact: a defect, unless the loop was
            # starved of angles meanwhile and its watchdog abandoned the grasp (seen beside
            # two CPU-bound processes: contact at 0.74 rad, the disc at 2 rad, no angle for
            # 0.56 s just after). That approach is printed and made again from rest.
            assert graph.watchdog_trips() > trips and attempt < APPROACHES, (
                'contact without a touch', record.contact[-3:], record.angles[-3:])
            print(f'approach {attempt}: contact at {contact_s - start:.2f} s without a touch, '
                  'the angle watchdog tripped (a starved loop): approach again',
                  file=sys.stderr)
            graph.send(reference_rad=0.0, grasp=False)
            assert graph.spin_until(lambda: record.angles and record.angles[-1][1] < 0.05
                                    and record.angles[-1][0] > contact_s + 1.0, 20.0), \
                record.angles[-3:]
        step_times = [contact_s]
        graph.hold(contact_s + HOLD_S - time.monotonic())
        for force in (*FORCE_STEPS_N[1:], ABOVE_LIMIT_N):
            step_times.append(time.monotonic())
            graph.send(force_n=force)
            graph.hold(HOLD_S)
        release_s = time.monotonic()
        graph.send(reference_rad=0.0, grasp=False)
        graph.hold(2.0)
        assert all(p.poll() is None for p in graph.processes.values())
    finally:
        graph.close()
    delay = contact_s - touch_s
    print(f'over DDS: approach {contact_s - start:.2f} s, contact {delay:.2f} s after touch',
          file=sys.stderr)
    ends = (*step_times[1:], release_s)
    for force, begin, end in zip((*FORCE_STEPS_N, FORCE_LIMIT_N), step_times, ends):
        true = np.array(_Record.between(record.true, begin, end)).reshape(-1, 2)
        # The estimate at the end of the step: its last samples received in the step (a
        # starved loop may send none in the last 0.5 s of it).
        estimate = np.array(_Record.between(record.estimate, begin + 1.0, end)[
            -ESTIMATE_SAMPLES:]).reshape(-1, 2)
        settled = true[true[:, 0] >= begin + 1.0, 1]
        assert settled.size and estimate.size, (
            f'{force} N over [{begin:.2f}, {end:.2f}] s: {settled.size} true force and '
            f'{len(estimate)} estimate samples received after its first 1 s')
        outside = np.abs(true[:, 1] - force) > 0.05 * force
        settle = 0.0 if not outside.any() else true[np.flatnonzero(outside)[-1], 0] - begin
        print(f'  {force * 1e3:.2f} mN: settled (+-5 %) after {settle:.2f} s, true '
              f'{settled.min() * 1e3:.4f} .. {settled.max() * 1e3:.4f} mN, estimate '
              f'{estimate[:, 1].mean() * 1e3:.4f} mN', file=sys.stderr)
        assert np.all(np.abs(settled - force) <= 0.05 * force), (force, settled)
        assert abs(estimate[:, 1].mean() - settled[-5:].mean()) <= 0.10 * force
    assert 0.0 <= delay <= 0.3 + 0.1, delay   # + one 10 Hz sample of the true force
    # The set point above the limit is held at the limit (the estimate's model error aside).
    assert max(v for _, v in record.true) <= 1.05 * FORCE_LIMIT_N
    assert graph.commands_in_limits()
    released = _Record.between(record.true, release_s + 1.5)
    assert released and all(v == 0.0 for _, v in released)


def _plant_stall_s(record, start_s, end_s=math.inf):
    """Seconds the plant's 0.1 s publishing was held up between start_s and end_s.

    A starved plant (the loaded machine) publishes nothing for a while and checks its
    timeout late: that stall is the machine's, not the contract's. Every gap beyond the
    period counts (a loaded run saw two).
    """
    times = [start_s] + [t for t, _ in record.pressures if start_s < t < end_s]
    if end_s < math.inf:
        times.append(end_s)
    return sum(max(0.0, b - a - 0.1) for a, b in zip(times, times[1:]))


def _vented_after(record, since_s):
    """Return the seconds from since_s to the last chamber pressure, and the plant's stalls."""
    return record.pressures[-1][0] - since_s, _plant_stall_s(record, since_s)


def test_controller_in_grasp_mode_killed_mid_grip_vents_the_chamber(ros_context, tmp_path):
    """SIGKILL of the controller (mode grasp) holding 0.5 mN: the chamber vents.

    The plant's command timeout (0.5 s) brings the setpoint to 0 Pa; the
    chamber and the force follow.
    """
    graph = _Graph(ros_context, tmp_path, '/grip_kill', CONTROLLER_IN_GRASP_MODE)
    record = graph.record
    try:
        graph.grip(0.5e-3)
        held_pa = record.pressures[-1][1]
        graph.processes['grasp'].kill()
        killed_s = time.monotonic()
        graph.processes['grasp'].wait(timeout=10.0)
        assert graph.spin_until(lambda: record.pressures[-1][1] < 0.01 * held_pa
                                and record.true[-1][1] == 0.0, 5.0), record.pressures[-3:]
        vented_s, stall_s = _vented_after(record, killed_s)
        last_command_s = record.commands[-1][0] - killed_s
    finally:
        graph.close(show=())
    print(f'controller (mode grasp) killed holding {held_pa:.0f} Pa: chamber below 1 % and no '
          f'force after {vented_s:.2f} s (last command {last_command_s:.2f} s, plant stalled '
          f'{stall_s:.2f} s)', file=sys.stderr)
    # the plant's timeout 0.5 s + its 0.1 s check + 1 % of the 50 ms regulator lag (0.25 s)
    # + one frame (0.1 s) = 0.95 s
    assert last_command_s < 0.2 and vented_s - stall_s <= 1.0
    assert graph.commands_in_limits()


def test_grasp_stopped_mid_grip_sends_zero(ros_context, tmp_path):
    """SIGINT of the grasp node holding 0.5 mN: its last command is 0 Pa, the chamber follows."""
    graph = _Graph(ros_context, tmp_path, '/grip_int')
    record = graph.record
    try:
        graph.grip(0.5e-3)
        held_pa = record.pressures[-1][1]
        graph.processes['grasp'].send_signal(2)
        stopped_s = time.monotonic()
        assert graph.processes['grasp'].wait(timeout=10.0) == 0
        assert graph.spin_until(lambda: record.commands[-1][1] == 0.0
                                and record.pressures[-1][1] < 0.01 * held_pa, 5.0)
        zero_s = next(t for t, v in record.commands if t >= stopped_s and v == 0.0) - stopped_s
        vented_s, stall_s = _vented_after(record, stopped_s)
    finally:
        graph.close(show=())
    print(f'grasp stopped (SIGINT) holding {held_pa:.0f} Pa: 0 Pa on the wire after '
          f'{zero_s:.3f} s, chamber below 1 % after {vented_s:.2f} s', file=sys.stderr)
    # 0 Pa is sent at once on the stop (run_node's on_shutdown); the chamber follows with the
    # regulator's lag (1 % after 5 time constants, 0.25 s) and a frame or two.
    assert zero_s < 1.0 and vented_s - stall_s <= 1.0
    assert graph.commands_in_limits()


def test_estimator_killed_mid_grip_the_watchdog_sends_zero(ros_context, tmp_path):
    """SIGKILL of the angle estimator while the grasp holds 0.5 mN: 0 Pa from the watchdog.

    The controller's watchdog (0.5 s without an angle) sends 0 Pa; the
    chamber follows.
    """
    graph = _Graph(ros_context, tmp_path, '/grip_blind')
    record = graph.record
    try:
        graph.grip(0.5e-3)
        held_pa = record.pressures[-1][1]
        graph.processes['estimator'].kill()
        killed_s = time.monotonic()
        graph.processes['estimator'].wait(timeout=10.0)
        assert graph.spin_until(lambda: record.commands[-1][1] == 0.0
                                and record.pressures[-1][1] < 0.01 * held_pa, 5.0)
        zero_t = next(t for t, v in record.commands if t >= killed_s and v == 0.0)
        # The watchdog counts from the last angle the controller got, which its last
        # command before the zero answered (the commands follow the angles).
        last_t = max(t for t, v in record.commands if t < zero_t and v > 0.0)
        assert graph.processes['grasp'].poll() is None
    finally:
        graph.close()
    blind_s, zero_s = zero_t - last_t, zero_t - killed_s
    # What the same run measured of the machine: the plant's 10 Hz publishing held up.
    stall_s = _plant_stall_s(record, last_t, zero_t)
    print(f'estimator killed mid-grip: 0 Pa from the controller after {zero_s:.2f} s, '
          f'{blind_s:.2f} s after its last angle (plant stalled {stall_s:.2f} s)',
          file=sys.stderr)
    # the watchdog's 0.5 s + its timer (0.1 s) + 0.3 s for a loaded machine's callbacks
    assert blind_s - stall_s <= 0.5 + 0.1 + 0.3
    assert graph.commands_in_limits()


def test_object_removed_mid_grip_no_runaway(ros_context, tmp_path):
    """The object vanishes while the grasp holds 0.3 mN: no runaway to the limit.

    (The plant's parameter object_enabled goes false.) The contact is lost,
    the grasp vents and goes back to tracking the angle reference; no command
    runs to the pressure limit, the angle ends at the reference.
    """
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    graph = _Graph(ros_context, tmp_path, '/grip_gone')
    record = graph.record
    try:
        graph.grip(0.3e-3)
        client = AsyncParameterClient(graph.node, f'{graph.namespace}/plant')
        assert client.wait_for_services(10.0)
        future = client.set_parameters([Parameter('object_enabled', value=False)])
        assert graph.spin_until(future.done, 10.0) and future.result().results[0].successful
        removed_s = time.monotonic()
        graph.hold(6.0)
        if graph.watchdog_trips():
            # A loop starved of angles went to 0 Pa meanwhile (its watchdog, by design; seen
            # twice in the 6 s beside two CPU-bound processes): it must still come back to
            # the reference once the angles do.
            print(f'the angle watchdog tripped {graph.watchdog_trips()} times after the '
                  'removal: waiting for the reference', file=sys.stderr)
            graph.spin_until(lambda: record.angles and abs(
                record.angles[-1][1] - (CONTACT_RAD + 1.0)) < 0.05, 30.0)
        assert all(p.poll() is None for p in graph.processes.values())
    finally:
        graph.close()
    after = _Record.between(record.commands, removed_s)
    lost_s = next(t for t, v in _Record.between(record.contact, removed_s) if v < 0.5)
    vent_s = next(t for t, v in after if v == 0.0)
    angles = [v for _, v in _Record.between(record.angles, removed_s)]
    peak_pa = max(v for _, v in after)
    print(f'object removed mid-grip: contact lost after {lost_s - removed_s:.2f} s, 0 Pa after '
          f'{vent_s - removed_s:.2f} s; afterwards peak command {peak_pa:.0f} Pa (limit '
          f'{NOMINAL_RATED_PRESSURE_PA:.0f} Pa), angle {max(angles):.2f} rad at most, '
          f'{angles[-1]:.2f} rad at the end (reference {CONTACT_RAD + 1.0:g} rad)',
          file=sys.stderr)
    assert lost_s - removed_s <= 1.0 and vent_s - removed_s <= 1.0
    # No runaway: the command never stays near the limit (the way back from 0 Pa to the
    # reference may pass it: seen 15.5 kPa for one sample on a loaded machine, 3.89 rad at
    # most on the way), it ends well below it, and the angle at the reference.
    high = [t for t, v in after if v >= 0.95 * NOMINAL_RATED_PRESSURE_PA]
    longest_s = max((b - a for a, b in _runs(high, gap_s=0.15)), default=0.0)
    assert longest_s <= 0.5, (longest_s, high)
    assert after[-1][1] < 0.95 * NOMINAL_RATED_PRESSURE_PA, after[-5:]
    assert abs(angles[-1] - (CONTACT_RAD + 1.0)) < 0.1
    assert graph.commands_in_limits()
