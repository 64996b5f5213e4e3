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

"""Cross-host: the loop and camera frames between simulated hosts.

Hosts are Linux network namespaces on a private bridge (benchlib/netns_hosts.py,
MTU 1500, DDS over UDP between them, the shipped Fast DDS profile on every
process); they share the machine's clock, so latencies across them are exact.

1. Frame -> command: plant (camera) on host `plant`, estimator and controller on
   host `control`; bench_latency's probe on the plant host sees the frames
   locally and the commands coming back across the link; latency = command
   arrival - stamp of the newest frame before it (bench_latency.measure_loop).
   Beside it in the same run: the same three processes on one host, and the
   cross-host loop with the profile without its UDP receive buffer.
   Frame loss = 1 - commands/frames (one command per estimate); the probe's
   10 s window can cut a frame from its command at either end, so up to 2
   frames (1-2 %) of it are counting, not loss; the UDP receive-buffer drops
   of the control host (/proc/net/snmp) are given beside it.
2. Image hop plant host -> control host over the bare veth and over links
   shaped to 1 Gbit/s and 100 Mbit/s (tc tbf), raw 640x480 rgb8 vs JPEG
   (actuator_ros_utils.compressed_image, image_transport's format) of a
   rendered plant frame with sensor noise (std 4 grey levels, blur 1 px), with
   the project's image QoS (reliable publisher, best-effort subscriber, depth
   1): latency = pixels available at the subscriber (decoded for JPEG) - stamp
   taken before encoding; loss = frames not received.
The estimator takes only raw frames so far, so compressed frames are measured
as a hop, not in the loop.

Also runnable alone: `python benchmarks/bench_cross_host.py loop|hop`.
"""

import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = pathlib.Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent))

import bench_latency  # noqa: E402
from benchlib.dds import PROFILE, dds_env, json_out  # noqa: E402
from benchlib.image_hop import publish_paced, receive_latencies  # noqa: E402
from benchlib.netns_hosts import HostsUnavailable, SimulatedHosts, unavailable_reason  # noqa: E402

SECTION_LOOP = 'cross-host: camera frame -> pressure command'
SECTION_HOP = 'cross-host: camera frame hop'
CONTROL_SIDE = ('estimator', 'controller')
RATES_HZ = (10.0, 30.0)


def _load() -> str:
    return '{:.2f}/{:.2f}/{:.2f}'.format(*os.getloadavg())


def _env(profile_path) -> dict:
    env = dds_env(True)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'      # the hosts' private bridge only
    env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(profile_path)
    return env


def _profile_without_receive_buffer(tmp: pathlib.Path) -> pathlib.Path:
    """Write the shipped profile without its receiveBufferSize: the OS default UDP buffer."""
    text = re.sub(r'\s*<receiveBufferSize>\d+</receiveBufferSize>', '',
                  PROFILE.read_text())
    path = tmp / 'fastdds_no_receive_buffer.xml'
    path.write_text(text)
    return path


def _udp_drops(hosts, host, before) -> int:
    return hosts.snmp(host)['Udp:RcvbufErrors'] - before


# -- 1. frame -> command -------------------------------------------------------------------
def measure_loop(rate_hz, profile_path=None):
    """(latencies ms, frames, commands, UDP drops on the control host); one host if no profile."""
    if profile_path is None:
        result = bench_latency.measure_loop(rate_hz, 10.0)
        return result.latencies_ms, result.frames, result.commands, 0
    with SimulatedHosts(['plant', 'control']) as hosts:
        before = hosts.snmp('control')['Udp:RcvbufErrors']

        def place(name, argv):
            return hosts.command('control' if name in CONTROL_SIDE else 'plant', argv)
        result = bench_latency.measure_loop(rate_hz, 10.0, env=_env(profile_path), place=place)
        return result.latencies_ms, result.frames, result.commands, _udp_drops(hosts, 'control',
                                                                                before)


