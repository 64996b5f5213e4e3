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

"""Regulator backends: dry run, and the serial backend against a fake firmware on a pty."""

import time

import pytest

from actuator_drivers import backends
from actuator_drivers.backends import (BackendError, BackendOptions, DryRunBackend,
                                       SerialBackend, available_backends, make_backend)
from actuator_drivers.calibration import RegulatorCalibration

CAL = RegulatorCalibration()


def serial_backend(port):
    return SerialBackend(BackendOptions(port=port, ack_timeout_s=0.2, watchdog_ms=500), CAL)


def test_open_greets_arms_the_watchdog_and_writes_zero(firmware):
    backend = serial_backend(firmware.port)
    backend.open()
    try:
        assert firmware.received() == ['HELLO', 'WDT 500', 'SET 0']
        assert backend.firmware == 'fake-dac'
        measured = backend.send(CAL.setpoint(50e3))
        assert firmware.received()[-1] == 'SET 2048'
        assert measured == pytest.approx(CAL.measured_pa(2048 * 1023 // 4095))
    finally:
        backend.close()


def test_no_reading_when_the_firmware_reports_none(firmware):
    firmware.adc = False
    backend = serial_backend(firmware.port)
    backend.open()
    try:
        assert backend.send(CAL.setpoint(10e3)) is None
    finally:
        backend.close()


def test_a_dac_of_another_resolution_is_refused(firmware):
    firmware.dac_bits = 10
    with pytest.raises(BackendError, match='10-bit DAC.*dac_bits = 12'):
        serial_backend(firmware.port).open()


def test_a_silent_firmware_is_an_error_within_the_ack_timeout(firmware):
    backend = serial_backend(firmware.port)
    backend.open()
    firmware.mode = 'silent'
    start = time.monotonic()
    with pytest.raises(BackendError, match='no reply'):
        backend.send(CAL.setpoint(20e3))
    assert time.monotonic() - start < 2.0
    backend.close()


def test_firmware_errors_are_backend_errors(firmware):
    backend = serial_backend(firmware.port)
    backend.open()
    firmware.mode = 'error'
    with pytest.raises(BackendError, match='refused by test'):
        backend.send(CAL.setpoint(20e3))
    backend.close()


def test_a_missing_port_is_a_clear_error(tmp_path):
    with pytest.raises(BackendError, match='cannot open serial port .*ttyNOPE'):
        serial_backend(str(tmp_path / 'ttyNOPE')).open()
    with pytest.raises(BackendError, match='not open'):
        serial_backend(str(tmp_path / 'ttyNOPE')).send(CAL.zero())


def test_dry_run_sends_nothing_and_remembers():
    logged = []
    backend = DryRunBackend(BackendOptions(), CAL, logged.append)
    backend.open()
    assert backend.send(CAL.setpoint(1e3)) is None and backend.last.pressure_pa == 1e3
    assert logged and 'dry run' in logged[0]


def test_unknown_backend_names_the_available_ones():
    with pytest.raises(ValueError, match='dry_run, serial'):
        make_backend('nidaq', BackendOptions(), CAL)


def test_a_lab_backend_registered_as_an_entry_point_is_found(monkeypatch):
    made = []

    class Entry:
        name = 'lab_daq'

        @staticmethod
        def load():
            return lambda options, calibration, log: made.append(options.port) or 'daq'

    monkeypatch.setattr(backends, 'entry_points', lambda group: [Entry] if
                        group == backends.ENTRY_POINT_GROUP else [])
    assert 'lab_daq' in available_backends()
    assert make_backend('lab_daq', BackendOptions(port='Dev1/ao0'), CAL) == 'daq'
    assert made == ['Dev1/ao0']
