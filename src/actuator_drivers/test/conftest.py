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

"""Fixtures of the actuator_drivers tests: a fake regulator firmware on a pseudo-terminal."""

import os
import re
import select
import threading
import time
import tty

import pytest


class FakeFirmware:
    """The microcontroller end of serial_protocol.py on the master side of a pty.

    `port` is the slave's path, for pyserial or the regulator node. Every
    received line is kept with its arrival time (time.monotonic()) in
    `lines`. `mode`: 'ok' (answer as the protocol says), 'silent' (never
    answer), 'error' (answer ERR). `adc` True reports ADC counts with SET
    (counts * 1023 // 4095, i.e. a monitor that reads what was set).
    """

    def __init__(self, dac_bits=12, adc=True):
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)
        tty.setraw(self.master)
        self.port = os.ttyname(self._slave)
        self.dac_bits, self.adc, self.mode = dac_bits, adc, 'ok'
        self.lines = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _reply(self, line):
        if self.mode == 'silent':
            return None
        if self.mode == 'error':
            return 'ERR refused by test'
        if line == 'HELLO':
            return f'OK HELLO fake-dac {self.dac_bits}'
        match = re.fullmatch(r'(WDT|SET) (\d+)', line)
        if not match:
            return f'ERR unknown request {line!r}'
        if match.group(1) == 'SET' and self.adc:
            return f'OK SET {match.group(2)} {int(match.group(2)) * 1023 // 4095}'
        return f'OK {line}'

    def _run(self):
        buffer = b''
        while not self._stop.is_set():
            ready, _, _ = select.select([self.master], [], [], 0.02)
            if not ready:
                continue
            try:
                chunk = os.read(self.master, 4096)
            except OSError:  # no one has the slave open right now
                time.sleep(0.01)
                continue
            buffer += chunk
            while b'\n' in buffer:
                raw, buffer = buffer.split(b'\n', 1)
                line = raw.decode('ascii', 'replace').rstrip('\r')
                with self._lock:
                    self.lines.append((time.monotonic(), line))
                reply = self._reply(line)
                if reply is not None:
                    os.write(self.master, (reply + '\n').encode('ascii'))

    def received(self):
        """Return the lines received so far (without times)."""
        with self._lock:
            return [line for _, line in self.lines]

    def timed(self):
        with self._lock:
            return list(self.lines)

    def set_counts(self):
        """Return the counts of every SET received so far."""
        return [int(line.split()[1]) for line in self.received() if line.startswith('SET ')]

    def close(self):
        self._stop.set()
        self._thread.join(timeout=2.0)
        for fd in (self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass


@pytest.fixture
def firmware():
    fake = FakeFirmware()
    try:
        yield fake
    finally:
        fake.close()
