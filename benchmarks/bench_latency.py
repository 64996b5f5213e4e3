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

"""Camera frame -> pressure command over DDS, against the bare hops of the same run.

The graph: plant (camera at 10, 30 or 100 Hz), estimator and controller as
the shipped executables with their shipped YAMLs and the Fast DDS profile,
plus a probe node that publishes the reference and receives joint_states
(the estimator's, stamped with the image's capture stamp) and
actuator/pressure_cmd. Latency of a command = its arrival at the probe -
the capture stamp of its frame (stamps and arrival use the same host
clock). The estimator publishes one angle (and one joint_states) per
measured frame and the controller one command per angle, in order, so
commands and frames are matched in order (`match_commands`); the rule of
the earlier benchmark (the newest frame stamped before the command) gave a
command that came later than one frame period the next frame, and so too
short a latency (at 100 Hz on the loaded machine one command in six: their
latencies of 10-16 ms counted as 0-6 ms). The probe does not subscribe to
the images, so it adds no second image reader to the plant's publish.

Bare hops, between two processes, with the same node loop (run_node), QoS,
Fast DDS profile and probe-side timing (arrival = start of the callback):
- image hop, serialized: a timer stamps a 640x480 rgb8 frame in a reused
  ImageCdrWriter and publishes its bytes; the subscriber takes it raw
  (`raw=True`) and reads the stamp: the plant's and the estimator's path
  without render and estimate, the transport floor of the image hop;
- image hop, Image messages: the same with a sensor_msgs/Image built once
  and published (rclpy serializes it) and taken as a message (rclpy
  deserializes it), as a node without the byte paths (image_cdr) would;
- Float64 hop: the send time as the value (the angle and command hops).

The floor of the graph: a frame's answer crosses one image hop (plant ->
estimator) and two Float64 hops (estimator -> controller, controller ->
probe), so no three-process graph measured at a fourth process can be
faster than image hop + 2 x Float64 hop of the same run, before render,
estimate and control law; the ratio target (1.5 x the image hop)
lies below that floor wherever a Float64 hop costs more than a quarter of
an image hop (here: about 0.4 of it). The row "vs the graph's floor" shows
what the nodes themselves add.

Three repetitions per rate, load average recorded before each; the rows
give the median repetition's figures (by median latency), the notes all
three. Also runnable alone: `python benchmarks/bench_latency.py [RATE ...]`.
"""

import json
import os
import pathlib
import shutil
import struct
import sys
import tempfile
import time
from typing import NamedTuple

import numpy as np

HERE = pathlib.Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent))

from benchlib.dds import dds_env  # noqa: E402

SECTION = 'frame -> pressure command latency'
RATES_HZ = (10.0, 30.0, 100.0)
REPETITIONS = 3
WARMUP_S = 2.0
TAIL_S = 0.5
REFERENCE_RAD = 3.0
TARGET_RATIO = 1.5
TARGET_MEDIAN_MS = {10.0: 5.0, 100.0: 3.5}
TARGET_P99_MS = 10.0


def latency_env():
    """Localhost discovery, an own domain, the shipped Fast DDS profile."""
    return dds_env(True)


def _duration_s(rate_hz):
    return 10.0 if rate_hz < 20 else 5.0


def _load():
    return os.getloadavg()[0]


# -- the graph -----------------------------------------------------------------------------
def graph_commands(rate_hz, tmp, composed=False):
    """{role: argv} of the plant, estimator and controller at a camera rate (YAMLs in tmp).

    composed: estimator and controller as one process (`actuator_bringup
    estimator_controller`, the angle handed over in the process) with both
    nodes' files.
    """
    from actuator_bringup.executables import resolve_executable
    from actuator_bringup.scenario import package_config
    tmp = pathlib.Path(tmp)
    plant = tmp / 'plant_rate.yaml'
    plant.write_text(f'/**:\n  ros__parameters:\n    camera_rate_hz: {rate_hz}\n')
    controller = tmp / 'controller_rate.yaml'
    controller.write_text(f'/**:\n  ros__parameters:\n    sample_period_s: {1.0 / rate_hz}\n')
    commands = {
        'plant': [resolve_executable('plant_sim', 'plant'), '--ros-args', '--params-file',
                  package_config('plant_sim', 'plant.yaml'), '--params-file', plant],
        'estimator': [resolve_executable('angle_estimator', 'estimator'), '--ros-args',
                      '--params-file', package_config('angle_estimator', 'estimator.yaml')],
        'controller': [resolve_executable('operator_controller', 'controller'), '--ros-args',
                       '--params-file', package_config('operator_controller', 'operator.yaml'),
                       '--params-file', controller],
    }
    if composed:
        estimator, controller = commands.pop('estimator'), commands.pop('controller')
        commands['estimator_controller'] = [
            resolve_executable('actuator_bringup', 'estimator_controller'),
            *estimator[1:], *controller[2:]]   # --ros-args once, then every --params-file
    return commands


