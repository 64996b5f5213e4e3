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

"""Frame sources: classification of `device`, folders, video files, devices (faked)."""

import cv2
import numpy as np
import pytest

from actuator_drivers.frame_source import (MAX_FAILED_GRABS, CaptureSource, EndOfStream,
                                           FolderSource, SourceError, SourceSpec,
                                           classify_source, fit_size, list_images, make_source,
                                           natural_key, to_bgr8, v4l2_index)


def stamp():
    stamp.calls += 1
    return stamp.calls


stamp.calls = 0


def frame(level, shape=(48, 64)):
    image = np.zeros(shape + (3,), np.uint8)
    image[:] = (level, 255 - level, 40)
    return image


@pytest.fixture
def folder(tmp_path):
    for index in (10, 2, 1):  # written out of order: natural order is 1, 2, 10
        cv2.imwrite(str(tmp_path / f'frame_{index}.png'), frame(index * 20))
    (tmp_path / 'notes.txt').write_text('not an image')
    return tmp_path


def test_classify_indices_devices_folders_images_and_videos(folder, tmp_path):
    assert classify_source('0') == SourceSpec('device', 0)
    assert classify_source(' 2 ') == SourceSpec('device', 2)
    assert classify_source('/dev/video7') == SourceSpec('device', '/dev/video7')
    assert classify_source(str(folder)) == SourceSpec('folder', str(folder))
    image = folder / 'frame_1.png'
    assert classify_source(str(image)) == SourceSpec('folder', str(image))
    video = tmp_path / 'clip.avi'
    video.write_bytes(b'x')
    assert classify_source(str(video)) == SourceSpec('video', str(video))
    assert classify_source('0').live and not classify_source(str(video)).live


@pytest.mark.parametrize('device, word', [('', 'empty'), ('/no/such/clip.avi', 'no such file')])
def test_classify_refuses_what_cannot_be_a_source(device, word):
    with pytest.raises(ValueError, match=word):
        classify_source(device)


def test_natural_order():
    names = ['f10.png', 'f2.png', 'F1.png']
    assert sorted(names, key=natural_key) == ['F1.png', 'f2.png', 'f10.png']


def test_to_bgr8_converts_grey_and_bgra_and_refuses_the_rest():
    grey = np.full((4, 5), 7, np.uint8)
    assert to_bgr8(grey).shape == (4, 5, 3) and int(to_bgr8(grey)[0, 0, 2]) == 7
    bgra = np.zeros((4, 5, 4), np.uint8)
    bgra[..., 0] = 9
    assert to_bgr8(bgra).shape == (4, 5, 3) and int(to_bgr8(bgra)[0, 0, 0]) == 9
    bgr = frame(30)
    assert to_bgr8(bgr) is bgr  # no copy of a frame that is already right
    for bad, word in ((None, 'empty'), (np.zeros((0, 5, 3), np.uint8), 'empty'),
                      (np.zeros((4, 5, 3), np.uint16), 'uint16'),
                      (np.zeros((4, 5, 2), np.uint8), 'shape')):
        with pytest.raises(ValueError, match=word):
            to_bgr8(bad)


def test_fit_size_resizes_only_what_is_asked():
    image = frame(50, (48, 64))
    assert fit_size(image, 0, 0) is image
    assert fit_size(image, 64, 48) is image
    assert fit_size(image, 32, 0).shape == (48, 32, 3)
    assert fit_size(image, 128, 96).shape == (96, 128, 3)


def test_folder_plays_in_natural_order_then_ends(folder):
    source = make_source(classify_source(str(folder)))
    assert isinstance(source, FolderSource) and not source.paced_by_source
    source.open()
    levels = [int(source.read(stamp).image[0, 0, 0]) for _ in range(3)]
    assert levels == [20, 40, 200]
    with pytest.raises(EndOfStream):
        source.read(stamp)


def test_folder_loops_and_skips_an_undecodable_file_with_its_name(folder):
    (folder / 'frame_3.png').write_bytes(b'\x89PNG broken')
    source = FolderSource(str(folder), loop=True)
    source.open()
    captures = [source.read(stamp) for _ in range(6)]
    assert [c.image is None for c in captures] == [False, False, True, False, False, False]
    assert 'frame_3.png' in captures[2].reason
    assert int(captures[4].image[0, 0, 0]) == 20  # wrapped to the first frame
    assert all(c.stamp is not None for c in captures)


def test_folder_of_nothing_decodable_ends_instead_of_spinning(tmp_path):
    (tmp_path / 'a.png').write_bytes(b'junk')
    source = FolderSource(str(tmp_path), loop=True)
    source.open()
    assert source.read(stamp).image is None
    with pytest.raises(EndOfStream, match='no image'):
        source.read(stamp)