def bench_loop(report):
    tmp = pathlib.Path(tempfile.mkdtemp(prefix='bench_cross_host_'))
    try:
        old_profile = _profile_without_receive_buffer(tmp)
        for rate in RATES_HZ:
            load = _load()
            one = measure_loop(rate)
            cross = measure_loop(rate, PROFILE)
            old = measure_loop(rate, old_profile)
            _loop_rows(report, rate, one, cross, old, load)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _stats(result):
    lat, frames, commands, drops = result
    median = float(np.median(lat)) if len(lat) else float('nan')
    p99 = float(np.percentile(lat, 99)) if len(lat) else float('nan')
    return median, p99, 100.0 * max(0.0, 1.0 - commands / max(frames, 1)), frames, commands, drops


def _loop_rows(report, rate, one, cross, old, load):
    m1, p1, loss1, f1, c1, _ = _stats(one)
    m2, p2, loss2, f2, c2, d2 = _stats(cross)
    m3, p3, loss3, f3, c3, d3 = _stats(old)
    report.add(SECTION_LOOP, f'median latency, {rate:g} Hz, across hosts', m2, 'ms',
               baseline='one host', baseline_value=m1,
               note=f'{rate:g} Hz: one host {c1}/{f1} commands/frames; across hosts {c2}/{f2} '
                    f'(UDP receive-buffer drops on the control host: {d2}); across hosts with '
                    f'the profile without its receive buffer {c3}/{f3}, median {m3:.3g} ms, p99 '
                    f'{p3:.3g} ms ({d3} drops); 10 s each, load average {load} before.')
    report.add(SECTION_LOOP, f'p99 latency, {rate:g} Hz, across hosts', p2, 'ms',
               baseline='one host', baseline_value=p1)
    report.add(SECTION_LOOP, f'frames lost to the estimator, {rate:g} Hz, across hosts', loss2,
               '%', baseline='profile without its receive buffer', baseline_value=loss3,
               target='<= 2 frames (window edges)', met=f2 - c2 <= 2)
    report.add(SECTION_LOOP, f'frames lost to the estimator, {rate:g} Hz, one host', loss1, '%')


# -- 2. image hop, raw vs JPEG ---------------------------------------------------------------
#: A camera-like frame: sensor noise and blur (a noise-free synthetic frame would
#: flatter JPEG: its flat background codes to almost nothing).
FRAME_NOISE_STD, FRAME_BLUR_PX = 4.0, 1.0


def _frame():
    from actuator_model import TABLE1
    from plant_sim.camera import CameraParameters, CameraRenderer
    params = CameraParameters(noise_std=FRAME_NOISE_STD, blur_sigma_px=FRAME_BLUR_PX)
    return CameraRenderer(params, TABLE1.length_m).render(1.0).image


def _role_hop_pub(codec, quality, count, rate_hz, wait_s):
    """Publish `count` frames (raw or coded per frame) once a subscriber is there."""
    from sensor_msgs.msg import CompressedImage, Image
    from actuator_ros_utils import compressed_image
    from actuator_ros_utils.qos import IMAGE_PUB_QOS
    image = _frame()
    raw = codec == 'raw'
    msg = Image(height=image.shape[0], width=image.shape[1], encoding='rgb8',
                step=image.shape[1] * 3, data=image.tobytes()) if raw else CompressedImage()
    sizes = []

    def message_for(_i, stamp):
        msg.header.stamp = stamp   # before coding: it counts
        if not raw:
            coded = compressed_image.encode(image, 'rgb8', codec, jpeg_quality=quality)
            msg.format, msg.data = coded.format, coded.data
        sizes.append(len(msg.data))
        return msg
    sent = publish_paced('bench_hop_pub', 'bench/hop', Image if raw else CompressedImage,
                         IMAGE_PUB_QOS, count, rate_hz, wait_s, message_for)
    print(json.dumps({'published': sent, 'bytes': float(np.median(sizes))}), flush=True)


def _role_hop_sub(codec, count, timeout_s):
    """Receive frames with the estimator's QoS; latency once the pixels are there [ms]."""
    from sensor_msgs.msg import CompressedImage, Image
    from actuator_ros_utils import compressed_image
    from actuator_ros_utils.qos import IMAGE_SUB_QOS
    raw = codec == 'raw'

    def pixels_there(msg):
        if raw:
            pixels = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)
        else:
            pixels = compressed_image.decode(msg.data, msg.format).pixels
        return pixels.shape == (480, 640, 3)
    latencies = receive_latencies('bench_hop_sub', 'bench/hop',
                                  Image if raw else CompressedImage, IMAGE_SUB_QOS, count,
                                  timeout_s, pixels_there)
    print(json.dumps({'latencies_ms': latencies}), flush=True)