def _role(name, *args):
    return [sys.executable, str(HERE), '--role', name, *map(str, args)]


def _collect(proc, out, timeout_s=10.0):
    """Stop a role process (SIGINT: it writes `out` in on_shutdown) and read its result."""
    from actuator_bringup.processes import stop_all
    stop_all([proc])
    deadline = time.monotonic() + timeout_s
    while not out.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    if not out.exists():
        raise RuntimeError(f'{proc.name} wrote no result: {proc.log_tail()}')
    return json.loads(out.read_text())


def _wait_for(out_dir, name, proc, timeout_s=30.0):
    """Wait until a role process says it is receiving (a file `name` appears)."""
    deadline = time.monotonic() + timeout_s
    while not (out_dir / name).exists():
        if time.monotonic() > deadline or not proc.running():
            raise RuntimeError(f'{proc.name} not ready: {proc.log_tail()}')
        time.sleep(0.05)


def match_commands(stamps_ns, commands_ns):
    """Latencies [ms] of commands (in arrival order) against their frames' stamps.

    Each measured frame gets one command, in order; a frame whose angle never
    reached the controller gets none. So command j answers frame j + o_j with
    an offset o_j that never decreases, and a frame stamped after the command
    cannot be its frame: o_j <= u_j = (newest frame stamped before command j)
    - j. o_j = min(u_j, u_j+1, ...) is the latest assignment that fits both;
    it is the true one as soon as any later command came within a frame
    period (the newest frame rule alone would give a late command the next
    frame: too short a latency). Every command's frame must be among the
    stamps (measure_loop ends its window before the last frames); a command
    without its frame would shift all earlier ones by a frame. Returns
    (latencies, frames skipped between the first and the last matched frame).
    """
    stamps = np.sort(np.asarray(stamps_ns, dtype=np.int64))
    commands = np.asarray(commands_ns, dtype=np.int64)
    newest = np.searchsorted(stamps, commands) - 1
    keep = newest >= 0
    commands, newest = commands[keep], newest[keep]
    if not len(commands):
        return np.asarray([]), 0
    bound = newest - np.arange(len(commands))
    offsets = np.minimum.accumulate(bound[::-1])[::-1]
    frames = np.arange(len(commands)) + offsets
    valid = frames >= 0
    frames, commands = frames[valid], commands[valid]
    skipped = int(frames[-1] - frames[0] + 1 - len(frames)) if len(frames) else 0
    return (commands - stamps[frames]) * 1e-6, skipped


class LoopResult(NamedTuple):
    """Run the graph once; return latencies [ms] of the commands and the counts.

    The counts: frames measured, commands seen, and frames that got no command
    (match_commands).
    """

    latencies_ms: np.ndarray
    frames: int
    commands: int
    skipped: int


