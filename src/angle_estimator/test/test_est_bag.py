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

import csv

import numpy as np
import pytest

from actuator_model import TABLE1
from angle_estimator.estimate_bag import estimate_bag, main
from plant_sim.camera import CameraParameters, CameraRenderer

ANGLES = [0.0, 1.5, -2.5, 5.5]
T0_NS = 1_700_000_000_000_000_000


def _write_bag(path, storage, encoding='rgb8', bad_frame=True, topic='/camera/image_raw',
               compression=None):
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    Image = store.types['sensor_msgs/msg/Image']
    Header = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    renderer = CameraRenderer(CameraParameters(noise_std=4.0, blur_sigma_px=1.0,
                                               encoding=encoding), TABLE1.length_m)
    plugin = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}[storage]
    stamps = []
    writer = Writer(path, version=9, storage_plugin=plugin)
    if compression:                 # 'file' or 'message', as `ros2 bag record` can write
        writer.set_compression(CompressionMode[compression.upper()], CompressionFormat.ZSTD)
    with writer:
        conn = writer.add_connection(topic, Image.__msgtype__, typestore=store)
        frames = [renderer.render(a).image for a in ANGLES]
        if bad_frame:
            frames.insert(2, None)
        for i, image in enumerate(frames):
            stamp_ns = T0_NS + i * 100_000_000
            if image is None:  # a grey frame: a mono8 image has no colour to measure
                height, width, enc, step, data = 4, 4, 'mono8', 4, np.zeros(16, np.uint8)
            else:
                height, width, _ = image.shape
                enc, step, data = encoding, width * 3, image.reshape(-1)
            msg = Image(header=Header(stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9),
                                      frame_id='camera'),
                        height=height, width=width, encoding=enc, is_bigendian=0, step=step,
                        data=data)
            # Received 5 ms after the stamp, as a recorder would log it.
            writer.write(conn, stamp_ns + 5_000_000, store.serialize_cdr(msg, Image.__msgtype__))
            stamps.append(stamp_ns)
    return stamps


@pytest.mark.parametrize('storage, compression', [('mcap', None), ('sqlite3', None),
                                                  ('sqlite3', 'file')])
def test_bag_round_trip_angles_and_stamps(tmp_path, storage, compression):
    bag = tmp_path / 'bag'
    stamps = _write_bag(bag, storage, compression=compression)
    result = estimate_bag(bag)
    good = [s for i, s in enumerate(stamps) if i != 2]
    np.testing.assert_allclose([t for t, _ in result.rows], np.array(good) * 1e-9, atol=1e-9)
    np.testing.assert_allclose([a for _, a in result.rows], ANGLES, atol=0.02)
    assert len(result.rejected) == 1 and 'mono8' in result.rejected[0][1]
    log = estimate_bag(bag, topic='camera/image_raw', time_source='log')
    np.testing.assert_allclose([t for t, _ in log.rows], np.array(good) * 1e-9 + 0.005,
                               atol=1e-9)


def test_cli_writes_the_csv(tmp_path, capsys):
    bag = tmp_path / 'bag'
    _write_bag(bag, 'mcap', encoding='bgr8', bad_frame=False, topic='/cam/image')
    out = tmp_path / 'angles.csv'
    assert main([str(bag), '--topic', 'cam/image', '-o', str(out)]) == 0
    with open(out, newline='') as stream:
        rows = list(csv.reader(stream))
    assert rows[0] == ['time_s', 'angle_rad'] and len(rows) == 1 + len(ANGLES)
    np.testing.assert_allclose([float(r[1]) for r in rows[1:]], ANGLES, atol=0.02)
    assert '4 frames measured, 0 rejected' in capsys.readouterr().err


def test_cli_names_the_topics_when_the_topic_is_missing(tmp_path, capsys):
    bag = tmp_path / 'bag'
    _write_bag(bag, 'mcap', bad_frame=False)
    assert main([str(bag), '--topic', 'nope']) == 1
    err = capsys.readouterr().err
    assert "no topic 'nope'" in err and 'it has: /camera/image_raw' in err
    assert main([str(tmp_path / 'no_such_bag')]) == 1
    err = capsys.readouterr().err
    assert err == f'estimate_bag: {tmp_path / "no_such_bag"} is not a bag: no such directory\n'


def test_checked_in_bag_against_its_recorded_truth():
    # test/data/estimator_bag (make_estimator_bag.py, rosbags' writer): 320x240 bgr8 frames
    # in an mcap compressed per message (zstd), with plant/angle_true at the same stamps;
    # the truth is read with rosbags, the frames with actuator_bags' reader.
    import pathlib

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    bag = pathlib.Path(__file__).resolve().parent / 'data' / 'estimator_bag'
    result = estimate_bag(bag)
    truth = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic == '/plant/angle_true']
        for conn, log_ns, raw in reader.messages(connections=conns):
            truth[round(log_ns * 1e-9, 6)] = reader.deserialize(raw, conn.msgtype).data
    assert len(result.rows) == len(truth) == 5 and not result.rejected
    for time_s, angle in result.rows:
        assert angle == pytest.approx(truth[round(time_s, 6)], abs=0.02), time_s
