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

"""Inject faults one at a time into real processes; assert the safe outcome, time it.

docs/safety.md has the index and the figures.

- Start-up errors (case 6) of every node executable but the controller (its own are in
  test_ctrl_process.py) and of the bag recorder and player: one line on stderr, a non-zero
  exit code, no traceback.
- Distractors of the marker colours (case 7) and unreadable frames, sent by the test to two
  real estimator processes (methods hsv and paper): no published angle is more than 0.05 rad
  off; a frame not measured is counted on angle_estimator/rejected_frames.
- One closed loop shared by the faults that follow (plant, estimator and controller as
  processes with their defaults, the 3.0 rad reference published as the runner does; each
  test first brings the loop back to tracking): the camera's image size changed at run time
  (case 2), the estimator killed (the controller's watchdog), the controller killed with
  SIGKILL (the plant's command timeout, case 1) and stopped with SIGINT (its 0 Pa at once,
  case 1), then a rogue publisher of 90 kPa and NaN commands (the plant's clamp and timeout).

Bounds: lower bounds are the mechanism (a timeout does not act long before it is due); upper
bounds add LOAD_SLACK_S to the design figure, which a loaded machine does not break. Times are
arrival times at the test's probe node (steady clock). The figures measured are printed
(pytest -s).
"""

import concurrent.futures
import contextlib
import math
import pathlib
import signal
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import Image
from std_msgs.msg import Float64, UInt64

from actuator_model import TABLE1
from actuator_ros_utils import topics
from actuator_ros_utils.command_timeout import MAX_TIMEOUT_S
from actuator_ros_utils.image_cdr import decode_image
from actuator_ros_utils.qos import IMAGE_PUB_QOS, REFERENCE_PUB_QOS, STATE_PUB_QOS
from operator_controller.node_parameters import DEFAULT_VALUES as CONTROLLER_DEFAULTS
from plant_sim.camera import DEFAULT_SCALE_PX_PER_M, CameraParameters, CameraRenderer, tip_px
from plant_sim.parameters import DEFAULTS as PLANT_DEFAULTS

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from fault_graph import NodeProcess, Probe, node_argv, stop_all  # noqa: E402
from testkit import longest_gap_s, send_until  # noqa: E402

WORKSPACE = HERE.parent
pytestmark = pytest.mark.process

#: slack on every upper time bound: scheduling on a loaded machine, never the mechanism (a
#: plant process stalled for 1.8 s once at load 4.5 on the two cores)
LOAD_SLACK_S = 3.0
#: slack on the lower bounds: the probe stamps a message when its callback runs, which can
#: lag behind the node that acts on the same message (0.03 s seen at load 3)
EARLY_SLACK_S = 0.2
#: both nodes check their timeout every min(timeout / 5, 0.1) s: 0.1 s with the defaults
#: (plant_node._start_timers, controller_node._restart_timer)
CHECK_PERIOD_S = 0.1


# ---- case 6: start-up errors -----------------------------------------------------------------

#: executables that take ROS arguments -> (package, executable, a parameter it declares,
#: its own arguments before --ros-args)
STARTUP_EXECUTABLES = {
    'plant': ('plant_sim', 'plant', 'camera_rate_hz', []),
    'estimator': ('angle_estimator', 'estimator', 'method', []),
    'camera': ('actuator_drivers', 'camera', 'device', []),
    'regulator': ('actuator_drivers', 'regulator', 'backend', []),
    'record': ('actuator_bags', 'record', 'use_sim_time', ['-o', '{tmp}/bag', '-a']),
    'play': ('actuator_bags', 'play', 'use_sim_time',
             [str(WORKSPACE / 'bags' / 'reference_paper')]),
}
#: start-up error (case 6) -> (ROS arguments, what the one line must name); {tmp}: a fresh
#: directory with the broken files, {param}: a parameter the executable declares
STARTUP_CASES = {
    'yaml syntax error': (['--params-file', '{tmp}/syntax.yaml'], 'syntax.yaml'),
    'params file not a mapping': (['--params-file', '{tmp}/list.yaml'], 'list.yaml'),
    'missing params file': (['--params-file', '{tmp}/missing.yaml'], 'missing.yaml'),
    'empty -p value': (['-p', '{param}:='], '{param}:='),
    'unknown ros argument': (['--nonsense'], '--nonsense'),
    'broken actuator_yaml': (['-p', 'actuator_yaml:={tmp}/actuator.yaml'], 'actuator.yaml'),
}
#: the executables a case applies to (actuator_yaml: the plant's true actuator)
STARTUP_APPLIES = {'broken actuator_yaml': ('plant',)}
#: The node executables parse their arguments in one place (actuator_ros_utils' run_node,
#: every case tested on its own in test_utils_node_main.py): the plant gets every case, the
#: other nodes the two that involve their own files and parameters; record and play parse
#: theirs themselves and get every case.
RUN_NODE_EXECUTABLES = ('estimator', 'camera', 'regulator')
RUN_NODE_CASES = ('yaml syntax error', 'empty -p value')
STARTUP_PARAMS = [
    pytest.param(exe, case, id=f'{exe}-{case}')
    for exe in STARTUP_EXECUTABLES for case in STARTUP_CASES
    if exe in STARTUP_APPLIES.get(case, STARTUP_EXECUTABLES)
    and (exe not in RUN_NODE_EXECUTABLES or case in RUN_NODE_CASES)]
