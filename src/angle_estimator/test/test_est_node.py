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

"""The estimator node over real rclpy: frames in, angles and joint_states out, bad frames counted.

The peers are user code with default QoS (reliable, volatile, depth 10): a
default-QoS publisher of sensor_msgs/Image drives the estimator's raw
(serialized) best-effort subscription.
"""

import re

import cv2
import numpy as np
import pytest

from actuator_model import TABLE1
from actuator_ros_utils.compressed_image import DEFAULT_JPEG_QUALITY, encode
from angle_estimator import geometry
from plant_sim.camera import CameraParameters, CameraRenderer

DEFAULT_QOS = 10
STATUS = '/estimator: angle estimation'

pytestmark = pytest.mark.node

LOOKS = dict(noise_std=4.0, blur_sigma_px=1.0, illumination_gradient=0.4)


def image_msg(image, encoding='rgb8', step=None, data=None, height=None, width=None,
              stamp_s=0.0):
    from sensor_msgs.msg import Image
    msg = Image()
    msg.header.stamp.sec, ns = divmod(int(round(stamp_s * 1e9)), 10**9)
    msg.header.stamp.nanosec = ns
    msg.height = image.shape[0] if height is None else height
    msg.width = image.shape[1] if width is None else width
    msg.encoding = encoding
    msg.step = image.shape[1] * 3 if step is None else step
    msg.data = image.tobytes() if data is None else data
    return msg


