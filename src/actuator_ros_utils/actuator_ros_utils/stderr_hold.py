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

"""Hold what C code writes to file descriptor 2 until the caller knows whether it matters.

rcl prints its own error log on fd 2 before it raises; a node that refuses to
start prints one line of its own instead, so that text is dropped then and
written out otherwise.
"""

import contextlib
import os
import sys
import tempfile


@contextlib.contextmanager
def stderr_held():
    """Redirect fd 2 to a temporary file for the block; write the text out at its end.

    Yields a list; the caller appends True to drop the held text (when it
    prints its own one-line error instead), otherwise it is written to the
    original fd 2 when the block ends, also when it raises. A process
    without fd 2 runs the block unchanged.
    """
    drop = []
    try:
        saved = os.dup(2)
    except OSError:  # no stderr at all: nothing to hold
        yield drop
        return
    with tempfile.TemporaryFile() as held:
        sys.stderr.flush()
        os.dup2(held.fileno(), 2)
        try:
            yield drop
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            if not drop:
                held.seek(0)
                text = held.read()
                if text:
                    os.write(2, text)
