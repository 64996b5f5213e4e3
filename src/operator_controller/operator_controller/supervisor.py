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

"""The controller node's fail-safe state machines (no rclpy, no logging).

`Supervisor` decides, for every angle sample and every timer tick, whether
the node steps its controller or falls to the safe pressure (0 Pa):

* plausibility gate: an angle that is not finite, or outside
  [-theta_crit - margin, theta_crit + margin], is rejected (counted; it
  steps nothing and does not feed the watchdog). theta_crit is the largest
  angle of eq. (10) for any pressure, so a camera cannot honestly report
  more than it plus its own error.
* start-up: the watchdog counts from the first accepted angle, not from the
  node's start, so discovery and a camera that needs a few seconds do not
  trip it. If no angle is accepted within `startup_grace_s` the node is told
  once to publish the safe pressure ('no_angle').
* watchdog: no accepted angle for `watchdog_timeout_s` after the first one
  -> 'watchdog' once (actuator_ros_utils.command_timeout.CommandTimeout).
* a control step that fails (raises, or returns a non-finite command) ->
  the node publishes the safe pressure at once (`step_failed`), never holds
  the previous command.
* `stop()` (on_shutdown): nothing is stepped any more.

States: 'waiting' (no angle yet) -> 'running' <-> 'safe' (with a reason),
and 'stopped' at the end. The first accepted angle after 'safe' is
'resume' (start the controller bumplessly from the safe pressure); after a
start-up timeout, when the controller never ran, it is 'start' again.
"""

import math
from typing import NamedTuple, Optional

from actuator_ros_utils.command_timeout import CommandTimeout

#: Whoever commands sends this when it stops or loses its input (the contract).
SAFE_PRESSURE_PA = 0.0

WAITING, RUNNING, SAFE, STOPPED = 'waiting', 'running', 'safe', 'stopped'
#: Verdicts of Supervisor.angle for rejected samples.
NONFINITE, IMPLAUSIBLE, IGNORED = 'nonfinite', 'implausible', 'ignored'
#: Verdicts of Supervisor.angle for accepted samples.
START, RESUME, STEP = 'start', 'resume', 'step'


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f'{name} must be a finite number > 0, got {value!r}')
    return value


class Event(NamedTuple):
    """What a timer tick found: kind 'no_angle' or 'watchdog', and the warning to log."""

    kind: str
    message: str