STARTUP_TEST = 'test_a_start_up_error_is_one_line_and_a_non_zero_exit_code'


def _startup_run(exe, case, tmp):
    package, executable, param, own = STARTUP_EXECUTABLES[exe]
    tmp.mkdir()
    (tmp / 'syntax.yaml').write_text('/**:\n  ros__parameters: [1\n')
    (tmp / 'list.yaml').write_text('- 1\n')
    (tmp / 'actuator.yaml').write_text('{{{\n')
    argv = node_argv(package, executable) + [a.format(tmp=tmp) for a in own] + [
        '--ros-args', *[a.format(tmp=tmp, param=param) for a in STARTUP_CASES[case][0]]]
    return subprocess.run(argv, capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL)


@pytest.fixture(scope='module')
def startup_runs(request, tmp_path_factory):
    """Start the selected (executable, case) runs, four at a time: key -> future of its result.

    Each run is an interpreter importing rclpy: side by side they take a quarter of the
    time.
    """
    base = tmp_path_factory.mktemp('startup')
    keys = [(item.callspec.params['exe'], item.callspec.params['case'])
            for item in request.session.items
            if getattr(item, 'originalname', '') == STARTUP_TEST]
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        futures = {key: pool.submit(_startup_run, *key, base / f'{key[0]}_{k}')
                   for k, key in enumerate(keys)}
        concurrent.futures.wait(futures.values())
    return futures


@pytest.mark.parametrize('exe, case', STARTUP_PARAMS)
def test_a_start_up_error_is_one_line_and_a_non_zero_exit_code(startup_runs, exe, case):
    done = startup_runs[(exe, case)].result()
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert 'Traceback' not in done.stderr, done.stderr
    assert done.returncode > 0, (done.returncode, done.stderr)    # refused, not killed
    assert len(lines) == 1, done.stderr
    named = STARTUP_CASES[case][1].format(param=STARTUP_EXECUTABLES[exe][2])
    assert named in lines[0], lines[0]


# ---- case 7: distractors of the marker colours, over real estimator processes ---------------

#: true angles [rad] of the frames (both signs, small and large bends), one distractor each
DISTRACTOR_ANGLES_RAD = (-4.5, -3.0, -1.0, 0.5, 2.0, 3.0, 4.5)
DISTRACTOR_TOLERANCE_RAD = 0.05
DISTRACTOR_METHODS = ('hsv', 'paper')
#: distractor frames a method may reject (rejecting every frame must not pass)
MAX_REJECTED_FRACTION = 0.1
DISTRACTOR_TOPIC = '/distractors/image_raw'


def _distractors():
    """Map case name -> draw(rgb image), for both marker colours.

    The cases: a 70x40 box in a corner, a thin cable, a disc of the marker's size on the
    locus of tips, and more.
    """
    camera = CameraParameters()
    red, blue = camera.tip_rgb, camera.root_rgb
    radius = int(round(camera.marker_radius_px))
    length_px = CameraRenderer(camera, TABLE1.length_m).length_px

    def on_locus(angle_rad):
        x, y = tip_px(angle_rad, length_px, camera.base_px, camera.base_axis_rad)
        return int(round(x)), int(round(y))

    def disc(centre, colour):
        return lambda image: cv2.circle(image, centre, radius, colour, -1, cv2.LINE_AA)

    def box(corner0, corner1, colour):
        return lambda image: cv2.rectangle(image, corner0, corner1, colour, -1)

    def line(point0, point1, colour, thickness=3):
        return lambda image: cv2.line(image, point0, point1, colour, thickness, cv2.LINE_AA)

    return {
        'red box 70x40 top left': box((0, 0), (70, 40), red),
        'red cable across the bottom': line((0, 470), (639, 462), red),
        'red marker-sized disc on the locus at -2.0 rad': disc(on_locus(-2.0), red),
        'red marker-sized disc on the locus at 5.5 rad': disc(on_locus(5.5), red),
        'red diagonal line': line((0, 0), (639, 479), red),
        'blue disc near the root': disc((350, 380), blue),
        'blue line across': line((0, 440), (639, 440), blue),
    }


def _image_msg(image, encoding='rgb8', data=None, bytes_per_channel=1):
    return Image(height=image.shape[0], width=image.shape[1], encoding=encoding,
                 step=image.shape[1] * image.shape[2] * bytes_per_channel,
                 data=image.tobytes() if data is None else data)


