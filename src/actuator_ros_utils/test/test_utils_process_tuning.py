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

"""process_tuning: OpenCV's thread count and the malloc thresholds for frame buffers."""

import subprocess
import sys
import types

import pytest

from actuator_ros_utils import process_tuning


class FakeCv2(types.ModuleType):
    def __init__(self):
        super().__init__('cv2')
        self.threads = []

    def setNumThreads(self, count):  # noqa: N802 - OpenCV's name
        self.threads.append(count)


def test_opencv_runs_on_one_thread_where_it_is_imported(monkeypatch):
    fake = FakeCv2()
    monkeypatch.setitem(sys.modules, 'cv2', fake)
    monkeypatch.delenv('OPENCV_FOR_THREADS_NUM', raising=False)
    assert process_tuning.one_opencv_thread() is True
    assert fake.threads == [1]


def test_opencv_thread_count_set_by_the_user_is_kept(monkeypatch):
    fake = FakeCv2()
    monkeypatch.setitem(sys.modules, 'cv2', fake)
    monkeypatch.setenv('OPENCV_FOR_THREADS_NUM', '2')
    assert process_tuning.one_opencv_thread() is False
    assert fake.threads == []


def test_a_process_without_opencv_does_not_import_it(monkeypatch):
    monkeypatch.delitem(sys.modules, 'cv2', raising=False)
    monkeypatch.delenv('OPENCV_FOR_THREADS_NUM', raising=False)
    assert process_tuning.one_opencv_thread() is False
    assert 'cv2' not in sys.modules


# --- malloc tuning: page faults, not time, so a loaded machine cannot break it ------

FAULTS_PER_FRAME = """
import resource, sys
from actuator_ros_utils.process_tuning import tune_malloc_for_frames
tuned = sys.argv[1] == 'tuned' and tune_malloc_for_frames()
frame = bytearray(921_600)  # one 640x480 rgb8 frame

def publish_like():  # two frame-sized copies alive at once, then freed (bytes + std::string)
    first, second = bytes(frame), bytes(frame)
    del first, second

for _ in range(3):
    publish_like()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    publish_like()
print(tuned, (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 20)
"""


def faults_per_frame(mode):
    out = subprocess.run([sys.executable, '-c', FAULTS_PER_FRAME, mode], check=True,
                         capture_output=True, text=True, timeout=60).stdout.split()
    return out[0] == 'True', float(out[1])


@pytest.mark.process
def test_malloc_tuning_keeps_frame_pages_mapped():
    tuned, faults = faults_per_frame('tuned')  # in a child: the tuning is process-wide
    if not tuned:
        pytest.skip('no glibc mallopt on this platform')
    default, default_faults = faults_per_frame('default')
    assert not default
    assert faults < 5, f'{faults} page faults per frame with the tuning'
    # Without it glibc hands back and re-faults the pages (418 per frame measured here).
    assert default_faults > 100, f'only {default_faults} page faults per frame by default'