class Supervisor:
    """Plausibility gate, start-up grace, watchdog and safe state (module doc)."""

    def __init__(self, watchdog_timeout_s: float, startup_grace_s: float,
                 angle_limit_rad: float):
        self._watchdog = CommandTimeout(watchdog_timeout_s)
        self.startup_grace_s = startup_grace_s
        self.angle_limit_rad = angle_limit_rad
        self._start_s = None
        self._ran = False  # a control step has succeeded since the start or a start-up timeout
        self.state = WAITING
        self.reason = 'waiting for the first angle'
        self.accepted = 0
        self.nonfinite = 0
        self.implausible = 0
        self.watchdog_trips = 0
        self.startup_timeouts = 0
        self.step_failures = 0

    # --- configuration (validated; run-time parameter updates) ----------------------
    @property
    def watchdog_timeout_s(self) -> float:
        return self._watchdog.timeout_s

    @watchdog_timeout_s.setter
    def watchdog_timeout_s(self, value: float) -> None:
        self._watchdog.timeout_s = value

    @property
    def startup_grace_s(self) -> float:
        return self._grace_s

    @startup_grace_s.setter
    def startup_grace_s(self, value: float) -> None:
        self._grace_s = _positive('startup_grace_s', value)

    @property
    def angle_limit_rad(self) -> float:
        """Largest plausible |angle| [rad]: theta_crit + margin."""
        return self._limit_rad

    @angle_limit_rad.setter
    def angle_limit_rad(self, value: float) -> None:
        self._limit_rad = _positive('angle_limit_rad', value)

    # --- inputs ----------------------------------------------------------------------
    def check_angle(self, angle_rad: float) -> Optional[str]:
        """None if the angle is plausible, else NONFINITE or IMPLAUSIBLE (pure, counts nothing)."""
        y = float(angle_rad)
        if not math.isfinite(y):
            return NONFINITE
        if abs(y) > self._limit_rad:
            return IMPLAUSIBLE
        return None

    def angle(self, angle_rad: float, now_s: float) -> str:
        """One angle sample at now_s [s] -> what the node must do with it.

        NONFINITE / IMPLAUSIBLE: rejected and counted; IGNORED after stop();
        START: step a controller fresh from reset(); RESUME: start it from the
        safe pressure (track) and step; STEP: step it.
        """
        if self.state == STOPPED:
            return IGNORED
        rejected = self.check_angle(angle_rad)
        if rejected == NONFINITE:
            self.nonfinite += 1
            return rejected
        if rejected == IMPLAUSIBLE:
            self.implausible += 1
            return rejected
        self.accepted += 1
        self._watchdog.command(now_s)
        previous, self.state = self.state, RUNNING
        self.reason = 'control running'
        if previous == SAFE and self._ran:
            return RESUME
        return STEP if self._ran else START

    def step_done(self) -> None:
        """Record that the control step of the accepted sample succeeded and was published."""
        self._ran = True

    def step_failed(self, reason: str) -> None:
        """Record a failed control step: the node publishes the safe pressure now."""
        self.step_failures += 1
        self._enter_safe(f'control step failed: {reason}')
        # The controller is reset by the node; starting it again is a resume
        # from the safe pressure (if it had run) even though the watchdog is fed.

    def check(self, now_s: float) -> Optional[Event]:
        """Timer tick at now_s [s]: an Event once when the node must go safe, else None."""
        if self.state == STOPPED:
            return None
        if self._start_s is None:
            # Counted from the first tick, not from construction: with
            # use_sim_time the clock reads 0 until /clock arrives.
            self._start_s = float(now_s)
        if self.state == WAITING:
            waited_s = float(now_s) - self._start_s
            if waited_s < self._grace_s:
                return None
            self.startup_timeouts += 1
            self._enter_safe(f'no plausible angle within startup_grace_s = {self._grace_s:g} s')
            return Event('no_angle', (
                f'no plausible angle on the angle topic within {waited_s:.2f} s of start '
                f'(startup_grace_s {self._grace_s:g} s): command set to the safe pressure '
                f'{SAFE_PRESSURE_PA:g} Pa; is the estimator running and the topic remapped '
                'right?'))
        age_s = self._watchdog.age_s(now_s)
        if self._watchdog.check(now_s) != 'timeout':
            return None
        self.watchdog_trips += 1
        if self.state == SAFE:
            return None  # already at the safe pressure (a failed step)
        self._enter_safe(f'watchdog: no plausible angle for {age_s:.2f} s')
        return Event('watchdog', (
            f'no plausible angle for {age_s:.2f} s (watchdog_timeout_s '
            f'{self.watchdog_timeout_s:g} s): command set to the safe pressure '
            f'{SAFE_PRESSURE_PA:g} Pa'))

    def stop(self) -> None:
        """Stop: the node is shutting down, nothing is stepped any more."""
        self.state = STOPPED
        self.reason = 'stopped: safe pressure sent'

    def _enter_safe(self, reason: str) -> None:
        self.state = SAFE
        self.reason = reason

    # --- reporting -------------------------------------------------------------------
    def level(self) -> str:
        """Diagnostic level: OK while waiting or running, WARN when safe, ERROR after a failure."""
        if self.state == SAFE:
            return 'ERROR' if self.reason.startswith('control step failed') else 'WARN'
        return 'OK'

    def values(self) -> dict:
        """Counters and state for /diagnostics."""
        return {'state': self.state, 'state_reason': self.reason,
                'watchdog_timeout_s': self.watchdog_timeout_s,
                'startup_grace_s': self.startup_grace_s,
                'watchdog_trips': self.watchdog_trips,
                'startup_timeouts': self.startup_timeouts,
                'angles_accepted': self.accepted,
                'angles_rejected_nonfinite': self.nonfinite,
                'angles_rejected_implausible': self.implausible,
                'plausible_angle_limit_rad': self.angle_limit_rad,
                'control_step_failures': self.step_failures}


def reject_message(kind: str, angle_rad: float, count: int, limit_rad: float) -> str:
    """Return the throttled warning for a rejected angle."""
    what = 'non-finite' if kind == NONFINITE else \
        f'implausible (|angle| > theta_crit + margin = {limit_rad:.4g} rad)'
    return (f'{what} angle {float(angle_rad)!r} rad ignored ({count} so far); it does not feed '
            'the watchdog')
