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

"""Do the controller's commands reach an applier? (no rclpy, no logging).

A controller that integrates while nobody applies its commands winds up:
its integrator and its online estimate explain a plant that does not move by
a plant that needs more, and when an applier (a restarted plant, a restarted
regulator driver) takes the commands again it gets the clamp. The node
therefore asks `AppliedMonitor` before every control step and freezes the
controller (no update: no integration, no estimation; it publishes the safe
pressure meanwhile) while the answer is no, then starts it again bumplessly
(`track`) from the applied pressure.

The commands count as applied when

* something subscribes to actuator/pressure_cmd (`graph(subscribers, ...)`),
  and
* every topic on which an applier reports the pressure it applies
  (plant/pressure, actuator/pressure_out, actuator/pressure_measured) that
  has a publisher and has ever reported has reported within `stale_s`
  (a driver without a sensor declares pressure_measured and never
  publishes on it), and its newest report
  follows the commands: it lies within `tolerance` of what the commands
  sent give through the nominal regulator (first-order lag
  `time_constant_s` after the tube delay `delay_s`), anywhere in the last
  `REPORT_SLACK_S` (a report is sampled before it arrives, an applier may
  take a command late). A
  driver's report of what it sent (actuator/pressure_out, an
  `immediate_topics` one) is compared with the commands themselves.

Where no applier reports at all (a bare subscriber), the matched
subscription is all there is to know. A subscriber alone is not enough where
one reports: a recorder or `ros2 topic echo` subscribes too, and after a
SIGKILL the dead applier's subscription stays matched until its lease ends.

After a 'lost' the commands count as applied again only when they have been
for `settle_s` without a break: the applier has followed the safe pressure
long enough for the actuator to be at rest there, so `track` starts from a
true pair (applied pressure, angle).

A loss is seen one to three reports after it happened (the reports lag the
commands); steps in between would integrate against an applier that does
not follow. The node therefore (1) starts its controller afresh after a
loss, and (2) after every start (first angle, watchdog resume, 'back')
makes one step and then holds that first command, without stepping, until
`holds(command)` has been true for `settle_s`: the applier is at the command
and the actuator at rest, so `track(command, angle)` is a true pair and the
integration that follows is against an applier that is known to apply.
"""

import math
from collections import deque
from typing import Mapping, Optional

#: A report is compared with the expected pressure over this window before its arrival [s]:
#: an applier may take the commands this much later than the nominal tube delay (a loaded
#: machine, a relay) without being taken for one that does not follow.
REPORT_SLACK_S = 0.2
#: Tolerance: this much [Pa] plus TOLERANCE_FRACTION of the expected pressure.
TOLERANCE_PA = 1000.0
TOLERANCE_FRACTION = 0.1
#: A reporting topic with a publisher but no report for this long is stale [s], at least.
MIN_STALE_S = 0.5

APPLIED, NOT_APPLIED = 'applied', 'not_applied'
#: How the controller node's log lines of a freeze and of its end begin (a run's record is
#: read against them: actuator_bringup.controller_log).
FROZEN_LOG = 'pressure commands not applied'
RESUMED_LOG = 'pressure commands applied again'
#: Results of AppliedMonitor.check.
STEP, LOST, WAITING, BACK = 'step', 'lost', 'waiting', 'back'



def settle_time_s(lag) -> float:
    """Return how long an applier takes to settle at a command, the actuator with it [s].

    lag: the controller's nominal lag (parameters.LagModel): tube delay, five
    regulator time constants and the bending's 4 / (zeta omega_n).
    """
    return (lag.tube_delay_s + 5.0 * lag.regulator_time_constant_s
            + 4.0 / (lag.damping_ratio * lag.natural_frequency_rad_s))


