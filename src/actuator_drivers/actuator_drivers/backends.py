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

"""Where the regulator driver sends its setpoints: a small interface and two backends.

A backend turns a Setpoint (calibration.py) into hardware output. It has
`open()`, `send(setpoint) -> measured pressure [Pa] or None`, `close()`,
a `name` and `measures_pressure`; every failure is raised as BackendError,
upon which the driver falls to 0 Pa. Built in:

- `dry_run`: sends nothing; the node logs and publishes what it would send.
- `serial`: the line protocol of serial_protocol.py over pyserial to a
  microcontroller with a DAC.

A lab adds its own DAQ without editing this package: a class with the same
methods, and a factory `make(options, calibration, log)` registered under the
entry-point group `actuator_drivers.regulator_backends` in its own setup.py
(`'my_daq = my_pkg.my_backend:make'`); `backend:=my_daq` then selects it.
"""

from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Callable, Optional

from . import serial_protocol as proto
from .calibration import RegulatorCalibration, Setpoint

ENTRY_POINT_GROUP = 'actuator_drivers.regulator_backends'


class BackendError(RuntimeError):
    """The hardware path failed (port gone, no acknowledgment, firmware error)."""


@dataclass(frozen=True)
class BackendOptions:
    """Hold the options of a regulator backend.

    port: device or address (serial: /dev/ttyACM0); baud_rate [Bd]; ack_timeout_s:
    longest wait for a reply [s]; watchdog_ms: firmware watchdog armed at open (0 = off).
    """

    port: str = '/dev/ttyACM0'
    baud_rate: int = 115200
    ack_timeout_s: float = 0.1
    watchdog_ms: int = 500


class DryRunBackend:
    """Sends nothing; remembers the last setpoint (the node logs and publishes it)."""

    name = 'dry_run'
    measures_pressure = False

    def __init__(self, options: BackendOptions = BackendOptions(), calibration=None,
                 log: Callable[[str], None] = lambda _text: None):
        self.last: Optional[Setpoint] = None
        self._log = log

    def open(self) -> None:
        self._log('dry run: no hardware; setpoints are only logged and published')

    def send(self, setpoint: Setpoint) -> Optional[float]:
        self.last = setpoint
        return None

    def close(self) -> None:
        pass


class SerialBackend:
    """serial_protocol.py over a serial port (USB CDC of a microcontroller with a DAC).

    open(): opens the port, checks the firmware (HELLO: DAC bits must match
    the calibration), arms its watchdog (WDT) and writes 0 counts. send():
    SET <counts>, waits up to ack_timeout_s for the echo, returns the
    measured pressure when the firmware reports its ADC.
    """

    name = 'serial'
    measures_pressure = True

    def __init__(self, options: BackendOptions, calibration: RegulatorCalibration,
                 log: Callable[[str], None] = lambda _text: None, serial_factory=None):
        self.options = options
        self.calibration = calibration
        self.firmware = ''
        self._log = log
        self._factory = serial_factory
        self._port = None

    def _request(self, line: bytes) -> proto.Reply:
        try:
            self._port.write(line)
            self._port.flush()
            raw = self._port.readline(proto.MAX_LINE_BYTES)
        except Exception as exc:  # noqa: BLE001 - pyserial raises SerialException, OSError, ...
            raise BackendError(f'serial port {self.options.port}: {exc}') from exc
        try:
            return proto.parse_reply(raw)
        except proto.ProtocolError as exc:
            raise BackendError(f'serial port {self.options.port}: {exc} '
                               f'(after {line.decode(proto.ENCODING).strip()!r})') from exc

    def open(self) -> None:
        self.close()
        factory = self._factory
        if factory is None:
            import serial  # pyserial (rosdep python3-serial); only the serial backend needs it
            factory = serial.Serial
        try:
            self._port = factory(self.options.port, self.options.baud_rate,
                                 timeout=self.options.ack_timeout_s,
                                 write_timeout=self.options.ack_timeout_s)
            self._port.reset_input_buffer()
        except Exception as exc:  # noqa: BLE001
            self._port = None
            raise BackendError(f'cannot open serial port {self.options.port}: {exc}') from exc
        try:
            hello = proto.expect(self._request(proto.encode_hello()), 'HELLO')
            if hello.dac_bits != self.calibration.dac_bits:
                raise BackendError(
                    f'firmware {hello.firmware} has a {hello.dac_bits}-bit DAC but the '
                    f'calibration says dac_bits = {self.calibration.dac_bits}')
            self.firmware = hello.firmware
            proto.expect(self._request(proto.encode_watchdog(self.options.watchdog_ms)), 'WDT',
                         self.options.watchdog_ms)
            self.send(self.calibration.zero())
        except (BackendError, proto.ProtocolError) as exc:
            self.close()
            raise BackendError(str(exc)) from exc
        self._log(f'serial: firmware {self.firmware} on {self.options.port} at '
                  f'{self.options.baud_rate} Bd, watchdog {self.options.watchdog_ms} ms')

    def send(self, setpoint: Setpoint) -> Optional[float]:
        if self._port is None:
            raise BackendError(f'serial port {self.options.port} is not open')
        try:
            reply = proto.expect(self._request(proto.encode_set(setpoint.counts)), 'SET',
                                 setpoint.counts)
        except proto.ProtocolError as exc:
            raise BackendError(f'serial port {self.options.port}: {exc}') from exc
        if reply.adc_counts is None:
            return None
        return self.calibration.measured_pa(reply.adc_counts)

    def close(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except Exception:  # noqa: BLE001 - closing a vanished port must not raise
                pass


BUILTIN_BACKENDS = {'dry_run': DryRunBackend, 'serial': SerialBackend}


def available_backends() -> dict:
    """Backend name -> factory(options, calibration, log): built-ins, registered entry points."""
    found = dict(BUILTIN_BACKENDS)
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        found.setdefault(entry.name, entry)
    return found


def make_backend(name: str, options: BackendOptions, calibration: RegulatorCalibration,
                 log: Callable[[str], None] = lambda _text: None):
    """Return the backend called `name`; ValueError naming the available ones if there is none."""
    found = available_backends()
    if name not in found:
        raise ValueError(f'no regulator backend {name!r}; available: {", ".join(sorted(found))}')
    factory = found[name]
    if hasattr(factory, 'load'):  # an entry point
        factory = factory.load()
    return factory(options, calibration, log)