def measure_loop(camera_rate_hz, duration_s=None, env=None, place=None,
                 composed=False) -> LoopResult:
    """Run the graph at a camera rate and measure its frame -> command latency.

    composed: estimator and controller in one process (graph_commands).

    place(name, argv) -> argv runs a process elsewhere (bench_cross_host: on a
    simulated host; the probe is 'latency_probe').
    """
    from actuator_bringup.processes import ManagedProcess, stop_all
    duration_s = duration_s or _duration_s(camera_rate_hz)
    env = env or latency_env()
    place = place or (lambda _name, argv: argv)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix='bench_latency_'))
    procs = []
    try:
        out = tmp / 'probe.json'
        probe = ManagedProcess('latency_probe', place('latency_probe', _role(
            'probe', out, tmp / 'probe.ready', REFERENCE_RAD)), env, tmp / 'probe.log')
        procs.append(probe)
        for role, argv in graph_commands(camera_rate_hz, tmp, composed).items():
            procs.append(ManagedProcess(role, place(role, argv), env, tmp / f'{role}.log'))
        _wait_for(tmp, 'probe.ready', probe, timeout_s=60.0)   # commands are arriving
        time.sleep(WARMUP_S + duration_s)
        result = _collect(probe, out)   # before the controller's stop sends 0 Pa
    finally:
        stop_all(procs)
        keep = os.environ.get('BENCH_LATENCY_KEEP')  # a directory: the probe's data and logs
        if keep:
            shutil.copytree(tmp, pathlib.Path(keep) / f'{camera_rate_hz:g}hz_{time.time_ns()}')
        shutil.rmtree(tmp, ignore_errors=True)
    # The window ends TAIL_S before the last joint_states: a command whose frame's
    # joint_states was still on its way when the probe stopped would otherwise have no
    # frame, and match_commands would give every earlier command the frame before its own.
    start = result['first_command_ns'] + int(WARMUP_S * 1e9)
    end = max(arrival for _, arrival in result['frames']) - int(TAIL_S * 1e9)
    commands = [t for t in result['commands_ns'] if start <= t <= end]
    frames = sum(start <= arrival <= end for _, arrival in result['frames'])
    lat, skipped = match_commands([s for s, _ in result['frames']], commands)
    return LoopResult(lat, frames, len(commands), skipped)


# -- bare hops -----------------------------------------------------------------------------
HOPS = {
    'image hop, serialized': 'bytes',
    'image hop, Image messages': 'message',
    'Float64 hop': 'float',
}


def measure_hop(kind, rate_hz, duration_s=None, env=None):
    """Latencies [ms] of one bare hop (kind: 'bytes', 'message', 'float') at rate_hz."""
    from actuator_bringup.processes import ManagedProcess, stop_all
    duration_s = duration_s or _duration_s(rate_hz)
    env = env or latency_env()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix='bench_hop_'))
    procs = []
    try:
        out = tmp / 'sub.json'
        sub = ManagedProcess('hop_sub', _role('hop_sub', kind, out, tmp / 'sub.ready'), env,
                             tmp / 'sub.log')
        procs.append(sub)
        procs.append(ManagedProcess('hop_pub', _role('hop_pub', kind, rate_hz), env,
                                    tmp / 'pub.log'))
        _wait_for(tmp, 'sub.ready', sub, timeout_s=60.0)
        time.sleep(WARMUP_S + duration_s)
        result = _collect(sub, out)
    finally:
        stop_all(procs)
        shutil.rmtree(tmp, ignore_errors=True)
    start = result['arrivals_ns'][0] + int(WARMUP_S * 1e9)
    return np.asarray([lat for arrival, lat in zip(result['arrivals_ns'],
                                                   result['latencies_ms']) if arrival >= start])


# -- roles (child processes; every one runs in run_node's loop like the nodes) ------------------
def _run(factory, name):
    from actuator_ros_utils.node_main import run_node
    return run_node(factory, f'bench_latency.py {name}', name, [], [name])


def _hop_pub(kind, rate_hz):
    from rclpy.node import Node
    from sensor_msgs.msg import Image
    from std_msgs.msg import Float64

    from actuator_ros_utils.image_cdr import ImageCdrWriter
    from actuator_ros_utils.qos import IMAGE_PUB_QOS, STATE_PUB_QOS

    class HopPub(Node):
        def __init__(self):
            super().__init__('hop_pub')
            if kind == 'float':
                self._pub = self.create_publisher(Float64, 'bench/hop', STATE_PUB_QOS)
            else:
                self._pub = self.create_publisher(Image, 'bench/hop', IMAGE_PUB_QOS)
            self._writer = ImageCdrWriter(480, 640, 'rgb8', frame_id='camera_optical_frame')
            self._msg = Image(height=480, width=640, encoding='rgb8', step=640 * 3,
                              data=bytes(640 * 480 * 3))
            self._msg.header.frame_id = 'camera_optical_frame'
            self.create_timer(1.0 / rate_hz, self._tick)

        def _tick(self):
            stamp_ns = self.get_clock().now().nanoseconds
            if kind == 'float':
                self._pub.publish(Float64(data=stamp_ns * 1e-9))
            elif kind == 'bytes':
                self._writer.set_stamp_ns(stamp_ns)
                self._pub.publish(self._writer.to_bytes())
            else:
                self._msg.header.stamp.sec, self._msg.header.stamp.nanosec = divmod(
                    stamp_ns, 10**9)
                self._pub.publish(self._msg)
    return _run(HopPub, 'hop_pub')


