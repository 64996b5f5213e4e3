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

"""The controller node over real rclpy.

Bounded commands, bad angles, references, parameters, watchdog, start-up
grace, safe state on failure and shutdown, diagnostics.
"""

import math
import pathlib

import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import Float64

from operator_controller.controller import make_controller
from operator_controller.controller_node import ControllerNode

# The peers in these tests are user code with default QoS (reliable, volatile, depth 10).
DEFAULT_QOS = 10


def answer(angle, commands, spin_until, value):
    """Publish one angle [rad] and wait for the command it produces."""
    count = len(commands)
    angle.publish(Float64(data=value))
    assert spin_until(lambda: len(commands) > count, 5.0), f'no command for {value!r} rad'
    return commands[-1]


@pytest.fixture
def rig(ros_context):
    import rclpy
    context, executor, spin_until = ros_context

    def make(**overrides):
        node = ControllerNode(context=context, parameter_overrides=[
            Parameter(name, value=value) for name, value in overrides.items()])
        peer = rclpy.create_node('ctrl_test_peer', context=context)
        commands = []
        peer.create_subscription(Float64, 'actuator/pressure_cmd',
                                 lambda msg: commands.append(msg.data), DEFAULT_QOS)
        angle = peer.create_publisher(Float64, 'actuator/angle', DEFAULT_QOS)
        ref = peer.create_publisher(Float64, 'actuator/angle_ref', DEFAULT_QOS)
        executor.add_node(node)
        executor.add_node(peer)
        make.peer = peer
        spin_until(lambda: angle.get_subscription_count() and peer.count_publishers(
            'actuator/pressure_cmd'), 10.0)
        return node, commands, angle, ref, spin_until

    return make


@pytest.mark.node
def test_angle_in_bounded_pressure_out_and_nan_ignored(rig):
    node, commands, angle, ref, spin_until = rig(reference=3.0, watchdog_timeout_s=5.0)
    p_max = node.controller.params.max_pressure_pa
    for value in (0.0, 0.5, 1.5):
        answer(angle, commands, spin_until, value)
    assert all(0.0 <= c <= p_max for c in commands) and commands[-1] > 0.0
    count = len(commands)
    angle.publish(Float64(data=math.nan))
    angle.publish(Float64(data=math.inf))
    assert spin_until(lambda: node.supervisor.nonfinite == 2, 5.0)
    angle.publish(Float64(data=1.6))
    assert spin_until(lambda: len(commands) == count + 1, 5.0)  # NaN/inf published nothing


@pytest.mark.node
def test_reference_topic_out_of_range_is_rejected(rig):
    node, commands, angle, ref, spin_until = rig(reference=1.0, watchdog_timeout_s=5.0)
    ref.publish(Float64(data=7.0))
    ref.publish(Float64(data=-0.5))
    assert spin_until(lambda: node.rejected_references == 2, 5.0)
    assert node.reference_rad == 1.0
    ref.publish(Float64(data=2.5))
    assert spin_until(lambda: node.reference_rad == 2.5, 5.0)


@pytest.mark.node
def test_invalid_parameter_updates_are_rejected_and_change_nothing(rig):
    node, *_ = rig(watchdog_timeout_s=5.0)
    before = node.controller
    for name, value, reason in [
            ('K', 0.5, 'out of range'), ('kp', -1.0, 'out of range'),
            ('reference', 4.44, 'above the reachable maximum 4.4397 rad'),
            ('mode', 'pid', 'one of'), ('p_max_pa', 12e3, 'read-only'),
            ('k_ratio', 0.5, 'k_ratio must be > 0.5')]:
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful and reason in result.reason, (name, result.reason)
        assert node.controller is before
    ok = node.set_parameters([Parameter('mode', value='pi'), Parameter('pi_kp', value=500.0)])
    assert all(r.successful for r in ok)
    assert node.controller.params.mode == 'pi'
    assert node.controller.params.pi_kp == 500.0
    # Each alone is valid, all three are not (checked on the whole new parameter set): a
    # soft actuator with no dead zone has its clamp below the lowest command.
    assert node.set_parameters([Parameter('p_min_pa', value=2000.0)])[0].successful
    assert node.set_parameters([Parameter('youngs_modulus_pa', value=1e4)])[0].successful
    result = node.set_parameters([Parameter('dead_zone_pa', value=0.0)])[0]
    assert not result.successful and 'must be > p_min' in result.reason


