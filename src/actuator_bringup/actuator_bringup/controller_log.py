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

"""The freezes a controller reported in its log, on a run's time axis (no rclpy).

The controller node freezes its loop while its commands are not seen applied
(operator_controller.applied): it publishes the safe pressure meanwhile, and
after the freeze starts its controller afresh and holds the first command
until the applier has settled. A run's record shows the freeze only as 0 Pa
commands; the log says it. Its lines carry rcutils' default stamp, seconds of
the system clock, the clock the recorder stamps the bag's messages with, so
`frozen_spans_s(text, signals.t0_ns)` puts each freeze on the time axis of
`analysis.load_signals`.
"""

import math
import re

from operator_controller.applied import FROZEN_LOG, RESUMED_LOG, settle_time_s

#: One line of rcutils' default console format: [LEVEL] [seconds] [logger]: message.
LOG_LINE = re.compile(r'^\[(?P<level>[A-Z]+)\] \[(?P<stamp>\d+(?:\.\d*)?)\] '
                      r'\[[^\]]*\]: (?P<message>.*)$')


def frozen_spans_s(log_text: str, t0_ns: int) -> list:
    """[(frozen, resumed)] of each freeze in `log_text`, in s since t0_ns.

    resumed is math.inf for a freeze the log does not see end. Lines in other
    formats (a traceback, a custom RCUTILS_CONSOLE_OUTPUT_FORMAT) are skipped.
    """
    spans, frozen_at = [], None
    for line in log_text.splitlines():
        match = LOG_LINE.match(line.strip())
        if match is None:
            continue
        t_s = float(match['stamp']) - t0_ns * 1e-9
        message = match['message']
        if message.startswith(FROZEN_LOG) and frozen_at is None:
            frozen_at = t_s
        elif message.startswith(RESUMED_LOG) and frozen_at is not None:
            spans.append((frozen_at, t_s))
            frozen_at = None
    if frozen_at is not None:
        spans.append((frozen_at, math.inf))
    return spans


def restarted_after_s(spans, start_s: float, end_s: float, restart_s: float = 0.0) -> float:
    """Return how far into [start_s, end_s] a freeze made the loop start over [s], or 0.

    A freeze drops the actuator towards the safe pressure and the controller
    starts afresh `restart_s` after its resume (it holds its first command
    until the applier has settled: operator_controller.controller_node's
    applied_monitor, settle_s), so a step that a freeze overlaps starts over
    there: its settling moves by up to the time from start_s to the last such
    restart. A span overlaps if its freeze comes before end_s and its restart
    after start_s.
    """
    restarts = [resumed + restart_s for frozen, resumed in spans
                if frozen <= end_s and resumed + restart_s >= start_s]
    return max(restarts) - start_s if restarts else 0.0


def restarted_in_log_s(log_text: str, t0_ns: int, lag, start_s: float, end_s: float) -> float:
    """Return restarted_after_s for the freezes in a controller's log [s].

    lag: the controller's nominal lag (its parameters' `lag`), whose applied.settle_time_s
    is how long it holds its first command after a resume.
    """
    return restarted_after_s(frozen_spans_s(log_text, t0_ns), start_s, end_s,
                             settle_time_s(lag))