class _Recorder:
    """Arrival times and latencies, written as JSON by on_shutdown; `ready` on the first."""

    def __init__(self, node, out, ready):
        self.node, self.out, self.ready = node, pathlib.Path(out), pathlib.Path(ready)
        self.data = {}

    def now_ns(self):
        return self.node.get_clock().now().nanoseconds

    def add(self, key, value):
        self.data.setdefault(key, []).append(value)
        if not self.ready.exists():
            self.ready.write_text('1')

    def write(self):
        self.out.write_text(json.dumps(self.data))


def _hop_sub(kind, out, ready):
    from rclpy.node import Node
    from sensor_msgs.msg import Image
    from std_msgs.msg import Float64

    from actuator_ros_utils.qos import IMAGE_SUB_QOS, STATE_SUB_QOS
    stamp = struct.Struct('<iI')

    class HopSub(Node):
        def __init__(self):
            super().__init__('hop_sub')
            self.rec = _Recorder(self, out, ready)
            if kind == 'float':
                self.create_subscription(Float64, 'bench/hop', self._on_float, STATE_SUB_QOS)
            elif kind == 'bytes':
                self.create_subscription(Image, 'bench/hop', self._on_bytes, IMAGE_SUB_QOS,
                                         raw=True)
            else:
                self.create_subscription(Image, 'bench/hop', self._on_image, IMAGE_SUB_QOS)

        def _arrived(self, sent_ns):
            now = self.rec.now_ns()
            self.rec.add('arrivals_ns', now)
            self.rec.add('latencies_ms', (now - sent_ns) * 1e-6)

        def _on_float(self, msg):
            now = self.rec.now_ns()
            self.rec.add('arrivals_ns', now)
            self.rec.add('latencies_ms', (now * 1e-9 - msg.data) * 1e3)

        def _on_bytes(self, buffer):
            sec, nanosec = stamp.unpack_from(buffer, 4)
            self._arrived(sec * 10**9 + nanosec)

        def _on_image(self, msg):
            self._arrived(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)

        def on_shutdown(self):
            self.rec.write()
    return _run(HopSub, 'hop_sub')


def _probe(out, ready, reference_rad):
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    from actuator_ros_utils import topics
    from actuator_ros_utils.qos import REFERENCE_PUB_QOS, STATE_PUB_QOS

    class Probe(Node):
        """joint_states stamps and command arrivals; reliable, deep queues: none lost here."""

        def __init__(self):
            super().__init__('latency_probe')
            self.rec = _Recorder(self, out, ready)
            self.frames = []
            deep = STATE_PUB_QOS  # reliable: matches the reliable publishers, loses nothing
            self.create_subscription(JointState, topics.JOINT_STATES, self._on_joint, deep)
            self.create_subscription(Float64, topics.PRESSURE_CMD, self._on_command, deep)
            self._ref = self.create_publisher(Float64, topics.ANGLE_REF, REFERENCE_PUB_QOS)
            self._ref.publish(Float64(data=float(reference_rad)))

        def _on_command(self, _msg):
            now = self.rec.now_ns()
            self.rec.data.setdefault('first_command_ns', now)
            self.rec.add('commands_ns', now)

        def _on_joint(self, msg):
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            self.frames.append((stamp, self.rec.now_ns()))

        def on_shutdown(self):
            self.rec.data['frames'] = self.frames
            self.rec.write()
    return _run(Probe, 'latency_probe')


# -- the benchmark -----------------------------------------------------------------------------
def _stats(lat):
    if not len(lat):
        return float('nan'), float('nan')
    return float(np.median(lat)), float(np.percentile(lat, 99))