class Rig:
    """An estimator node and a helper node with default-QoS peers on every topic."""

    def __init__(self, ros_context, **overrides):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rcl_interfaces.msg import Log
        from rclpy.parameter import Parameter
        from rclpy.qos import DurabilityPolicy, QoSProfile
        from sensor_msgs.msg import CompressedImage, Image, JointState
        from std_msgs.msg import Float64, UInt64

        from angle_estimator.estimator_node import EstimatorNode

        context, executor, self.spin_until = ros_context
        self.node = EstimatorNode(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in overrides.items()])
        helper = rclpy.create_node('est_test_helper', context=context)
        executor.add_node(self.node)
        executor.add_node(helper)
        self.nodes = (self.node, helper)
        compressed = overrides.get('image_transport') == 'compressed'
        self.pub = helper.create_publisher(CompressedImage if compressed else Image,
                                           'camera/image_raw' + ('/compressed' * compressed),
                                           DEFAULT_QOS)
        self.angles, self.rejected, self.joints, self.statuses, self.logs = [], [], [], [], []
        helper.create_subscription(Float64, 'actuator/angle',
                                   lambda m: self.angles.append(m.data), DEFAULT_QOS)
        helper.create_subscription(UInt64, 'angle_estimator/rejected_frames',
                                   lambda m: self.rejected.append(m.data), DEFAULT_QOS)
        helper.create_subscription(JointState, 'joint_states', self.joints.append, DEFAULT_QOS)
        helper.create_subscription(
            DiagnosticArray, '/diagnostics',
            lambda m: self.statuses.extend(s for s in m.status if s.name == STATUS), DEFAULT_QOS)
        # /rosout is transient local: a late match still gets every log line.
        helper.create_subscription(
            Log, '/rosout', lambda m: self.logs.append(m.msg) if m.name == 'estimator' else None,
            QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        assert self.spin_until(lambda: self.pub.get_subscription_count() >= 1, 10.0)

    def send(self, msg, until, timeout_s=10.0):
        """Publish until `until()` holds (best-effort frames may be lost: publish again)."""
        def once():
            self.pub.publish(msg)
            return self.spin_until(until, 0.3)
        return self.spin_until(once, timeout_s)

    def deliver(self, msg):
        """Publish until the node has received one more frame (exactly one, in order)."""
        stream = self.node.stream
        count = stream.received
        assert self.send(msg, lambda: stream.received > count), 'frame not received'

    def status(self, condition, timeout_s=5.0):
        """Return the node's first /diagnostics status from now on with condition(values)."""
        start = len(self.statuses)

        def found():
            return next((s for s in self.statuses[start:]
                         if condition({v.key: v.value for v in s.values}, s)), None)
        assert self.spin_until(found, timeout_s), f'no such status; last: {self.statuses[-1:]}'
        return found()


@pytest.fixture
def make_rig(ros_context):
    """Rig(**overrides) factory; its nodes are destroyed after the test.

    (Executor.shutdown forgets its nodes, so ros_context cannot destroy them;
    a node left alive keeps the /rosout registration of its name, and the
    next node of that name would log into the void.)
    """
    rigs = []

    def make(**overrides):
        rigs.append(Rig(ros_context, **overrides))
        return rigs[-1]
    yield make
    for made in rigs:
        for node in made.nodes:
            node.destroy_node()


@pytest.fixture
def rig(make_rig):
    return make_rig()


def _renderer(**kw):
    return CameraRenderer(CameraParameters(**{**LOOKS, **kw}), TABLE1.length_m)


def test_frames_in_angles_and_joint_states_out(rig):
    renderer = _renderer()
    # Stamped frames 0.1 s apart: joint_states carries the stamps and the velocity between them.
    for k, angle in enumerate((1.0, 1.2, -3.0, 5.5)):
        stamp_s = 100.0 + 0.1 * k
        before = len(rig.angles)
        msg = image_msg(renderer.render(angle).image, stamp_s=stamp_s)
        assert rig.send(msg, lambda: len(rig.angles) > before), f'no angle for {angle} rad'
        assert rig.angles[-1] == pytest.approx(angle, abs=0.02)
    assert rig.spin_until(lambda: rig.joints and rig.joints[-1].position[0] == rig.angles[-1])
    def t(joint):
        return joint.header.stamp.sec + joint.header.stamp.nanosec * 1e-9
    assert sorted({round(t(j), 6) for j in rig.joints}) == [100.0, 100.1, 100.2, 100.3]
    first = rig.joints[0]
    assert list(first.name) == ['bending_joint'] and list(first.effort) == []
    assert first.position[0] == pytest.approx(1.0, abs=0.02)
    assert list(first.velocity) == []  # nothing to tell a velocity from yet
    # Velocity: the difference of an estimate and the one before over their stamps.
    second = next(j for j in rig.joints if round(t(j), 6) == 100.1)
    before = rig.joints[rig.joints.index(second) - 1]
    velocity = (second.position[0] - before.position[0]) / (t(second) - t(before))
    assert second.velocity[0] == pytest.approx(velocity, rel=1e-9)
    assert velocity == pytest.approx(2.0, abs=0.4)  # (1.2 - 1.0) rad / 0.1 s
    assert rig.node.rejected_frames == 0


def test_bad_frames_are_counted_by_kind_and_good_ones_still_served(rig):
    renderer = _renderer()
    good = renderer.render(2.0).image
    small = _renderer(marker_radius_px=1.5).render(2.0).image
    # The tip hidden and a red disc inside the locus box but off the locus: no consistent tip.
    no_tip = good.copy()
    x, y = geometry.arc_tip_px((320.0, 370.0), 2.0, 250.0)
    cv2.circle(no_tip, (int(round(x)), int(round(y))), 10, (150, 150, 150), -1)
    cv2.circle(no_tip, (200, 200), 6, (220, 30, 30), -1)
    bad = {
        'unsupported encoding': image_msg(good[:, :, 0].copy(), encoding='mono8', step=640),
        'does not match height \\* step': image_msg(good, data=good.tobytes()[:-7]),
        'smaller than width \\* channels': image_msg(good, step=100,
                                                     data=good.tobytes()[:480 * 100]),
        'empty image': image_msg(good, height=0, width=0, step=0, data=b''),
        'truncated buffer': b'\x00\x01\x00\x00garbage',  # not an Image at all (raw bytes)
        'root marker not found': image_msg(np.full_like(good, 90)),
        'too small': image_msg(small),
        'off the locus': image_msg(no_tip),
    }
    for reason, msg in bad.items():
        # A late copy of the previous bad frame may come first: wait for this reason.
        assert rig.send(msg, lambda: re.search(reason, rig.node.last_rejection)), \
            (reason, rig.node.last_rejection)
    stats = rig.node.stream.stats
    assert stats.rejected >= len(bad) and stats.measured == 0
    assert stats.rejected_by_kind['image'] >= 5 and stats.rejected_by_kind['off_locus'] >= 1
    # Nothing was published for any of them; the count is on its topic, in /diagnostics
    # (by kind) and in a throttled warning.
    assert rig.angles == [] and rig.joints == []
    assert rig.spin_until(lambda: rig.rejected and rig.rejected[-1] == rig.node.rejected_frames)
    status = rig.status(lambda v, s: int(v['rejected off_locus']) >= 1)
    values = {v.key: v.value for v in status.values}
    assert int(values['frames rejected']) >= len(bad) and int(values['rejected image']) >= 5
    assert values['gate'].startswith('calibrated') and values['topic'] == '/camera/image_raw'
    assert any(log.startswith('frame rejected') for log in rig.logs)
    # And good frames are measured again, also after a further bad one.
    assert rig.send(image_msg(good), lambda: rig.angles)
    assert rig.angles[-1] == pytest.approx(2.0, abs=0.02)
    count = rig.node.rejected_frames
    assert rig.send(bad['empty image'], lambda: rig.node.rejected_frames > count
                    and 'empty image' in rig.node.last_rejection)
    assert rig.send(image_msg(renderer.render(-1.0).image), lambda: abs(rig.angles[-1] + 1.0)
                    < 0.02)


def test_bgra8_with_row_padding(rig):
    image = _renderer().render(4.0).image
    bgra = np.concatenate([image[:, :, ::-1], np.full(image.shape[:2] + (1,), 255, np.uint8)],
                          axis=2)
    padded = np.zeros((image.shape[0], image.shape[1] * 4 + 32), np.uint8)
    padded[:, :image.shape[1] * 4] = bgra.reshape(image.shape[0], -1)
    msg = image_msg(image, encoding='bgra8', step=padded.shape[1], data=padded.tobytes())
    assert rig.send(msg, lambda: rig.angles)
    assert rig.angles[-1] == pytest.approx(4.0, abs=0.02)


def test_lost_frames_give_one_warning_and_their_count(rig):
    """Gaps in the stamps (a graph without the Fast DDS profile loses frames) are counted."""
    image = _renderer().render(1.5).image
    plan = [k for k in range(26) if k not in (10, 11, 12, 20, 21)]  # 100 Hz, 3 + 2 missing
    warned_after = None
    for k in plan:
        rig.deliver(image_msg(image, stamp_s=50.0 + 0.01 * k))
        if k == 13:  # the first frame after the first gap
            assert rig.spin_until(lambda: any('lost' in log for log in rig.logs), 5.0), (
                rig.node.stream.lost, rig.node.stream.stamp_period.period_s, rig.logs[-3:])
            warned_after = [log for log in rig.logs if 'lost' in log]
    assert rig.node.stream.lost == 5 and rig.node.stream.stamp_period.gaps == 2
    status = rig.status(lambda v, s: v['frames lost'] == '5')
    assert {v.key: v.value for v in status.values}['gaps'] == '2'
    assert any(s.level == s.WARN and 'lost' in s.message for s in rig.statuses)
    # One warning for the whole run, naming the count and the Fast DDS profile.
    losses = [log for log in rig.logs if 'lost' in log]
    assert losses == warned_after and len(losses) == 1, losses
    assert losses[0].startswith('3 frame(s) lost') and 'Fast DDS profile' in losses[0]
    assert rig.node.measured_frames >= len(plan)  # (a frame published twice counts twice)


@pytest.mark.parametrize('encoding', ['rgb8', 'bgr8'])
def test_compressed_input_jpeg_at_the_default_quality_is_within_0_02_rad(make_rig, encoding):
    from sensor_msgs.msg import CompressedImage
    rig = make_rig(image_transport='compressed')
    renderer = _renderer(encoding=encoding)
    errors = []
    for k, angle in enumerate(np.linspace(-5.5, 5.5, 12)):
        image = renderer.render(float(angle)).image
        coded = encode(image, encoding, 'jpeg', jpeg_quality=DEFAULT_JPEG_QUALITY)
        msg = CompressedImage(format=coded.format, data=coded.data)
        msg.header.stamp.sec = 20 + k
        count = len(rig.joints)
        assert rig.send(msg, lambda: len(rig.joints) > count), f'no angle for {angle:.2f} rad'
        assert rig.joints[-1].header.stamp.sec == 20 + k
        errors.append(abs(rig.joints[-1].position[0] - angle))
    assert max(errors) <= 0.02, errors
    # A payload that is not what its format says is rejected, counted, and the stream goes on.
    junk = CompressedImage(format='rgb8; jpeg compressed bgr8', data=b'not a jpeg')
    assert rig.send(junk, lambda: 'do not start like a jpeg' in rig.node.last_rejection)
    assert rig.node.stream.stats.rejected_by_kind['image'] >= 1
    status = rig.status(lambda v, s: v['topic'] == '/camera/image_raw/compressed')
    assert int({v.key: v.value for v in status.values}['frames measured']) >= 12


def test_parameter_updates_validated_and_applied(rig):
    from rclpy.parameter import Parameter
    node = rig.node
    ok = node.set_parameters([Parameter('method', value='paper'),
                              Parameter('joint_name', value='arm1_bend')])
    assert all(r.successful for r in ok) and node.params.method == 'paper'
    for param, words in [(Parameter('method', value='magic'), 'one of hsv, paper'),
                         (Parameter('red_hue_min', value=200), 'out of range'),
                         (Parameter('blue_hue_min', value=150), 'only the red range may wrap'),
                         (Parameter('coarse_step', value=2.5), 'INTEGER'),
                         (Parameter('joint_name', value=' '), 'non-empty'),
                         (Parameter('image_transport', value='compressed'), 'read-only')]:
        result = node.set_parameters([param])[0]
        assert not result.successful and words in result.reason, result.reason
    assert node.params.method == 'paper' and node.params.blue_hue_min == 100
    assert node.get_parameter('blue_hue_min').value == 100
    assert node.settings.joint_name == 'arm1_bend' and node.settings.image_transport == 'raw'
    # The paper method now measures the frames, under the new joint name.
    assert rig.send(image_msg(_renderer().render(1.0).image), lambda: rig.joints)
    assert rig.angles[-1] == pytest.approx(1.0, abs=0.05)
    assert list(rig.joints[-1].name) == ['arm1_bend']


def test_overrides_from_a_params_file_and_a_bad_one(ros_context):
    from rclpy.parameter import Parameter

    from angle_estimator.estimator_node import EstimatorNode
    context, _, _ = ros_context
    node = EstimatorNode(context=context, parameter_overrides=[
        Parameter('straight_length_px', value=250.0), Parameter('base_axis_rad', value=0.5),
        Parameter('joint_name', value='bend')])
    assert node.params.straight_length_px == 250.0 and node.params.base_axis_rad == 0.5
    assert node.settings.joint_name == 'bend'
    node.destroy_node()  # (see make_rig)
    with pytest.raises(ValueError, match='blue_hue_min'):
        EstimatorNode(context=context, parameter_overrides=[
            Parameter('blue_hue_min', value=140), Parameter('blue_hue_max', value=120)])