def measure_hop(codec, rate_hz, qdisc=None, quality=95, count=150):
    """(latencies ms, published, median bytes per frame, UDP drops on the receiving host)."""
    with SimulatedHosts(['plant', 'control'], qdisc=qdisc) as hosts:
        before = hosts.snmp('control')['Udp:RcvbufErrors']
        env = _env(PROFILE)

        def child(host, *args):
            argv = [sys.executable, str(HERE), '--role', *map(str, args)]
            return subprocess.Popen(hosts.command(host, argv), env=env, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True)
        sub = child('control', 'hop_sub', codec, count, count / rate_hz + 20)
        pub = child('plant', 'hop_pub', codec, quality, count, rate_hz, 20)
        sent = json_out(pub, count / rate_hz + 40)
        lat = np.asarray(json_out(sub, 40)['latencies_ms'])
        return lat, sent['published'], sent['bytes'], _udp_drops(hosts, 'control', before)


#: Links of the hop: the bare veth (no bandwidth limit, what the loop above used) and
#: token-bucket shaped links of a lab's Ethernet (queue 4 MB, several frames).
LINKS = {
    'veth': None,
    '1 Gbit/s': ('tbf', 'rate', '1gbit', 'burst', '64kb', 'limit', '4mb'),
    '100 Mbit/s': ('tbf', 'rate', '100mbit', 'burst', '16kb', 'limit', '4mb'),
}
HOP_CASES = (('veth', 10.0), ('veth', 30.0), ('1 Gbit/s', 30.0), ('100 Mbit/s', 10.0))


def bench_hop(report):
    for link, rate in HOP_CASES:
        load = _load()
        raw = measure_hop('raw', rate, LINKS[link])
        jpeg = measure_hop('jpeg', rate, LINKS[link])
        (lr, nr, br, dr), (lj, nj, bj, dj) = raw, jpeg
        median = [float(np.median(x)) if len(x) else float('nan') for x in (lr, lj)]
        p99 = [float(np.percentile(x, 99)) if len(x) else float('nan') for x in (lr, lj)]
        report.add(SECTION_HOP, f'JPEG (quality 95) latency incl. coding, {rate:g} Hz, {link}',
                   median[1], 'ms', baseline='raw rgb8', baseline_value=median[0],
                   note=f'{link}, {rate:g} Hz, {nr} frames each: raw {br / 1e3:.0f} kB/frame, '
                        f'received {len(lr)}, p99 {p99[0]:.3g} ms ({dr} UDP drops); JPEG '
                        f'{bj / 1e3:.1f} kB/frame, received {len(lj)}, p99 {p99[1]:.3g} ms '
                        f'({dj} drops); load average {load} before.')
        loss = [100.0 * (1.0 - len(x) / max(n, 1)) for x, n in ((lr, nr), (lj, nj))]
        report.add(SECTION_HOP, f'JPEG frames lost, {rate:g} Hz, {link}', loss[1], '%',
                   baseline='raw rgb8', baseline_value=loss[0])


def run(report):
    reason = unavailable_reason()
    if reason:
        raise HostsUnavailable(f'cross-host benchmark cannot run: {reason}')
    bench_loop(report)
    bench_hop(report)


if __name__ == '__main__':
    if len(sys.argv) > 2 and sys.argv[1] == '--role':
        role, args = sys.argv[2], sys.argv[3:]
        if role == 'hop_pub':
            _role_hop_pub(args[0], int(args[1]), int(args[2]), float(args[3]), float(args[4]))
        elif role == 'hop_sub':
            _role_hop_sub(args[0], int(args[1]), float(args[2]))
        sys.exit(0)
    from benchlib import Report
    which = sys.argv[1:] or ['loop', 'hop']
    rep = Report()
    for name in which:
        {'loop': bench_loop, 'hop': bench_hop}[name](rep)
    for row in rep.rows:
        print(f'{row.metric}: {row.value:.4g} {row.unit} (baseline {row.baseline}: '
              f'{row.baseline_value:.4g})')
        if row.note:
            print(f'  note: {row.note}')