def test_empty_or_missing_folder_is_a_source_error(tmp_path):
    with pytest.raises(SourceError, match='no image files'):
        FolderSource(str(tmp_path)).open()
    with pytest.raises(SourceError, match='does not exist'):
        FolderSource(str(tmp_path / 'gone')).open()
    assert list_images(str(tmp_path)) == []


@pytest.fixture
def video(tmp_path):
    path = tmp_path / 'clip.avi'
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'MJPG'), 10.0, (64, 48))
    assert writer.isOpened()
    for level in (30, 90, 150, 210):
        writer.write(frame(level))
    writer.release()
    return path


def test_video_file_plays_to_its_end(video):
    source = make_source(classify_source(str(video)))
    assert isinstance(source, CaptureSource) and not source.paced_by_source
    source.open()
    levels = [int(source.read(stamp).image[0, 0, 0]) for _ in range(4)]
    np.testing.assert_allclose(levels, [30, 90, 150, 210], atol=4)  # MJPG is lossy
    with pytest.raises(EndOfStream):
        source.read(stamp)
    source.close()


def test_video_file_loops(video):
    source = CaptureSource(classify_source(str(video)), loop=True)
    source.open()
    levels = [int(source.read(stamp).image[0, 0, 0]) for _ in range(6)]
    np.testing.assert_allclose(levels, [30, 90, 150, 210, 30, 90], atol=4)
    source.close()


def test_a_file_that_is_no_video_is_a_source_error(tmp_path):
    path = tmp_path / 'clip.avi'
    path.write_bytes(b'not a video at all')
    with pytest.raises(SourceError, match='cannot open video'):
        CaptureSource(classify_source(str(path))).open()


class FakeCapture:
    """cv2.VideoCapture stand-in for a device: scripted grab/retrieve results."""

    def __init__(self, opened=True, grabs=(), retrieves=()):
        self.opened, self.grabs, self.retrieves = opened, list(grabs), list(retrieves)
        self.settings, self.args, self.released = {}, None, False

    def __call__(self, *args):
        self.args = args
        return self

    def isOpened(self):
        return self.opened

    def set(self, prop, value):
        self.settings[prop] = value
        return True

    def grab(self):
        return self.grabs.pop(0) if self.grabs else False

    def retrieve(self):
        return self.retrieves.pop(0) if self.retrieves else (True, frame(70))

    def release(self):
        self.released = True


def test_device_is_opened_with_v4l2_and_asked_for_size_rate_and_a_short_buffer():
    fake = FakeCapture(grabs=[True])
    source = CaptureSource(SourceSpec('device', 3), 320, 240, 30.0, capture_factory=fake)
    assert source.paced_by_source
    source.open()
    assert fake.args == (3, cv2.CAP_V4L2)
    assert fake.settings == {cv2.CAP_PROP_BUFFERSIZE: 1, cv2.CAP_PROP_FRAME_WIDTH: 320,
                             cv2.CAP_PROP_FRAME_HEIGHT: 240, cv2.CAP_PROP_FPS: 30.0}
    assert source.read(stamp).image.shape == (48, 64, 3)


def test_device_paths_are_opened_by_index(tmp_path):
    link = tmp_path / 'usb-camera'
    link.symlink_to('/dev/video4')
    assert v4l2_index('/dev/video2') == 2 and v4l2_index(str(link)) == 4
    assert v4l2_index(5) == 5 and v4l2_index('/dev/my-camera') == '/dev/my-camera'
    fake = FakeCapture()
    CaptureSource(SourceSpec('device', '/dev/video3'), capture_factory=fake).open()
    assert fake.args == (3, cv2.CAP_V4L2)


def test_missing_device_says_what_to_check():
    fake = FakeCapture(opened=False)
    with pytest.raises(SourceError, match=r'plugged in.*/dev/video0'):
        CaptureSource(SourceSpec('device', 0), capture_factory=fake).open()
    assert fake.released


def test_unplugged_device_is_lost_after_repeated_failed_grabs():
    fake = FakeCapture(grabs=[True] + [False] * MAX_FAILED_GRABS)
    source = CaptureSource(SourceSpec('device', '/dev/video0'), capture_factory=fake)
    source.open()
    assert source.read(stamp).image is not None
    for _ in range(MAX_FAILED_GRABS - 1):
        capture = source.read(stamp)
        assert capture.image is None and 'no frame' in capture.reason
    with pytest.raises(SourceError, match='unplugged'):
        source.read(stamp)
    assert fake.released


def test_device_frame_that_fails_to_decode_is_a_skip_not_a_loss():
    fake = FakeCapture(grabs=[True, True], retrieves=[(False, None), (True, frame(10))])
    source = CaptureSource(SourceSpec('device', 0), capture_factory=fake)
    source.open()
    assert 'decoded' in source.read(stamp).reason
    assert source.read(stamp).image is not None
