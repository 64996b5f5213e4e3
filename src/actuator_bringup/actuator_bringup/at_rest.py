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

"""When a control loop is at rest at reference 0, before its first step (no rclpy).

A fresh controller comes to rest at reference 0 over its first second or two:
its command falls from the first feed-forward towards the level that holds the
actuator at 0 rad. A step taken before that starts from another state, and its
settling differs (the default loop on the nominal plant, headless: 1.26 s for
0 -> 0.5 rad from 28 Pa above the rest command, 0.68 s from rest;
docs/experiments.md). The experiment runner holds reference 0 until the
commands of the last REST_WINDOW_S moved by at most REST_TOLERANCE_PA, and
gives up waiting after REST_MAX_S (a noisy estimate keeps the command moving);
the headless twin of a run rests REST_MAX_S, after which it is at rest too.
"""

import collections
import math

#: The window over which the commands must stand still [s] (also the rest the plots show).
REST_WINDOW_S = 0.5
#: How far the commands of the window may spread [Pa]: 0.03 % of the 60 kPa cap.
REST_TOLERANCE_PA = 20.0
#: The longest wait for rest once the loop runs [s]; the headless twin rests as long.
REST_MAX_S = 5.0


class RestMonitor:
    """The commands received over the last REST_WINDOW_S, and whether they stand still."""

    def __init__(self, window_s: float = REST_WINDOW_S,
                 tolerance_pa: float = REST_TOLERANCE_PA):
        if not (window_s > 0 and tolerance_pa >= 0):
            raise ValueError(f'window_s > 0 and tolerance_pa >= 0, got {window_s}, '
                             f'{tolerance_pa}')
        self.window_s, self.tolerance_pa = float(window_s), float(tolerance_pa)
        self._samples = collections.deque()     # (time [s], command [Pa])

    def add(self, time_s: float, command_pa: float) -> None:
        """Keep one command; non-finite ones are kept too (they are not rest)."""
        self._samples.append((float(time_s), float(command_pa)))
        # Keep one sample older than the window: it shows the window is covered.
        while len(self._samples) > 2 and self._samples[1][0] <= time_s - self.window_s:
            self._samples.popleft()

    def span_pa(self, now_s: float) -> float:
        """Return max - min of the commands since now_s - window_s [Pa].

        inf when no command is at least window_s old (the window is not covered yet), when
        fewer than three commands lie in it, or when one of them is not finite.
        """
        samples = list(self._samples)
        if not samples or samples[0][0] > now_s - self.window_s:
            return math.inf
        inside = [u for t, u in samples if t >= now_s - self.window_s]
        if len(inside) < 3 or not all(map(math.isfinite, inside)):
            return math.inf
        return max(inside) - min(inside)

    def at_rest(self, now_s: float) -> bool:
        return self.span_pa(now_s) <= self.tolerance_pa
