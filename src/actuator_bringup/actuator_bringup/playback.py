"""Timing of bag playback (no rclpy).

Each message gets an absolute deadline on the monotonic clock,
`t0 + (stamp - bag_start - start_offset) / rate`, computed from its recorded
timestamp, so delays (a slow publish, a late wake-up) never accumulate the
way chained `sleep(dt)` calls would.
"""

from __future__ import annotations

import time
from dataclasses import dataclass


@dataclass(frozen=True)
class PlaybackTiming:
    """Where playback starts in the bag and how fast it runs."""

    bag_start_ns: int
    start_offset_s: float = 0.0
    rate: float = 1.0

    def __post_init__(self):
        if not self.rate > 0:
            raise ValueError(f'rate must be > 0, got {self.rate}')
        if self.start_offset_s < 0:
            raise ValueError(f'start offset must be >= 0 s, got {self.start_offset_s}')

    def due_s(self, stamp_ns: int):
        """Seconds after playback start at which the message is due; None if skipped."""
        since_start_s = (stamp_ns - self.bag_start_ns) * 1e-9 - self.start_offset_s
        if since_start_s < -1e-9:
            return None
        return max(0.0, since_start_s) / self.rate


class DeadlineClock:
    """Waits for deadlines measured from `start()` on a monotonic clock.

    Sleeps until shortly before the deadline, then polls, so the wake-up error
    stays well under a millisecond on an idle machine.
    """

    def __init__(self, clock=time.monotonic, sleep=time.sleep, spin_margin_s: float = 0.002):
        self._clock = clock
        self._sleep = sleep
        self._margin_s = spin_margin_s
        self.t0 = None

    def start(self) -> None:
        self.t0 = self._clock()

    def wait_until(self, due_s: float, should_stop=lambda: False) -> bool:
        """Block until t0 + due_s; False if should_stop() became true first."""
        deadline = self.t0 + due_s
        while True:
            if should_stop():
                return False
            remaining = deadline - self._clock()
            if remaining <= 0:
                return True
            self._sleep(min(remaining - self._margin_s, 0.1) if remaining > self._margin_s
                        else 0.0)

    def lateness_s(self, due_s: float) -> float:
        return self._clock() - (self.t0 + due_s)