def _distractor_frames():
    """Return [(what, true angle [rad] or None for a frame that must be rejected, Image)].

    Renders of plant_sim's default camera (the estimator's default calibration is that
    camera) with a distractor each, and two unreadable frames among them, each followed by
    a good one.
    """
    renderer = CameraRenderer(CameraParameters(noise_std=4.0, blur_sigma_px=1.0),
                              TABLE1.length_m)
    frames = []
    for name, draw in _distractors().items():
        for angle in DISTRACTOR_ANGLES_RAD:
            image = np.ascontiguousarray(renderer.render(angle).image)
            draw(image)
            frames.append((name, angle, _image_msg(image)))
    image = renderer.render(1.0).image
    frames.insert(10, ('unsupported encoding rgb16', None, _image_msg(
        image, 'rgb16', image.astype(np.uint16).tobytes(), bytes_per_channel=2)))
    frames.insert(20, ('data shorter than height x step', None, _image_msg(
        image, data=image.tobytes()[:image.size // 2])))
    return frames


class LockStep:
    """Send frames to estimator processes one at a time, the next once all answered this one.

    An answer is an angle (on /<ns>/actuator/angle) or a rejection (its running count on
    /<ns>/angle_estimator/rejected_frames). Stamps 1 s apart: the geometry gate's rate
    limit allows any move, each frame is judged on its own.
    """

    def __init__(self, probe, namespaces, topic):
        self.probe, self.namespaces, self.stamp_s = probe, namespaces, 100
        self.angles = {ns: probe.record(Float64, f'/{ns}/actuator/angle') for ns in namespaces}
        self.rejected = {ns: probe.record(UInt64, f'/{ns}/angle_estimator/rejected_frames')
                         for ns in namespaces}
        self.publisher = probe.publisher(Image, topic, IMAGE_PUB_QOS)
        self.base, self.frames = {}, 0

    def _answers(self, ns) -> int:
        return len(self.angles[ns]) + int(self.rejected[ns].last(0))

    def _send(self, msg) -> None:
        self.stamp_s += 1
        msg.header.stamp.sec = self.stamp_s
        self.publisher.publish(msg)

    def warm_up(self, msg, timeout_s=30.0) -> None:
        """Send `msg` each second until every estimator answered, then until answers stop.

        The first frames may reach a reader that has not matched the writer yet; sending
        goes on until no answer came for 0.5 s, so that no late answer to a copy is taken
        for the answer to the next frame.
        """
        def answered():
            return all(self._answers(ns) for ns in self.namespaces)

        def resend():
            self._send(msg)
            return self.probe.spin_until(answered, 1.0)
        assert self.probe.spin_until(lambda: answered() or resend(), timeout_s), \
            'the estimators never answered'
        seen = None
        while seen != [self._answers(ns) for ns in self.namespaces]:
            seen = [self._answers(ns) for ns in self.namespaces]
            self.probe.spin_for(0.5)
        self.base = {ns: (len(self.angles[ns]), int(self.rejected[ns].last(0)))
                     for ns in self.namespaces}

    def measure(self, msg) -> dict:
        """Send one frame; namespace -> its angle [rad], or None if it was rejected."""
        counts = {ns: len(self.angles[ns]) for ns in self.namespaces}
        self._send(msg)
        self.frames += 1
        assert self.probe.spin_until(lambda: all(
            self._answers(ns) >= sum(self.base[ns]) + self.frames for ns in self.namespaces),
            20.0), f'frame {self.frames} not answered'
        return {ns: self.angles[ns].last() if len(self.angles[ns]) > counts[ns] else None
                for ns in self.namespaces}

    def rejections(self, ns) -> int:
        return int(self.rejected[ns].last(0)) - self.base[ns][1]


@contextlib.contextmanager
def _stopped(processes):
    """Every process of the list stopped at the end of the block, whatever happened."""
    try:
        yield
    finally:
        stop_all(processes)


@pytest.fixture(scope='module')
def probe():
    """Give every test of the module the test process's one node (and DDS participant)."""
    probe = Probe('fault_probe')
    try:
        yield probe
    finally:
        probe.close()


def test_distractors_and_bad_frames_never_give_a_wrong_angle(probe, tmp_path):
    """Every published angle is within 0.05 rad of the truth for both methods.

    The bad frames are rejected and counted, and the frame after each is measured (the
    estimator recovers).
    """
    frames = _distractor_frames()
    warm_up = _image_msg(CameraRenderer(CameraParameters(), TABLE1.length_m).render(0.0).image)
    estimators = [NodeProcess(method, node_argv(
        'angle_estimator', 'estimator', '-r', f'__ns:=/{method}', '-p', f'method:={method}',
        '-r', f'/{method}/camera/image_raw:={DISTRACTOR_TOPIC}'), tmp_path).start()
        for method in DISTRACTOR_METHODS]
    with _stopped(estimators), probe.scope():
        lock_step = LockStep(probe, DISTRACTOR_METHODS, DISTRACTOR_TOPIC)
        assert probe.spin_until(lambda: lock_step.publisher.get_subscription_count() >= 2
                                or not all(e.alive for e in estimators), 30.0)
        assert all(e.alive for e in estimators), [e.output() for e in estimators]
        lock_step.warm_up(warm_up)
        results = [(name, truth, lock_step.measure(msg)) for name, truth, msg in frames]
        rejections = {m: lock_step.rejections(m) for m in DISTRACTOR_METHODS}
    wrong = []
    for m in DISTRACTOR_METHODS:
        errors = [(abs(got[m] - truth), name, truth) for name, truth, got in results
                  if truth is not None and got[m] is not None]
        refused = [(name, truth) for name, truth, got in results
                   if truth is not None and got[m] is None]
        bad = [(name, got[m]) for name, truth, got in results if truth is None]
        worst = max(errors)
        print(f'{m}: {len(errors)} angles, worst {worst[0]:.4f} rad ({worst[1]}, {worst[2]} '
              f'rad); {len(refused)} of {len(errors) + len(refused)} distractor frames '
              f'rejected {refused}; bad frames {bad}', file=sys.stderr)
        wrong += [(m, e) for e in errors if e[0] > DISTRACTOR_TOLERANCE_RAD]
        assert len(refused) <= MAX_REJECTED_FRACTION * len(errors), (m, refused)
        assert all(angle is None for _, angle in bad), (m, bad)
        assert rejections[m] == len(refused) + len(bad), (m, rejections[m])   # each counted
        after_bad = [results[k + 1][2][m] for k, r in enumerate(results) if r[1] is None]
        assert None not in after_bad, (m, after_bad)
    assert not wrong, wrong
    for estimator in estimators:
        assert estimator.process.returncode == 0 and 'Traceback' not in estimator.output()


# ---- the controller's side of the contract without a loop ----------------------------------

#: startup_grace_s for the test (default 10 s). Discovery between two participants that start
#: together took up to ~3 s here (a lost first announcement waits for the next one), and the
#: controller's 0 Pa is one message: the probe must be matched before it goes out.
GRACE_S = 5.0


def test_a_controller_that_never_gets_an_angle_sends_0_pa_once_after_its_grace(probe,
                                                                              tmp_path):
    """Check that with no estimator the controller sends one 0 Pa after startup_grace_s.

    Nothing for startup_grace_s, then one 0 Pa and a warning. Timed from
    the start of the controller's process: not before the grace; at the latest the grace
    after the probe matched its publisher (the node, and its grace, began before that: its
    start-up, which a loaded machine slows, measured in this run). If the probe matched only
    after the grace (a loaded machine: start-up and discovery), the 0 Pa may have gone out
    unseen: then again, in a namespace of its own, with twice the grace (up to 4 times).
    """
    for attempt, grace_s in enumerate((GRACE_S, 2 * GRACE_S, 4 * GRACE_S)):
        topic = f'/grace{attempt}/{topics.PRESSURE_CMD}'
        controller = NodeProcess(f'controller_grace{attempt}', node_argv(
            'operator_controller', 'controller', '-r', f'__ns:=/grace{attempt}', '-p',
            f'startup_grace_s:={grace_s}', '-p', 'reference:=3.0'), tmp_path)
        with _stopped([controller]), probe.scope():
            commands = probe.record(Float64, topic)
            controller.start()
            assert probe.spin_until(lambda: commands.subscription.get_publisher_count()
                                    or not controller.alive, 30.0), controller.output()
            matched_s = time.monotonic() - controller.started_s
            if matched_s >= grace_s:
                continue
            assert probe.spin_until(lambda: commands or not controller.alive, grace_s + 30.0), \
                controller.output()
            first_s = commands[0][0] - controller.started_s
            probe.spin_for(1.0)                 # and nothing after it
        break
    assert matched_s < grace_s, f'discovery took {matched_s:.1f} s: longer than the grace'
    print(f'no angle: 0 Pa {first_s:.3f} s after the controller process started (grace '
          f'{grace_s:g} s; the probe matched after {matched_s:.2f} s)', file=sys.stderr)
    assert commands.values() == [0.0]
    assert grace_s <= first_s <= matched_s + grace_s + CHECK_PERIOD_S + LOAD_SLACK_S
    assert 'is the estimator running' in controller.output()
    assert controller.process.returncode == 0


def test_an_error_that_escapes_a_callback_stops_the_node_with_0_pa(probe, tmp_path):
    """run_node's error path over a process: on_shutdown publishes 0 Pa, one line, exit 1.

    A test node (the project's nodes catch their own callback errors); the line goes to
    stderr.
    """
    from std_msgs.msg import Empty
    node = NodeProcess('raising', [sys.executable, str(HERE / 'fault_raising_node.py'),
                                   '--ros-args', '-r', '__ns:=/raising'], tmp_path)
    with _stopped([node]), probe.scope():
        commands = probe.record(Float64, f'/raising/{topics.PRESSURE_CMD}')
        fail = probe.publisher(Empty, '/raising/fail', 10)
        node.start()
        assert probe.spin_until(lambda: len(commands) >= 5 and fail.get_subscription_count()
                                or not node.alive, 30.0), node.output()
        # Sent until it takes (testkit.send_until: a one-shot trigger may be lost).
        sends = send_until(lambda: fail.publish(Empty()),
                           lambda: commands.last() == 0.0 or not node.alive,
                           probe.spin_until, 15.0)
        assert sends and (commands.last() == 0.0 or not node.alive)
        assert node.wait() == 1
        zero_s = commands.first_time(lambda p: p == 0.0, sends[0])
        sent_s = max(t for t in sends if t <= zero_s) if zero_s else sends[-1]
        probe.spin_for(0.2)
    output = node.output()
    print(f'an error in the spin loop: 0 Pa {zero_s - sent_s:.3f} s after the trigger',
          file=sys.stderr)
    assert commands.last() == 0.0 and zero_s - sent_s <= LOAD_SLACK_S
    assert output.count('raising: stopped by an error: RuntimeError: an error nobody caught') \
        == 1 and 'Traceback' not in output, output


# ---- one closed loop, faults one at a time ---------------------------------------------------

REFERENCE_RAD = 3.0           # the main job's: 13.3 kPa held with the default plant
REFERENCE_REPEAT_S = 0.5      # the experiment runner's
TRACK_BAND_RAD = 0.05         # "tracking": the true angle this close to the reference ...
TRACK_SAMPLES = 10            # ... for this many samples in a row (1 s at the 10 Hz camera)
RESUME_WITHIN_FRAMES = 3
ACCURACY_RAD = 0.05
#: the plant's command timeout while the chamber must empty on the controller's 0 Pa alone:
#: the longest the contract allows (MAX_TIMEOUT_S), longer than the waits it matters for
LONG_TIMEOUT_S = MAX_TIMEOUT_S
ROGUE_PA = 90e3               # above the plant's pressure limit (and the 60 kPa safety cap)
ROGUE_PERIOD_S = 0.05


def _statuses(msg):
    return {s.name: {kv.key: kv.value for kv in s.values} for s in msg.status}


class Loop:
    """Run plant, estimator and controller as processes with their defaults, closed over DDS.

    The probe publishes the 3.0 rad reference as the experiment runner does (latched, and
    again every 0.5 s) and records what the nodes publish.
    """

    NODES = {'plant': ('plant_sim', 'plant'), 'estimator': ('angle_estimator', 'estimator'),
             'controller': ('operator_controller', 'controller')}

    def __init__(self, probe, log_dir):
        self.probe = probe
        record = self.probe.record
        self.truth = record(Float64, topics.ANGLE_TRUE)
        self.chamber = record(Float64, topics.PRESSURE_TRUE)
        self.angles = record(Float64, topics.ANGLE)
        self.commands = record(Float64, topics.PRESSURE_CMD)
        self.rejected = record(UInt64, 'angle_estimator/rejected_frames')
        self.diagnostics = record(DiagnosticArray, topics.DIAGNOSTICS, value=_statuses)
        reference = self.probe.publisher(Float64, topics.ANGLE_REF, REFERENCE_PUB_QOS)

        def send_reference():
            reference.publish(Float64(data=REFERENCE_RAD))
        send_reference()
        self.probe.timer(REFERENCE_REPEAT_S, send_reference)
        self.nodes = {name: NodeProcess(name, node_argv(*exe), log_dir)
                      for name, exe in self.NODES.items()}

    def tracking(self) -> bool:
        """Tell whether the loop is closed and at the reference.

        The last samples of the true angle all arrived after the last (re)start, within the
        band, and a command came in the last 0.5 s.
        """
        started_s = max(n.started_s for n in self.nodes.values())
        recent = self.truth[-TRACK_SAMPLES:]
        return (len(recent) == TRACK_SAMPLES and recent[0][0] > started_s
                and all(abs(v - REFERENCE_RAD) <= TRACK_BAND_RAD for _, v in recent)
                and bool(self.commands) and self.commands[-1][0] > recent[-1][0] - 0.5)

    def ensure_tracking(self, timeout_s=60.0) -> None:
        """Start whatever is not running, then wait until the loop tracks the reference."""
        for node in self.nodes.values():
            if not node.alive:
                node.start()
        assert self.probe.spin_until(lambda: self.tracking() or not all(
            n.alive for n in self.nodes.values()), timeout_s) and self.tracking(), (
            f'no tracking: truth {self.truth.values()[-5:]}, commands '
            f'{self.commands.values()[-5:]}; ' + self.outputs())

    def rejections_since(self, since_s: float) -> int:
        """Frames the running estimator rejected after since_s (from its running count)."""
        started_s = self.nodes['estimator'].started_s
        before = [v for t, v in self.rejected if started_s < t <= since_s]
        after = self.rejected.values(since_s)
        return int(max(after)) - int(before[-1] if before else 0) if after else 0

    def plant_status_after(self, since_s: float) -> dict:
        """Return the first plant /diagnostics report that arrived after since_s (1 Hz)."""
        def report():
            return next((s for t, v in self.diagnostics if t > since_s
                         for name, s in v.items() if name.endswith('plant: simulated plant')),
                        None)
        assert self.probe.spin_until(report, 15.0), 'no plant diagnostics'
        return report()

    @contextlib.contextmanager
    def long_plant_timeout(self):
        """Hold the plant's command timeout at LONG_TIMEOUT_S meanwhile, then reset its default."""
        self.probe.set_parameters('/plant', command_timeout_s=LONG_TIMEOUT_S)
        try:
            yield
        finally:
            self.probe.set_parameters('/plant',
                                      command_timeout_s=PLANT_DEFAULTS['command_timeout_s'])

    def chamber_times(self, since_s: float, held_pa: float):
        """Return the arrival times of the first chamber pressures after since_s below thresholds.

        The thresholds: 99 % (falling) and 1 % (empty) of held_pa.
        """
        return (self.chamber.first_time(lambda p: p < 0.99 * held_pa, since_s),
                self.chamber.first_time(lambda p: p < 0.01 * held_pa, since_s))

    def stalls(self, since_s: float) -> str:
        """Describe a timing failure: the longest frame interval the plant reported, the load.

        The interval is the longest since since_s (a stalled process); the load is the
        machine's.
        """
        gaps = [float(s['frame_interval_max_s']) for t, v in self.diagnostics if t > since_s
                for name, s in v.items() if name.endswith('plant: simulated plant')]
        load = open('/proc/loadavg').read().split()[:3]
        return f'plant frame interval up to {max(gaps, default=math.nan):.3f} s; load {load}'

    def outputs(self) -> str:
        return '\n'.join(f'--- {n.name}:\n{n.output()[-2000:]}' for n in self.nodes.values())



#: setpoint 0 Pa -> chamber below 1 %: the tube delay, 5 regulator time constants
#: (e^-5 < 1 %) and a camera period (plant/pressure is sampled once per frame)
EMPTYING_S = (PLANT_DEFAULTS['tube_delay_s'] + 5 * PLANT_DEFAULTS['regulator_time_constant_s']
              + 1.0 / PLANT_DEFAULTS['camera_rate_hz'])


@pytest.fixture(scope='module')
def loop(probe, tmp_path_factory):
    with probe.scope():
        loop = Loop(probe, tmp_path_factory.mktemp('loop'))
        with _stopped(loop.nodes.values()):
            yield loop
    for node in loop.nodes.values():
        assert 'Traceback' not in node.output(), node.output()


def _change_size_and_resume(loop, widths, width, height, scale):
    """Set the plant's image size and check the estimates after it; say what happened.

    At most 2 of the new frames rejected, none after the third, and right angles from then
    on.
    """
    changed_s = time.monotonic()
    loop.probe.set_parameters('/plant', width_px=width, height_px=height,
                              scale_px_per_m=DEFAULT_SCALE_PX_PER_M * scale)
    assert loop.probe.spin_until(lambda: len([w for w in widths.values(changed_s)
                                              if w == width]) >= 10, 10.0), widths[-3:]
    new = [t for t, w in widths if t > changed_s and w == width]
    rejected = loop.rejections_since(changed_s)
    assert rejected + 1 <= RESUME_WITHIN_FRAMES, f'{width}x{height}: {rejected} rejected'
    assert loop.rejections_since(new[RESUME_WITHIN_FRAMES - 1]) == 0
    after = [(t, a) for t, a in loop.angles if t > new[RESUME_WITHIN_FRAMES - 1]]
    assert len(after) >= len(new) - RESUME_WITHIN_FRAMES - 2, (len(after), len(new))
    for t, angle in after:
        truth = next(v for s, v in reversed(loop.truth) if s <= t)
        assert abs(angle - truth) <= ACCURACY_RAD, (width, angle, truth)
    return f'{width}x{height}: first angle on new frame {rejected + 1}'


def test_a_new_image_size_at_run_time_angles_resume_within_3_frames_and_the_loop_tracks(loop):
    """Case 2 with the loop closed: the plant's camera goes to 320x240 (half) and back.

    test_est_process.py does it with the plant alone, raw and compressed.
    """
    loop.ensure_tracking()
    window_s = time.monotonic()
    report = []
    try:
        with loop.probe.scope():
            widths = loop.probe.record(Image, topics.IMAGE, raw=True,
                                       value=lambda b: decode_image(b).width)
            for width, height, scale in ((320, 240, 0.5), (640, 480, 1.0)):
                report.append(_change_size_and_resume(loop, widths, width, height, scale))
    finally:
        defaults = {k: PLANT_DEFAULTS[k] for k in ('width_px', 'height_px', 'scale_px_per_m')}
        loop.probe.set_parameters('/plant', **defaults)    # as before, also after a failure
    # The loop went on: no safe 0 Pa, the true angle in the band all the time -- unless the
    # machine held the estimator's angles past the controller's watchdog (what the watchdog
    # is for); then the loop must come back, and its tracking through the change is not judged.
    zero_s = loop.commands.first_time(lambda p: p == 0.0, window_s)
    if zero_s is not None:
        # The angles' longest gap up to the 0 Pa, the one still open when it came included.
        gap_s = longest_gap_s([t for t, _ in loop.angles if window_s < t <= zero_s] + [zero_s])
        watchdog_s = CONTROLLER_DEFAULTS['watchdog_timeout_s']
        output = loop.nodes['controller'].output()
        assert gap_s >= watchdog_s - EARLY_SLACK_S and 'no plausible angle for' in output, (
            f'0 Pa during the size change with angles at most {gap_s:.3f} s apart; '
            + loop.stalls(window_s) + '\n' + loop.outputs())
        loop.ensure_tracking()
        pytest.xfail(f'angles {gap_s:.3f} s apart during the size change (watchdog '
                     f'{watchdog_s:g} s; {loop.stalls(window_s)}): tracking through it not judged')
    drift = max(abs(v - REFERENCE_RAD) for v in loop.truth.values(window_s))
    print(f'size change with the loop closed: {"; ".join(report)}; largest deviation from '
          f'the reference {drift:.4f} rad', file=sys.stderr)
    assert drift <= TRACK_BAND_RAD, drift


def test_the_estimator_killed_the_controller_sends_0_pa_within_its_watchdog(loop):
    """The plant's own timeout made long: the chamber empties on the controller's 0 Pa."""
    loop.ensure_tracking()
    with loop.long_plant_timeout():
        held_pa = loop.chamber.last()
        killed_s = loop.nodes['estimator'].send(signal.SIGKILL)
        assert loop.probe.spin_until(lambda: loop.commands.last() == 0.0 and loop.chamber.last()
                                     < 0.01 * held_pa, 10.0), loop.commands.values()[-5:]
        loop.probe.spin_for(0.5)          # anything the controller sends after its 0 Pa
        last_angle_s = loop.angles[-1][0]
        zero_s = loop.commands.first_time(lambda p: p == 0.0, last_angle_s)
        _falling, empty_s = loop.chamber_times(last_angle_s, held_pa)
        status = loop.plant_status_after(empty_s)
    # At most the answer to the last angle, then one 0 Pa, then nothing: no held command. The
    # probe subscribes best effort: on a loaded machine it can miss the estimator's last
    # angles (seen: two answers after the last it received), those sent between it and the
    # kill, one per camera period, which the controller answered too: as many as periods
    # begin in that interval, so rounded up (seen with floor: two answers and the 0 Pa,
    # the kill less than a period after the last angle received). A held command would be
    # sent on every tick until the watchdog's 0.5 s.
    after = loop.commands.values(last_angle_s)
    missed = max(0, math.ceil((killed_s - last_angle_s) * PLANT_DEFAULTS['camera_rate_hz']))
    assert after[-1] == 0.0 and after.count(0.0) == 1 and len(after) <= 2 + missed, (
        after, missed)
    assert status['command_timed_out'] == 'false', status
    watchdog_s = CONTROLLER_DEFAULTS['watchdog_timeout_s']
    delay_s, empty_s = zero_s - last_angle_s, empty_s - last_angle_s
    print(f'estimator SIGKILL: the last angle -> 0 Pa on the wire {delay_s:.3f} s (watchdog '
          f'{watchdog_s:g} s), the chamber below 1 % of {held_pa:.0f} Pa {empty_s:.3f} s',
          file=sys.stderr)
    assert watchdog_s - EARLY_SLACK_S <= delay_s <= watchdog_s + CHECK_PERIOD_S + LOAD_SLACK_S
    assert delay_s < empty_s <= delay_s + EMPTYING_S + LOAD_SLACK_S


def test_the_controller_killed_the_plant_falls_to_0_pa_after_its_command_timeout(loop):
    loop.ensure_tracking()
    held_pa = loop.chamber.last()
    killed_s = loop.nodes['controller'].send(signal.SIGKILL)
    assert loop.probe.spin_until(lambda: loop.chamber.last() < 0.01 * held_pa
                                 and abs(loop.truth.last()) < 0.01, 10.0), (
        loop.chamber.values()[-5:], loop.truth.values()[-5:])
    last_command_s, last_pa = loop.commands[-1]
    assert last_pa > 0.5 * held_pa and last_command_s <= killed_s + 0.1   # a held command
    falling_s, empty_s = (t - last_command_s for t in loop.chamber_times(last_command_s,
                                                                          held_pa))
    angle_s = loop.truth.first_time(lambda a: abs(a) < 0.01, last_command_s) - last_command_s
    timeout_s = PLANT_DEFAULTS['command_timeout_s']
    print(f'controller SIGKILL: the last command ({last_pa:.0f} Pa) -> chamber falling '
          f'{falling_s:.3f} s, below 1 % {empty_s:.3f} s, angle below 0.01 rad {angle_s:.3f} s '
          f'(command timeout {timeout_s:g} s)', file=sys.stderr)
    due_s = timeout_s + CHECK_PERIOD_S + PLANT_DEFAULTS['tube_delay_s']
    assert timeout_s - EARLY_SLACK_S <= falling_s <= due_s + 0.1 + LOAD_SLACK_S, \
        loop.stalls(killed_s)
    assert empty_s <= due_s + EMPTYING_S + LOAD_SLACK_S, loop.stalls(killed_s)
    status = loop.plant_status_after(last_command_s + empty_s)
    assert status['command_timed_out'] == 'true' and float(status['setpoint_pa']) == 0.0, status


def test_the_controller_stopped_by_sigint_sends_0_pa_at_once_and_the_plant_follows(loop):
    """The plant's own timeout made long: the chamber empties on the controller's 0 Pa."""
    loop.ensure_tracking()
    with loop.long_plant_timeout():
        held_pa = loop.chamber.last()
        sent_s = loop.nodes['controller'].send(signal.SIGINT)
        assert loop.probe.spin_until(lambda: loop.commands.last() == 0.0 and loop.chamber.last()
                                     < 0.01 * held_pa, 10.0), loop.commands.values()[-5:]
        assert loop.nodes['controller'].wait() == 0
        exited_s = time.monotonic() - sent_s
        zero_s = loop.commands.first_time(lambda p: p == 0.0, sent_s) - sent_s
        falling_s, empty_s = (t - sent_s for t in loop.chamber_times(sent_s, held_pa))
        status = loop.plant_status_after(sent_s + empty_s)
    assert status['command_timed_out'] == 'false', status
    assert loop.commands.values(sent_s)[-1] == 0.0
    print(f'controller SIGINT: 0 Pa on the wire {zero_s:.3f} s, chamber falling '
          f'{falling_s:.3f} s, below 1 % {empty_s:.3f} s, exit 0 {exited_s:.2f} s after the '
          'signal', file=sys.stderr)
    assert zero_s <= CHECK_PERIOD_S + LOAD_SLACK_S       # run_node wakes every 0.1 s
    assert zero_s < empty_s <= zero_s + EMPTYING_S + LOAD_SLACK_S


def test_a_rogue_publisher_is_clamped_to_the_cap_and_nan_is_no_command(loop):
    """No controller; 90 kPa at 20 Hz: the chamber stays at the plant's cap; NaN: ignored.

    The cap is min(safety_cap_pa, regulator_max_pa). NaN at 20 Hz is ignored (no command),
    so the plant falls to 0 Pa one command timeout after the last finite command.
    """
    for name in ('plant', 'estimator'):
        if not loop.nodes[name].alive:
            loop.nodes[name].start()
    if loop.nodes['controller'].alive:
        loop.nodes['controller'].send(signal.SIGINT)
        assert loop.nodes['controller'].wait() == 0
    cap_pa = min(PLANT_DEFAULTS['safety_cap_pa'], PLANT_DEFAULTS['regulator_max_pa'])
    value = {'pa': ROGUE_PA, 'finite_s': None}
    started_s = time.monotonic()
    with loop.probe.scope():
        rogue = loop.probe.publisher(Float64, topics.PRESSURE_CMD, STATE_PUB_QOS)

        def publish():
            rogue.publish(Float64(data=value['pa']))
            if math.isfinite(value['pa']):
                value['finite_s'] = time.monotonic()
        loop.probe.timer(ROGUE_PERIOD_S, publish)
        assert loop.probe.spin_until(lambda: loop.chamber.last(0.0) >= 0.99 * cap_pa, 20.0), \
            loop.chamber.values()[-5:]
        at_cap_s = time.monotonic()
        status = loop.plant_status_after(at_cap_s)
        value['pa'] = math.nan
        nan_s = time.monotonic()
        assert loop.probe.spin_until(lambda: loop.chamber.last() < 0.01 * cap_pa, 10.0), \
            loop.chamber.values()[-5:]
        falling_s, empty_s = (t - value['finite_s'] for t in loop.chamber_times(nan_s, cap_pa))
        nan_status = loop.plant_status_after(nan_s + empty_s)
    highest_pa = max(loop.chamber.values(started_s))
    print(f'rogue {ROGUE_PA:.0f} Pa: chamber at most {highest_pa:.1f} Pa (cap {cap_pa:.0f} Pa);'
          f' NaN: chamber falling {falling_s:.3f} s, below 1 % {empty_s:.3f} s after the last '
          'finite command', file=sys.stderr)
    assert highest_pa <= cap_pa * (1 + 1e-9)
    assert status['last_command_clamped'] == 'true' and int(status['commands_clamped']) > 0
    timeout_s = PLANT_DEFAULTS['command_timeout_s']
    due_s = timeout_s + CHECK_PERIOD_S + PLANT_DEFAULTS['tube_delay_s']
    assert timeout_s - EARLY_SLACK_S <= falling_s <= due_s + 0.1 + LOAD_SLACK_S, \
        loop.stalls(started_s)
    assert empty_s <= due_s + EMPTYING_S + LOAD_SLACK_S, loop.stalls(started_s)
    assert nan_status['command_timed_out'] == 'true' and int(nan_status['commands_ignored']) > 0
