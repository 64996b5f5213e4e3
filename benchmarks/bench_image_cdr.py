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

"""Image transport codecs: CDR reader/writer vs rclpy (de)serialization, publish, JPEG/PNG.

One 640x480 rgb8 frame from the plant's renderer. Every time is a ratio to a
memcpy of that frame (np.copyto into a preallocated array) measured in the
same process of the same run. Each rclpy path runs in its own fresh process,
twice: with glibc's default malloc (as the nodes run today) and after
process_tuning.tune_malloc_for_frames(); page faults per call are in the notes.
"""

import json
import resource
import subprocess
import sys

import numpy as np
from benchlib import median_time_s
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Image

from actuator_model import TABLE1
from actuator_ros_utils.compressed_image import (DEFAULT_JPEG_QUALITY, DEFAULT_PNG_LEVEL,
                                                 decode, encode)
from actuator_ros_utils.image_cdr import ImageCdrWriter, decode_image
from actuator_ros_utils.process_tuning import tune_malloc_for_frames
from plant_sim.camera import CameraParameters, CameraRenderer

SECTION = 'image transport (actuator_ros_utils.image_cdr, compressed_image)'
BASELINE = 'memcpy of one 640x480 rgb8 frame (np.copyto)'
FRAME_ID = 'camera_optical_frame'
STAMP = (1_700_000_000, 123_456_789)
NOTES = {
    'decode': 'decode_image parses the header and returns a numpy view: no pixel copy.',
    'to_bytes': 'to_bytes() makes a fresh 921,654 B bytes object per frame.',
    'publish_bytes': 'Publisher.publish accepts bytes only (bytearray, memoryview: '
                     'TypeError) and calls publish_raw, whose pybind11 std::string argument '
                     'copies them once more before Fast DDS copies them into its pool.',
    'publish_private': 'rclpy-internal _Publisher__publisher.publish_raw takes the bytearray '
                       'itself (no bytes() copy); private API, measured only to size that copy.',
}


def _frame(noise_std=0.0):
    params = CameraParameters(noise_std=noise_std)
    return CameraRenderer(params, TABLE1.length_m).render(1.0).image


def _message(image, stamp):
    """Build an Image as plant_node builds it today (tobytes of the frame)."""
    msg = Image()
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    msg.header.frame_id = FRAME_ID
    msg.height, msg.width = image.shape[:2]
    msg.encoding, msg.is_bigendian, msg.step = 'rgb8', 0, image.shape[1] * 3
    msg.data = image.tobytes()
    return msg


