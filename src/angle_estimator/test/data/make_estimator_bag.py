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

"""Writes test/data/estimator_bag: a tiny rosbag2 (mcap, zstd) for offline regression.

Five 320x240 plant_sim frames (blur, uneven light, no noise so the bag
compresses to a few kB) on /camera/image_raw and the true angle of each on
/plant/angle_true with the same stamps. Run from the workspace (sourced):
    python src/angle_estimator/test/data/make_estimator_bag.py
"""

import pathlib
import shutil

from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from actuator_model import TABLE1
from plant_sim.camera import CameraParameters, CameraRenderer

HERE = pathlib.Path(__file__).resolve().parent
BAG = HERE / 'estimator_bag'
ANGLES = [0.0, 1.0, 2.5, -3.0, 4.5]
CAMERA = CameraParameters(width_px=320, height_px=240, base_px=(160.0, 185.0),
                          scale_px_per_m=125.0 / TABLE1.length_m, marker_radius_px=4.5,
                          body_width_px=5.0, blur_sigma_px=0.8, illumination_gradient=0.4,
                          encoding='bgr8')


def main():
    store = get_typestore(Stores.ROS2_JAZZY)
    Image = store.types['sensor_msgs/msg/Image']
    Float64 = store.types['std_msgs/msg/Float64']
    Header = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    renderer = CameraRenderer(CAMERA, TABLE1.length_m)
    if BAG.exists():
        shutil.rmtree(BAG)
    writer = Writer(BAG, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.MESSAGE, CompressionFormat.ZSTD)
    with writer:
        images = writer.add_connection('/camera/image_raw', Image.__msgtype__, typestore=store)
        truth = writer.add_connection('/plant/angle_true', Float64.__msgtype__, typestore=store)
        for i, angle in enumerate(ANGLES):
            stamp_ns = 1_000_000_000 + i * 100_000_000
            image = renderer.render(angle).image
            msg = Image(header=Header(stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9),
                                      frame_id='camera'),
                        height=image.shape[0], width=image.shape[1], encoding='bgr8',
                        is_bigendian=0, step=image.shape[1] * 3, data=image.reshape(-1))
            writer.write(images, stamp_ns, store.serialize_cdr(msg, Image.__msgtype__))
            writer.write(truth, stamp_ns,
                         store.serialize_cdr(Float64(data=angle), Float64.__msgtype__))


if __name__ == '__main__':
    main()
