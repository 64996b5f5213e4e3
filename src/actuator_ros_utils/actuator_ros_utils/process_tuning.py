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

"""Process-wide settings for a process that moves camera frames: malloc and OpenCV threads.

No rclpy or OpenCV import: each function acts on what the process already
has. The measured reasons: docs/latency.md (OpenCV threads) and docs/BENCHMARKS.md
(page faults per frame, benchmarks/bench_image_cdr.py).
"""

import ctypes
import os
import sys

#: glibc mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3


def tune_malloc_for_frames(mmap_threshold_b: int = 16 << 20,
                           trim_threshold_b: int = 256 << 20) -> bool:
    """Keep freed frame-sized blocks in the heap instead of returning them to the OS.

    Every frame that crosses rclpy is allocated and freed at least once per
    message (the bytes of a raw take, the bytes handed to publish and their
    std::string copy, a message's data array). glibc serves blocks above its
    mmap threshold (128 KiB, raised dynamically) with mmap or trims the heap
    top above its trim threshold, so each frame buffer would come back as
    fresh pages to fault in. Fixed thresholds above a frame keep those
    pages mapped and reused. Call once at process start; the process keeps
    up to `trim_threshold_b` of freed memory. Returns False (and changes
    nothing) where glibc's mallopt is not available.
    """
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(_M_MMAP_THRESHOLD, int(mmap_threshold_b))
                and mallopt(_M_TRIM_THRESHOLD, int(trim_threshold_b)))


def one_opencv_thread() -> bool:
    """Run OpenCV on one thread if this process imported it (True if set); no import here.

    A thread count the user set with OPENCV_FOR_THREADS_NUM is kept.
    """
    cv2 = sys.modules.get('cv2')
    if cv2 is None or 'OPENCV_FOR_THREADS_NUM' in os.environ:
        return False
    cv2.setNumThreads(1)
    return True
