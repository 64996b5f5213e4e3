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

"""Running robustness estimates from what the node sees: its commands and the angles (no rclpy).

The node reports a running estimate of eq. (15)'s Lipschitz norm. It
knows only the commands it sent and the angles it received; the
regulator lag, the tube delay and the bending dynamics separate the two
during a transient, so a pair (command, angle) is a point of the plant's
static map only at rest. `RestLevels` finds those points: once the
reference has been constant for `settle_s`, the mean command and the mean
angle over the rest of the hold (if the angle stayed within
`max_angle_std_rad`) are one rest level (u [Pa], y [rad]). At rest the
regulator's chamber pressure equals the command, so u is the pressure that
holds y on the TRUE plant.

From the rest levels met so far, with the operators that run:

* 'operator' (A = 0): eq. 15's operator A(N + dN) - A N is identically 0
  (lipschitz_eq15 = 0, whatever the levels): eq. 15 holds for every dN and
  says nothing about this loop, whose stability rests on C
  (docs/controller.md).
* 'paper_loop': eq. (15) itself, the largest |Q_i - Q_j| / |w_i - w_j| over
  the levels (robust.lipschitz_from_signals on the level points) with the
  operators in force.
* 'linearised_pi': eq. (15) with the operators it carries (K = -1 m^2/Pa,
  the A of eq. 20 it does not use): not a property of that loop.
* 'pi': no operator A, nothing to estimate.

Secants over a few levels see less of the plant than a fine grid: these
running values are lower bounds of the model-based ones, as Fig. 14's
record-based estimate is (>= 1 shows that eq. 15 fails; < 1 cannot show
that it holds).
"""

import math
from typing import NamedTuple

from .robust import lipschitz_from_signals

UNKNOWN = 'unknown'


class RestLevel(NamedTuple):
    """One point of the static map: mean command [Pa] and mean angle [rad] at rest."""

    command_pa: float
    angle_rad: float
    samples: int


class RestLevels:
    """Rest levels from (t, reference, command, angle) per control step (module doc).

    settle_s [s]: time after a reference change before samples count (the
    slowest shipped law, the baseline PI, settles in about 1.8 s on a
    3 rad step; the operator controller in 0.3-0.6 s). min_window_s [s]: rest
    time needed for a level. max_angle_std_rad: a hold whose angle varies
    more is not at rest (an oscillating loop). Levels closer than
    min_separation_pa in command replace each other (newest wins), at most
    max_levels are kept (the oldest go).
    """

    def __init__(self, settle_s: float = 1.5, min_window_s: float = 0.3,
                 max_angle_std_rad: float = 0.03, min_separation_pa: float = 300.0,
                 max_levels: int = 32):
        self.settle_s, self.min_window_s = float(settle_s), float(min_window_s)
        self.max_angle_std_rad = float(max_angle_std_rad)
        self.min_separation_pa = float(min_separation_pa)
        self.max_levels = int(max_levels)
        self.levels = []
        self._reference = None
        self._clear()

    def interrupt(self) -> None:
        """End the current hold: the loop stopped commanding (safe state)."""
        self._close()
        self._reference = None

    def add(self, t_s: float, reference_rad: float, command_pa: float, angle_rad: float) -> None:
        """One control step: reference in force [rad], command sent [Pa], angle measured [rad]."""
        t, r = float(t_s), float(reference_rad)
        if self._reference is None or r != self._reference:
            self._close()
            self._reference, self._hold_start_s = r, t
            return
        if t - self._hold_start_s < self.settle_s:
            return
        if self._first_s is None:
            self._first_s = t
        self._last_s = t
        u, y = float(command_pa), float(angle_rad)
        self._n += 1
        self._sum_u += u
        self._sum_y += y
        self._sum_yy += y * y

    def _open_level(self):
        """Return the current hold as a RestLevel, or None if it is not (yet) a rest level."""
        if self._n < 2 or self._last_s - self._first_s < self.min_window_s:
            return None
        mean_y = self._sum_y / self._n
        variance = max(self._sum_yy / self._n - mean_y * mean_y, 0.0)
        if math.sqrt(variance) > self.max_angle_std_rad:
            return None
        return RestLevel(self._sum_u / self._n, mean_y, self._n)

    def _close(self) -> None:
        level = self._open_level()
        if level is not None:
            self._insert(self.levels, level)
        self._clear()

    def _clear(self) -> None:
        self._first_s = self._last_s = None
        self._n, self._sum_u, self._sum_y, self._sum_yy = 0, 0.0, 0.0, 0.0

    def _insert(self, levels: list, level: RestLevel) -> None:
        levels[:] = [old for old in levels
                     if abs(old.command_pa - level.command_pa) >= self.min_separation_pa]
        levels.append(level)
        del levels[:-self.max_levels]

    def current(self) -> list:
        """Return the levels met so far, the current hold included once it is at rest."""
        levels = list(self.levels)
        level = self._open_level()
        if level is not None:
            self._insert(levels, level)
        return levels


def lipschitz_from_levels(levels, operators):
    """Eq. (15), ||A(N + dN) - A N||_Lip, from rest levels, or None with fewer than two usable."""
    if len(levels) < 2:
        return None
    estimate = lipschitz_from_signals([level.command_pa for level in levels],
                                      [level.angle_rad for level in levels], operators)
    return None if math.isnan(estimate.norm) else estimate.norm


def robustness_values(rest: RestLevels, controller) -> dict:
    """Return the running estimate that fits the controller's law (/diagnostics, module doc)."""
    levels = rest.current()
    values = {'rest_levels': len(levels)}
    if controller.params.mode == 'operator':
        # A = 0: A(N + dN) - A N is identically 0, whatever the levels (docs/controller.md).
        values['lipschitz_eq15'] = 0.0
    elif hasattr(controller, 'operators'):   # PaperLoopController, LinearisedPI
        norm = lipschitz_from_levels(levels, controller.operators)
        values['lipschitz_eq15'] = UNKNOWN if norm is None else norm
    return values