@pytest.mark.node
def test_override_outside_range_refuses_to_start(ros_context):
    from rclpy.exceptions import ParameterException
    context, _, _ = ros_context
    with pytest.raises((ValueError, ParameterException), match='watchdog_timeout_s'):
        ControllerNode(context=context,
                       parameter_overrides=[Parameter('watchdog_timeout_s', value=-1.0)])
    with pytest.raises((ValueError, ParameterException), match='K'):
        ControllerNode(context=context, parameter_overrides=[Parameter('K', value=1e-3)])
    with pytest.raises(ValueError, match='k_ratio must be > 0.5'):  # the dataclass's rule
        ControllerNode(context=context, parameter_overrides=[Parameter('k_ratio', value=0.5)])


@pytest.mark.node
@pytest.mark.parametrize('mode', ['operator', 'pi'])
def test_watchdog_goes_safe_and_resumes_without_a_jump(rig, mode):
    node, commands, angle, ref, spin_until = rig(reference=3.0, watchdog_timeout_s=0.3,
                                                 mode=mode)
    for _ in range(20):
        answer(angle, commands, spin_until, 0.5)
    wound_up = commands[-1]
    assert wound_up > 1000.0
    assert spin_until(lambda: node.supervisor.watchdog_trips == 1, 5.0)
    assert spin_until(lambda: commands[-1] == 0.0, 5.0)
    resumed = answer(angle, commands, spin_until, 0.0)
    # Resumed bumplessly from the safe pressure (track), not from the wound-up state:
    # exactly what a fresh controller started at 0 Pa commands.
    fresh = make_controller(node.controller.params)
    fresh.set_sample_period(node.controller.period_s)
    fresh.track(0.0, 0.0, 3.0)
    assert resumed == pytest.approx(fresh.update(0.0, 3.0), abs=1e-6)
    if mode == 'pi':
        assert resumed < wound_up  # one integrator increment above 0 Pa, not the wound-up one


CONFIG = pathlib.Path(__file__).resolve().parent.parent / 'config'
SHIPPED_MODES = {'operator.yaml': 'operator', 'baseline_pi.yaml': 'pi',
                 'operator_paper_sim.yaml': 'paper_loop', 'operator_paper_loop.yaml': 'paper_loop'}


def test_every_shipped_config_is_covered():
    assert sorted(p.name for p in CONFIG.glob('*.yaml')) == sorted(SHIPPED_MODES)


@pytest.mark.node
@pytest.mark.parametrize('name', sorted(SHIPPED_MODES))
def test_shipped_config_is_loaded_by_the_node_and_takes_effect(ros_context, name):
    import yaml
    context, _, _ = ros_context
    path = CONFIG / name
    # The node refuses a key it does not declare (declare_parameters), so every key is one.
    node = ControllerNode(context=context, cli_args=['--ros-args', '--params-file', str(path)])
    try:
        given = yaml.safe_load(path.read_text())['/**']['ros__parameters']
        for key, value in given.items():
            assert node.get_parameter(key).value == value, key
        params = node.controller.params
        assert params.mode == SHIPPED_MODES[name] and params.actuator.dead_zone_pa == 2000.0
    finally:
        node.destroy_node()


@pytest.mark.node
def test_actuator_yaml_sets_the_nominal_model(ros_context, tmp_path):
    from actuator_model import TABLE1
    context, _, _ = ros_context
    path = tmp_path / 'actuator.yaml'
    TABLE1.replace(youngs_modulus_pa=1.2e6, dead_zone_pa=500.0).to_yaml(path)
    node = ControllerNode(context=context, parameter_overrides=[
        Parameter('actuator_yaml', value=str(path)), Parameter('dead_zone_pa', value=1500.0)])
    try:
        nominal = node.controller.params.actuator
        assert nominal.youngs_modulus_pa == 1.2e6  # from the file (parameter at its default)
        assert nominal.dead_zone_pa == 1500.0      # set explicitly: overrides the file
        # Back to its default would mean "as the file says" (500 Pa), not 2000 Pa: refused.
        result = node.set_parameters([Parameter('dead_zone_pa', value=2000.0)])[0]
        assert not result.successful and 'actuator_yaml' in result.reason
        assert node.controller.params.actuator.dead_zone_pa == 1500.0
    finally:
        node.destroy_node()