def repetition(rate_hz):
    """One repetition at a rate: the hops and the loop, with the load before it."""
    rep = {'load': _load()}
    for name, kind in HOPS.items():
        rep[name] = _stats(measure_hop(kind, rate_hz))
    for key in GRAPHS:
        loop = measure_loop(rate_hz, composed=key == 'composed')
        rep[key] = _stats(loop.latencies_ms)
        rep[f'{key} counts'] = loop.frames, loop.commands, loop.skipped
    return rep


def _met(value, limit):
    return None if limit is None else value <= limit


#: key of a repetition's loop figures -> (row prefix after the rate, Float64 hops in the
#: floor, what the note says the graph is)
GRAPHS = {
    'loop': ('', 2, 'plant, estimator and controller as three processes'),
    'composed': (', estimator + controller in one process', 1,
                 'the plant and actuator_bringup estimator_controller'),
}


def add_rows(report, rate_hz, reps, key='loop'):
    """Return the rows of one graph (GRAPHS[key]) at a rate, from the median repetition."""
    label, float_hops, what = GRAPHS[key]
    name = f'{rate_hz:g} Hz{label}'
    reps = sorted(reps, key=lambda r: r[key][0])
    mid = reps[len(reps) // 2]
    median, p99 = mid[key]
    frames, commands, skipped = mid[f'{key} counts']
    image_s, image_m, floatf = (mid[hop] for hop in HOPS)
    ratio_limit = TARGET_RATIO if rate_hz in TARGET_MEDIAN_MS else None
    ratio_target = f'<= {TARGET_RATIO:g} x' if ratio_limit else ''
    all_reps = '; '.join(
        f'load {r["load"]:.2f}: {r[key][0]:.2f}/{r[key][1]:.2f} ms, image hop '
        f'{r["image hop, serialized"][0]:.2f} (messages {r["image hop, Image messages"][0]:.2f}), '
        f'Float64 {r["Float64 hop"][0]:.2f} ms' for r in reps)
    report.add(SECTION, f'{name}: median latency vs image hop, serialized', median,
               'ms', baseline='bare image hop (serialized bytes, raw take), median',
               baseline_value=image_s[0], target=ratio_target,
               met=_met(median / image_s[0], ratio_limit),
               note=f'{what}; median of {len(reps)} repetitions (loop median/p99, hop '
                    f'medians): {all_reps}. Median repetition: {frames} frames measured, '
                    f'{commands} commands, {skipped} frames without a command.')
    report.add(SECTION, f'{name}: median latency vs image hop, Image messages', median,
               'ms', baseline='bare image hop (rclpy Image messages), median',
               baseline_value=image_m[0], target=ratio_target,
               met=_met(median / image_m[0], ratio_limit))
    report.add(SECTION, f'{name}: median latency vs Float64 hop', median, 'ms',
               baseline='bare Float64 hop, median', baseline_value=floatf[0])
    floor_ms = image_s[0] + float_hops * floatf[0]
    report.add(SECTION, f'{name}: median latency vs the graph\'s floor', median, 'ms',
               baseline=f'image hop + {float_hops} x Float64 hop (serialized image, medians)',
               baseline_value=floor_ms,
               note=f'floor {floor_ms:.2f} ms = {floor_ms / image_s[0]:.2f} x the image hop: '
                    f'the {TARGET_RATIO:g} x target lies '
                    f'{"below" if floor_ms / image_s[0] > TARGET_RATIO else "above"} it; what '
                    f'the nodes add on top (render, estimate, control law, their wake-ups): '
                    f'{median - floor_ms:.2f} ms.')
    limit = TARGET_MEDIAN_MS.get(rate_hz)
    report.add(SECTION, f'{name}: median latency (load {mid["load"]:.2f})', median,
               'ms', target=f'<= {limit:g} ms at low load' if limit else '',
               met=_met(median, limit))
    report.add(SECTION, f'{name}: p99 latency vs image hop p99, serialized', p99, 'ms',
               baseline='bare image hop (serialized) p99', baseline_value=image_s[1],
               target=f'<= {TARGET_P99_MS:g} ms', met=p99 <= TARGET_P99_MS)
    report.add(SECTION, f'{name}: p99 latency vs Float64 hop p99', p99, 'ms',
               baseline='bare Float64 hop p99', baseline_value=floatf[1])


PACING_GAPS_S = (0.0, 0.01, 0.1)


def paced_costs(gaps_s=PACING_GAPS_S, count=40):
    """Time the same per-frame work back to back and after pauses: {gap [s]: (render, estimate)}.

    Times in ms, after a pause of `gap` (time.sleep), medians of `count` frames in one
    process. The loop's nodes sleep between frames (100 ms at 10 Hz); this shows what the
    pause alone costs the work that follows it on this machine (caches, the vCPU), without
    DDS.
    """
    import cv2
    cv2.setNumThreads(1)   # as in the node processes (run_node)
    from actuator_model import TABLE1
    from actuator_ros_utils.image_cdr import ImageCdrWriter
    from angle_estimator.frame_stream import FrameStream
    from angle_estimator.param_file import load_parameters
    from actuator_bringup.scenario import package_config
    from plant_sim.camera import CameraParameters, CameraRenderer
    renderer = CameraRenderer(CameraParameters(), TABLE1.length_m)
    writer = ImageCdrWriter(480, 640, 'rgb8', frame_id='camera_optical_frame')
    stream = FrameStream(load_parameters(package_config('angle_estimator', 'estimator.yaml')))
    out = {}
    for gap in gaps_s:
        render, estimate = [], []
        for k in range(count):
            if gap:
                time.sleep(gap)
            start = time.perf_counter()
            renderer.render_into(REFERENCE_RAD + 0.002 * k, writer.pixels)
            rendered = time.perf_counter()
            writer.set_stamp_ns((k + 1) * 10**7)
            buffer = writer.to_bytes()
            before = time.perf_counter()
            stream.process_raw(buffer, before)
            estimate.append(time.perf_counter() - before)
            render.append(rendered - start)
        out[gap] = (float(np.median(render)) * 1e3, float(np.median(estimate)) * 1e3)
    return out


def add_pacing_rows(report, costs):
    base_render, base_estimate = costs[0.0]
    note = ('benchmarks/bench_latency.py paced_costs: one process, no DDS; the nodes of the '
            'loop meet every frame after such a pause (100 ms at 10 Hz, 10 ms at 100 Hz).')
    for gap, (render, estimate) in costs.items():
        if not gap:
            continue
        report.add(SECTION, f'plant render after a {gap * 1e3:g} ms pause', render, 'ms',
                   baseline='the same render back to back', baseline_value=base_render,
                   note=note)
        note = ''   # said once
        report.add(SECTION, f'estimator node path after a {gap * 1e3:g} ms pause', estimate,
                   'ms', baseline='the same frames back to back', baseline_value=base_estimate)


def run(report, rates=RATES_HZ, repetitions=REPETITIONS):
    costs = paced_costs()
    print('  paced costs (render, estimate ms): ' + ', '.join(
        f'{gap * 1e3:g} ms pause {r:.3f}/{e:.3f}' for gap, (r, e) in costs.items()), flush=True)
    add_pacing_rows(report, costs)
    for rate in rates:
        reps = []
        for _ in range(repetitions):
            reps.append(repetition(rate))
            r = reps[-1]
            print(f'  {rate:g} Hz, load {r["load"]:.2f}: hops ' + ', '.join(
                      f'{name} {r[name][0]:.2f}/{r[name][1]:.2f}' for name in HOPS)
                  + ''.join(f'; {key} {r[key][0]:.2f}/{r[key][1]:.2f} ms, frames/commands/'
                            f'skipped {"/".join(map(str, r[f"{key} counts"]))}'
                            for key in GRAPHS), flush=True)
        for key in GRAPHS:
            add_rows(report, rate, reps, key)


if __name__ == '__main__':
    if sys.argv[1:2] == ['--role']:
        role, args = sys.argv[2], sys.argv[3:]
        if role == 'hop_pub':
            sys.exit(_hop_pub(args[0], float(args[1])))
        if role == 'hop_sub':
            sys.exit(_hop_sub(*args))
        if role == 'probe':
            sys.exit(_probe(*args))
        sys.exit(f'unknown role {role}')
    from benchlib import Report
    rates = [float(a) for a in sys.argv[1:]] or RATES_HZ
    run(Report(), rates, repetitions=int(os.environ.get('BENCH_REPETITIONS', REPETITIONS)))