def _timed(fn, number):
    """(median seconds per call, minor page faults per call)."""
    seconds = median_time_s(fn, repeat=9, number=number)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(number):
        fn()
    return seconds, (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / number


PATH_KEYS = ('deserialize', 'decode', 'decode_pass', 'serialize', 'write', 'to_bytes',
             'publish_msg', 'publish_bytes', 'publish_private')


def measure_path(key):
    """{'memcpy': (label, s, faults), key: (label, s, faults)} for one way of moving a frame.

    Each path runs in a fresh process (see run) that holds only what the path
    needs: with glibc's default malloc whether freed frame buffers are given
    back to the OS (and re-faulted) depends on what else lives in the heap.
    """
    import rclpy
    frame = _frame()
    target = np.empty_like(frame)
    reads = key in ('deserialize', 'decode', 'decode_pass')
    serialized = serialize_message(_message(frame, STAMP)) if reads else None
    writer = ImageCdrWriter(480, 640, 'rgb8', frame_id=FRAME_ID)

    def write():
        writer.pixels[:] = frame  # a renderer would draw here instead of copying
        writer.set_stamp(*STAMP)

    def write_bytes():
        write()
        return writer.to_bytes()
    if not reads:
        assert decode_image(write_bytes()).pixels.tobytes() == frame.tobytes()

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('bench_image_cdr', context=context)
        publisher = node.create_publisher(Image, 'bench_image_cdr/image', 2)
        private = publisher._Publisher__publisher  # measured only, never used by the nodes

        def publish_private():
            write()
            private.publish_raw(writer.buffer)
        paths = {
            'memcpy': (BASELINE, lambda: np.copyto(target, frame), 200),
            'deserialize': ('read: deserialize_message(bytes, Image)',
                            lambda: deserialize_message(serialized, Image), 50),
            'decode': ('read: decode_image(bytes), zero-copy pixel view',
                       lambda: decode_image(serialized), 200),
            'decode_pass': ('read: decode_image + one pass over the pixels (channel sum)',
                            lambda: int(decode_image(serialized).pixels[:, :, 0].sum()), 50),
            'serialize': ('write: Image message as plant_node builds it + serialize_message',
                          lambda: serialize_message(_message(frame, STAMP)), 50),
            'write': ('write: ImageCdrWriter, frame copied in + stamp', write, 200),
            'to_bytes': ('write: ImageCdrWriter + to_bytes() (what publish needs)',
                         write_bytes, 200),
            'publish_msg': ('publish, no subscriber: Image message as plant_node builds it',
                            lambda: publisher.publish(_message(frame, STAMP)), 50),
            'publish_bytes': ('publish, no subscriber: ImageCdrWriter + publish(to_bytes())',
                              lambda: publisher.publish(write_bytes()), 50),
            'publish_private': ('publish, no subscriber: ImageCdrWriter + private '
                                'publish_raw(bytearray)', publish_private, 50),
        }
        results = {}
        for name in ('memcpy', key):
            label, fn, number = paths[name]
            results[name] = (label, *_timed(fn, number))
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return results


def _child(key, tuned):
    """measure_path(key) in a fresh process, with or without tune_malloc_for_frames."""
    out = subprocess.run([sys.executable, __file__, '--child', key, str(int(tuned))],
                         check=True, capture_output=True, text=True, timeout=600).stdout
    return json.loads(out.strip().splitlines()[-1])


def _codec_rows(report, memcpy_s):
    def add(metric, fn, number, note=''):
        seconds = median_time_s(fn, repeat=9, number=number)
        report.add(SECTION, metric, seconds * 1e3, 'ms', baseline=BASELINE,
                   baseline_value=memcpy_s * 1e3, note=note)

    raw_kb = 640 * 480 * 3 / 1e3
    for label, image in (('clean frame', _frame()), ('noise 3 grey levels', _frame(3.0))):
        compressed = encode(image, 'rgb8', 'jpeg', jpeg_quality=DEFAULT_JPEG_QUALITY)
        add(f'JPEG q{DEFAULT_JPEG_QUALITY} encode, {label}',
            lambda image=image: encode(image, 'rgb8', 'jpeg'), 10)
        add(f'JPEG q{DEFAULT_JPEG_QUALITY} decode, {label}',
            lambda c=compressed: decode(c.data, c.format), 10)
        report.add(SECTION, f'JPEG q{DEFAULT_JPEG_QUALITY} size, {label}',
                   len(compressed.data) / 1e3, 'kB', baseline='raw rgb8 frame',
                   baseline_value=raw_kb,
                   note='' if label != 'clean frame' else
                   'image_transport compressed plugin defaults: jpeg_quality 95, png_level 3 '
                   '(OpenCV imencode/imdecode, in this process with default malloc; memcpy '
                   'baseline: median of the children\'s).')
    frame = _frame()
    compressed = encode(frame, 'rgb8', 'png', png_level=DEFAULT_PNG_LEVEL)
    add(f'PNG level {DEFAULT_PNG_LEVEL} encode, clean frame',
        lambda: encode(frame, 'rgb8', 'png'), 5)
    add(f'PNG level {DEFAULT_PNG_LEVEL} decode, clean frame',
        lambda: decode(compressed.data, compressed.format), 5)
    report.add(SECTION, f'PNG level {DEFAULT_PNG_LEVEL} size, clean frame',
               len(compressed.data) / 1e3, 'kB', baseline='raw rgb8 frame',
               baseline_value=raw_kb)


def run(report):
    memcpy_s = []
    for tuned, malloc in ((False, 'glibc default malloc'), (True, 'tune_malloc_for_frames')):
        for key in PATH_KEYS:
            results = _child(key, tuned)
            label, seconds, faults = results[key]
            base_label, base_s, _ = results['memcpy']
            memcpy_s.append(base_s)
            note = f'{label} [{malloc}]: {faults:.0f} page faults per call.'
            if key in NOTES and not tuned:
                note += ' ' + NOTES[key]
            if key == PATH_KEYS[0] and not tuned:
                note += (' Default-malloc page faults depend on what else the process holds '
                         '(the same publish code showed 0 or ~418 per frame in different '
                         'processes); tune_malloc_for_frames makes them 0.')
            report.add(SECTION, f'{label} [{malloc}]', seconds * 1e3, 'ms',
                       baseline=base_label, baseline_value=base_s * 1e3, note=note)
    _codec_rows(report, float(np.median(memcpy_s)))


if __name__ == '__main__' and sys.argv[1:2] == ['--child']:
    if sys.argv[3] == '1' and not tune_malloc_for_frames():
        raise SystemExit('glibc mallopt not available')
    print(json.dumps(measure_path(sys.argv[2])))