class AppliedMonitor:
    """Commands sent, applied pressures reported, the graph -> whether the controller may step."""

    def __init__(self, time_constant_s: float, delay_s: float, settle_s: float,
                 stale_s: float = MIN_STALE_S, immediate_topics=()):
        for name, value in (('time_constant_s', time_constant_s), ('delay_s', delay_s),
                            ('settle_s', settle_s), ('stale_s', stale_s)):
            value = float(value)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{name} must be a finite number >= 0, got {value!r}')
        self.time_constant_s = max(float(time_constant_s), 1e-6)
        self.delay_s = float(delay_s)
        self.settle_s = float(settle_s)
        self.stale_s = max(float(stale_s), MIN_STALE_S)
        self.immediate_topics = frozenset(immediate_topics)
        # Commands as (time they take effect at the regulator [s], pressure [Pa]).
        self._history = deque()
        self._base = (-math.inf, 0.0, 0.0)   # (time, expected pressure then, command in force)
        self._reports = {}                   # topic -> (arrival [s], applied [Pa], follows, text)
        self._subscribers = 0
        self._publishers = {}
        self.state = APPLIED   # nothing commanded yet: nothing to wind up
        self.reason = 'no command sent yet'
        self.lost_events = 0
        self._ok_since = None

    # --- inputs ------------------------------------------------------------------------
    def commanded(self, pressure_pa: float, now_s: float) -> None:
        """Note a command [Pa] published at now_s [s]."""
        self._history.append((float(now_s) + self.delay_s, float(pressure_pa)))
        self._prune(float(now_s))

    def reported(self, topic: str, applied_pa: float, now_s: float) -> None:
        """Take an applier's applied pressure [Pa] on `topic`, arrived at now_s [s]."""
        applied, now = float(applied_pa), float(now_s)
        if not math.isfinite(applied):
            self._reports[topic] = (now, applied, False, f'{topic}: {applied!r} Pa')
            return
        expect = self.commanded_pa if topic in self.immediate_topics else self.expected_pa
        expected = [expect(now - REPORT_SLACK_S * k / 4) for k in range(5)]
        tolerance = TOLERANCE_PA + TOLERANCE_FRACTION * max(abs(e) for e in expected)
        low, high = min(expected) - tolerance, max(expected) + tolerance
        follows = low <= applied <= high
        text = (f'{topic} reports {applied:.0f} Pa where the commands give '
                f'{min(expected):.0f}-{max(expected):.0f} Pa')
        self._reports[topic] = (now, applied, follows, text)

    def graph(self, subscribers: int, publishers: Mapping[str, int]) -> None:
        """Update the subscriptions of actuator/pressure_cmd and each report topic's publishers."""
        self._subscribers = int(subscribers)
        self._publishers = {topic: int(count) for topic, count in publishers.items()}

    # --- the answer --------------------------------------------------------------------
    def ok(self, now_s: float) -> Optional[str]:
        """None if the commands are applied now, else why not."""
        if self._subscribers <= 0:
            return 'nothing subscribes to the pressure commands'
        now = float(now_s)
        for topic, count in sorted(self._publishers.items()):
            if count <= 0:
                continue
            report = self._reports.get(topic)
            if report is None:
                continue   # a publisher that never reported (a driver without a sensor)
            if now - report[0] > self.stale_s:
                return f'no applied pressure on {topic} for more than {self.stale_s:g} s'
            if not report[2]:
                return report[3]
        return None

    def check(self, now_s: float) -> str:
        """Before a control step: STEP, LOST (once), WAITING, or BACK (once, then STEP)."""
        why = self.ok(now_s)
        if self.state == APPLIED:
            if why is None:
                self.reason = 'commands applied'
                return STEP
            self.state, self.reason, self._ok_since = NOT_APPLIED, why, None
            self.lost_events += 1
            return LOST
        if why is not None:
            self.reason, self._ok_since = why, None
            return WAITING
        if self._ok_since is None:
            self._ok_since = float(now_s)
        if float(now_s) - self._ok_since < self.settle_s:
            self.reason = 'commands applied again; settling'
            return WAITING
        self.state, self.reason = APPLIED, 'commands applied'
        return BACK

    def reporting(self) -> bool:
        """Return whether some applier reports what it applies (a publisher that has reported)."""
        return any(count > 0 and topic in self._reports
                   for topic, count in self._publishers.items())

    def holds(self, pressure_pa: float, now_s: float) -> bool:
        """Every applier that reports is fresh and at pressure_pa [Pa] (within tolerance).

        True where nobody reports: then nothing better is known.
        """
        target, now = float(pressure_pa), float(now_s)
        tolerance = TOLERANCE_PA + TOLERANCE_FRACTION * abs(target)
        for topic, count in self._publishers.items():
            report = self._reports.get(topic)
            if count <= 0 or report is None:
                continue
            if now - report[0] > self.stale_s or not abs(report[1] - target) <= tolerance:
                return False
        return True

    def applied_pa(self) -> Optional[float]:
        """Return the newest applied pressure any applier reported [Pa], or None."""
        reports = [r for r in self._reports.values() if math.isfinite(r[1])]
        return max(reports)[1] if reports else None

    # --- the nominal regulator -----------------------------------------------------------
    def commanded_pa(self, t_s: float) -> float:
        """Return the command in force at t_s [s] (what a driver reports it sent) [Pa]."""
        u = self._base[2]
        for t_i, u_i in self._history:
            if t_i - self.delay_s > t_s:
                break
            u = u_i
        return u

    def expected_pa(self, t_s: float) -> float:
        """Return the pressure [Pa] the commands sent give at t_s [s] via the nominal regulator."""
        t0, x, u = self._base
        for t_i, u_i in self._history:
            if t_i > t_s:
                break
            x, t0, u = self._lag(x, u, t_i - t0), t_i, u_i
        return self._lag(x, u, t_s - t0)

    def _lag(self, x: float, u: float, dt_s: float) -> float:
        if not math.isfinite(dt_s):
            return u   # from the start: settled at the command in force
        return u + (x - u) * math.exp(-max(dt_s, 0.0) / self.time_constant_s)

    def _prune(self, now_s: float) -> None:
        # Fold commands older than any window asked for into the base state.
        horizon = now_s - REPORT_SLACK_S - 2 * self.stale_s
        while len(self._history) > 1 and self._history[1][0] < horizon:
            t_i, u_i = self._history.popleft()
            t0, x, u = self._base
            self._base = (t_i, self._lag(x, u, t_i - t0), u_i)

    def values(self, now_s: float) -> dict:
        """For /diagnostics."""
        applied = self.applied_pa()
        return {'commands_applied': self.state == APPLIED, 'commands_applied_reason': self.reason,
                'commands_lost_events': self.lost_events,
                'pressure_cmd_subscribers': self._subscribers,
                'applied_pressure_pa': math.nan if applied is None else applied,
                'expected_applied_pressure_pa': self.expected_pa(float(now_s))}