class _BrokenController:
    """Stands in for a controller with a bug: absurd, non-finite or failing outputs."""

    def __init__(self, outputs):
        self.outputs = list(outputs)

    def update(self, angle_rad, reference_rad, dt_s=None):
        value = self.outputs.pop(0)
        if isinstance(value, Exception):
            raise value
        return value

    def reset(self):
        pass

    def track(self, *args):
        pass


@pytest.mark.node
def test_published_command_stays_in_range_whatever_the_controller_computes(rig):
    node, commands, angle, ref, spin_until = rig(reference=3.0, watchdog_timeout_s=5.0)
    p_max = node.controller.params.max_pressure_pa
    node._controller = _BrokenController([1e9, -5e3, math.nan, ZeroDivisionError('x'), 1000.0])
    for _ in range(5):
        angle.publish(Float64(data=1.0))
    assert spin_until(lambda: len(commands) == 5, 5.0), commands
    # A failed step (non-finite command, exception) publishes the safe pressure at once,
    # never holds the previous command; the next good step resumes.
    assert commands == [p_max, 0.0, 0.0, 0.0, 1000.0]
    assert node.supervisor.step_failures == 2 and node.supervisor.state == 'running'


@pytest.mark.node
def test_absurd_angles_are_rejected_and_the_command_falls_to_zero(rig):
    node, commands, angle, ref, spin_until = rig(reference=3.0, watchdog_timeout_s=0.3)
    for _ in range(3):
        answer(angle, commands, spin_until, 0.5)
    assert commands[-1] > 1000.0
    held = len(commands)
    absurd = iter([1e307, -1e307, -1e10] * 1000)

    def feed_absurd():
        angle.publish(Float64(data=next(absurd)))
        return len(commands) > held
    # The absurd samples keep coming; they must not feed the watchdog.
    assert spin_until(feed_absurd, 10.0)
    assert commands[held:] == [0.0] and node.supervisor.watchdog_trips == 1
    assert node.supervisor.implausible >= 3 and node.supervisor.step_failures == 0
    assert answer(angle, commands, spin_until, 0.5) > 0.0  # resumed


@pytest.mark.node
def test_watchdog_waits_for_the_first_angle_within_the_grace_period(rig):
    import time
    start = time.monotonic()
    node, commands, angle, ref, spin_until = rig(reference=3.0, watchdog_timeout_s=0.05,
                                                 startup_grace_s=1.5)
    assert spin_until(lambda: commands, 10.0)
    waited_s = time.monotonic() - start
    # Many watchdog periods passed without a trip: only the grace period ends the wait.
    assert commands == [0.0] and waited_s >= 1.5
    assert node.supervisor.startup_timeouts == 1 and node.supervisor.watchdog_trips == 0
    angle.publish(Float64(data=0.0))
    assert spin_until(lambda: len(commands) == 2, 5.0)
    assert commands[1] > 1000.0  # the controller's first command, from its reset state


@pytest.mark.node
def test_a_late_controller_gets_the_latched_reference(ros_context):
    import rclpy
    from actuator_ros_utils.qos import REFERENCE_PUB_QOS
    context, executor, spin_until = ros_context
    runner = rclpy.create_node('ctrl_test_runner', context=context)
    executor.add_node(runner)
    ref = runner.create_publisher(Float64, 'actuator/angle_ref', REFERENCE_PUB_QOS)
    ref.publish(Float64(data=2.0))  # sent before any controller exists
    node = ControllerNode(context=context)
    executor.add_node(node)
    assert spin_until(lambda: node.reference_rad == 2.0, 10.0)


