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

"""actuator_bringup: image transport, bag recording, end-to-end camera -> command latency.

1. Transport: 640x480 rgb8 Images between two processes (publisher 30 Hz,
   subscriber stamps arrival), one-way latency (arrival - header stamp, same
   host clock) and loss, reliable and sensor-data QoS, with the shipped
   Fast DDS profile (16 MB shared-memory segment) vs Fast DDS defaults.
2. Recording: a publisher process sends 640x480 rgb8 Images at 30 Hz for
   60 s with the plant's QoS (sensor data); the `record` executable records
   them; drops = published (counted by the publisher) - recorded (in the bag).
3. End-to-end latency (camera frame -> pressure command): bench_latency.py
   (three rates, against bare hops of the same run).

Also runnable alone: `python benchmarks/bench_bringup.py transport|record`.
"""

import json
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent))

from benchlib.dds import dds_env, json_out  # noqa: E402
from benchlib.image_hop import publish_paced, receive_latencies  # noqa: E402

WIDTH, HEIGHT = 640, 480


def _qos(name):
    from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
    if name == 'sensor':
        return qos_profile_sensor_data
    return QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


# -- child process roles ---------------------------------------------------------------
def _role_image_pub(qos_name, count, rate_hz, wait_s):
    """Publish `count` images at rate_hz once a subscriber is there; print the count."""
    from sensor_msgs.msg import Image
    msg = Image(height=HEIGHT, width=WIDTH, encoding='rgb8', step=WIDTH * 3,
                data=bytes(WIDTH * HEIGHT * 3))

    def message_for(i, stamp):
        msg.header.stamp, msg.header.frame_id = stamp, str(i)
        return msg
    sent = publish_paced('bench_image_pub', 'bench/image', Image, _qos(qos_name), count,
                         rate_hz, wait_s, message_for)
    print(json.dumps({'published': sent}), flush=True)


def _role_image_sub(qos_name, count, timeout_s):
    """Receive images; print the latencies [ms] (arrival - header stamp)."""
    from sensor_msgs.msg import Image
    latencies = receive_latencies('bench_image_sub', 'bench/image', Image, _qos(qos_name),
                                  count, timeout_s)
    print(json.dumps({'latencies_ms': latencies}), flush=True)


def _child(role, *args, env, place=None):
    argv = [sys.executable, str(HERE), '--role', role, *map(str, args)]
    return subprocess.Popen(place(role, argv) if place else argv,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


# -- 1. transport ------------------------------------------------------------------------
def measure_transport(profile, qos_name, count=150, rate_hz=30.0):
    env = dds_env(profile)
    sub = _child('image_sub', qos_name, count, count / rate_hz + 15, env=env)
    pub = _child('image_pub', qos_name, count, rate_hz, 15, env=env)
    sent = json_out(pub, count / rate_hz + 30)['published']
    lat = np.asarray(json_out(sub, 30)['latencies_ms'])
    median = float(np.median(lat)) if lat.size else float('nan')
    return median, 1.0 - lat.size / max(sent, 1)


def bench_transport(report):
    results = {}
    for qos_name in ('reliable', 'sensor'):
        for profile in (True, False):
            results[(qos_name, profile)] = measure_transport(profile, qos_name)
    for qos_name, label in (('reliable', 'reliable'), ('sensor', 'sensor-data (best effort)')):
        (lat, loss), (lat0, loss0) = results[(qos_name, True)], results[(qos_name, False)]
        report.add('bringup: image transport', f'640x480 rgb8 one-way latency, {label}', lat,
                   'ms', baseline='Fast DDS defaults', baseline_value=lat0,
                   target='< 5 ms' if qos_name == 'reliable' else '',
                   met=lat < 5.0 if qos_name == 'reliable' else None,
                   note='' if qos_name != 'reliable' else
                   'shipped profile config/fastdds_shm.xml (16 MB SHM segment + UDPv4) vs no '
                   'profile; 150 frames at 30 Hz between two processes; latency = arrival - '
                   'header stamp of the frames that arrived.')
        report.add('bringup: image transport', f'640x480 rgb8 frames lost, {label}',
                   100.0 * loss, '%', baseline='Fast DDS defaults',
                   baseline_value=100.0 * loss0, target='0 %', met=loss == 0.0)


# -- 2. recording ---------------------------------------------------------------------------
def bench_recording(report, duration_s=60.0, rate_hz=30.0):
    from actuator_bags.bag_reader import bag_summary
    from actuator_bringup.executables import resolve_executable
    env = dds_env(True)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix='bench_record_'))
    bag = tmp / 'images'
    count = int(duration_s * rate_hz)
    recorder = subprocess.Popen([resolve_executable('actuator_bags', 'record'),
                                 'bench/image', '-o', str(bag), '-d', '10'],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
    try:
        pub = _child('image_pub', 'sensor', count, rate_hz, 30, env=env)
        published = json_out(pub, duration_s + 60)['published']
        time.sleep(0.5)                  # frames still in flight reach the recorder
        recorder.send_signal(signal.SIGINT)
        recorder.communicate(timeout=60)
        summary = bag_summary(bag)
        recorded = sum(t.count for t in summary.topics)
        size_mb = summary.size_bytes / 1e6
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.communicate()
        shutil.rmtree(tmp, ignore_errors=True)
    drops = published - recorded
    report.add('bringup: recording', f'640x480 rgb8 images dropped, {rate_hz:g} Hz for '
               f'{duration_s:g} s', drops, 'frames', target='0', met=drops == 0,
               note=f'published {published} (publisher count, sensor-data QoS as the plant), '
                    f'recorded {recorded} by `record` (mcap, 10 s splits, {size_mb:.0f} MB, '
                    f'{size_mb / duration_s:.1f} MB/s).')


def run(report):
    bench_transport(report)
    bench_recording(report)


if __name__ == '__main__':
    if len(sys.argv) > 2 and sys.argv[1] == '--role':
        role, args = sys.argv[2], sys.argv[3:]
        if role == 'image_pub':
            _role_image_pub(args[0], int(args[1]), float(args[2]), float(args[3]))
        elif role == 'image_sub':
            _role_image_sub(args[0], int(args[1]), float(args[2]))
        sys.exit(0)
    from benchlib import Report
    which = sys.argv[1:] or ['transport', 'record']
    rep = Report()
    for name in which:
        {'transport': bench_transport, 'record': bench_recording}[name](rep)
    for row in rep.rows:
        if row.note:
            print(f'  note ({row.metric}): {row.note}')