@pytest.mark.node
def test_on_shutdown_publishes_the_safe_pressure(rig):
    node, commands, angle, ref, spin_until = rig(reference=3.0, watchdog_timeout_s=5.0)
    assert answer(angle, commands, spin_until, 0.5) > 1000.0
    node.on_shutdown()
    assert spin_until(lambda: commands[-1] == 0.0, 5.0)
    assert node.supervisor.state == 'stopped'


@pytest.mark.node
def test_diagnostics_report_state_counters_estimate_and_the_measured_period(rig):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    node, commands, angle, ref, spin_until = rig(reference=3.0, watchdog_timeout_s=5.0,
                                                 sample_period_s=1.0)
    statuses = []
    rig.peer.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda msg: statuses.extend(msg.status), DEFAULT_QOS)
    import time
    sup = node.supervisor
    node.timing.watch.persist = 1  # warn at the first estimate (persistence: test_ctrl_scheduling)
    # A 3 Hz camera (at least 0.3 s apart however loaded the machine): slower than the
    # 0.25 s the operator controller was verified for.
    for value in (0.5, math.nan, 1e9, 0.6, 0.7, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8):
        seen, sent = sup.accepted + sup.nonfinite + sup.implausible, time.monotonic()
        angle.publish(Float64(data=value))
        assert spin_until(lambda: sup.accepted + sup.nonfinite + sup.implausible > seen and
                          time.monotonic() > sent + 0.3, 5.0)
    assert sup.accepted == 9
    assert node.timing.watch.warnings == 1 and node.timing.period_s > 0.3
    assert node.controller.period_s == node.timing.period_s  # scheduled on it, though outside

    def latest():
        return {kv.key: kv.value for kv in statuses[-1].values} if statuses else {}
    assert spin_until(lambda: latest().get('angles_accepted') == '9', 5.0)
    values = latest()
    assert statuses[-1].name.endswith('controller: control loop')
    assert statuses[-1].level == DiagnosticStatus.WARN  # the period is outside [10, 125] ms
    assert values['mode'] == 'operator' and values['state'] == 'running'
    assert float(values['reference_rad']) == 3.0 and float(values['last_command_pa']) > 0.0
    assert values['angles_rejected_nonfinite'] == '1'
    assert values['angles_rejected_implausible'] == '1'
    assert float(values['sample_period_s']) == 1.0
    assert float(values['measured_sample_period_s']) > 0.3
    assert values['sample_period_in_force_s'] == values['measured_sample_period_s']
    assert values['sample_period_valid'] == 'false' and values['valid_period_range_s'] == \
        '[0.01, 0.125]'
    loop = node.controller
    assert float(values['integral_pa']) == pytest.approx(loop.tracker.integral, rel=1e-5)
    assert int(values['rest_pairs']) == len(loop.rest_pairs)
    # The angle rested at 0.8 rad for more than settle_s: one level; A = 0, eq. 15's operator is 0.
    assert values['rest_levels'] == '1' and float(values['lipschitz_eq15']) == 0.0
    assert {'saturated', 'watchdog_trips', 'control_step_failures', 'sample_gaps',
            'samples_lost'} <= set(values)


@pytest.mark.node
def test_a_parameter_update_keeps_the_measured_period(rig):
    import time
    node, commands, angle, ref, spin_until = rig(reference=1.0, watchdog_timeout_s=5.0)
    state = {'next': 0.0, 'sent': 0}

    def camera():  # about 50 Hz, inside every mode's range
        if time.monotonic() >= state['next']:
            angle.publish(Float64(data=0.5))
            state['next'], state['sent'] = time.monotonic() + 0.02, state['sent'] + 1
        return node.timing.period_s is not None and state['sent'] >= 10
    assert spin_until(camera, 10.0)
    measured = node.timing.period_s
    assert node.controller.period_s == measured and 0.01 < measured < 0.125
    for mode in ('pi', 'paper_loop', 'operator'):
        assert node.set_parameters([Parameter('mode', value=mode)])[0].successful
        assert node.controller.params.mode == mode
        assert node.controller.period_s == measured  # not sample_period_s (0.1 s)
    assert node.timing.watch.warnings == 0
