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

"""The regulator driver's decisions, without ROS: parameters, clamping, timeout, resend.

`build_regulator_config(values)` maps the node's parameter values (SPECS)
onto a RegulatorCalibration, BackendOptions and the timing; it raises
ValueError with the reason for an inconsistent set. `RegulatorLogic` says
what to send and when:

- a finite command is clamped and mapped (calibration.py) and sent at once;
  a non-finite one is ignored (never fed to the timeout);
- no command for command_timeout_s -> 0 Pa, reported once ('timeout');
  the next command resumes ('resumed');
- the current setpoint is re-sent every resend_period_s, so that the
  firmware's own watchdog (serial_protocol.py) only fires when the PC side
  is gone;
- `force_zero()` (backend error, shutdown) sets 0 Pa until the next command.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple, Optional

from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA
from actuator_ros_utils.command_timeout import (MAX_TIMEOUT_REASON, MAX_TIMEOUT_S,
                                               CommandTimeout)
from actuator_ros_utils.param_spec import ParamSpec

from .backends import BackendOptions, available_backends
from .backoff import BackoffParameters
from .calibration import SAFETY_CAP_PA, SIGNAL_UNITS, RegulatorCalibration, Setpoint

_C = RegulatorCalibration()
_B = BackendOptions()

SPECS = (
    ParamSpec('backend', 'dry_run', 'Where setpoints go: serial (microcontroller with a DAC, '
              'docs/bench.md) or dry_run (log and publish only)',
              choices=tuple(sorted(available_backends())), read_only=True),
    ParamSpec('port', _B.port, 'Serial port (or the address a lab backend takes)',
              read_only=True),
    ParamSpec('baud_rate', _B.baud_rate, 'Serial baud rate', 'Bd', 300, 4_000_000,
              read_only=True),
    ParamSpec('ack_timeout_s', _B.ack_timeout_s, 'Longest wait for the firmware\'s reply', 's',
              0.001, 5.0, read_only=True),
    ParamSpec('firmware_watchdog_ms', _B.watchdog_ms, 'Firmware falls to 0 counts by itself '
              'when no SET arrives for this long: it covers the driver killed or the cable '
              'gone, so it cannot be off; ' + MAX_TIMEOUT_REASON, 'ms', 1,
              int(1000 * MAX_TIMEOUT_S), read_only=True),
    ParamSpec('command_timeout_s', 0.5, 'No actuator/pressure_cmd for this long -> 0 Pa; '
              + MAX_TIMEOUT_REASON, 's', 0.05, MAX_TIMEOUT_S, read_only=True),
    ParamSpec('resend_period_s', 0.1, 'The setpoint is re-sent this often (keeps the firmware '
              'watchdog fed)', 's', 0.01, 1.0, read_only=True),
    ParamSpec('retry_initial_s', 0.5, 'First delay before reopening a failed backend', 's',
              0.01, 60.0, read_only=True),
    ParamSpec('retry_max_s', 10.0, 'Longest delay between reopening attempts', 's', 0.01,
              600.0, read_only=True),
    ParamSpec('rated_max_pa', _C.rated_max_pa, 'Top of the regulator\'s rated set pressure '
              'range (ITV0010: 0.1 MPa)', 'Pa', 1e3, 1e7, read_only=True),
    ParamSpec('safety_cap_pa', NOMINAL_RATED_PRESSURE_PA, 'The pressure limit: commands are '
              'clamped to [0, min(this, rated_max_pa)]. Set at start-up only; default the '
              'nominal actuator\'s rated limit p_dead + 0.95 p_crit; at most the 60 kPa of the '
              'safety regulator', 'Pa', 1e3, SAFETY_CAP_PA, read_only=True),
    ParamSpec('signal_unit', _C.signal_unit, 'Unit of the regulator input signal',
              choices=SIGNAL_UNITS, read_only=True),
    ParamSpec('signal_offset', _C.signal_offset, 'Input signal for 0 Pa (eq. 1 of '
              'calibration.py)', 'signal unit', -1e3, 1e3, read_only=True),
    ParamSpec('signal_gain_per_pa', _C.signal_gain_per_pa, 'Input signal per Pa (ITV0010 at '
              '0-5 V: 5 V / 100 kPa)', 'signal unit/Pa', 1e-12, 1.0, read_only=True),
    ParamSpec('signal_min', _C.signal_min, 'Lowest input signal the regulator accepts',
              'signal unit', -1e3, 1e3, read_only=True),
    ParamSpec('signal_max', _C.signal_max, 'Highest input signal the regulator accepts',
              'signal unit', -1e3, 1e3, read_only=True),
    ParamSpec('dac_bits', _C.dac_bits, 'Resolution of the microcontroller\'s DAC', 'bit',
              1, 24, read_only=True),
    ParamSpec('dac_signal_at_zero', _C.dac_signal_at_zero, 'Signal the DAC gives at 0 counts',
              'signal unit', -1e3, 1e3, read_only=True),
    ParamSpec('dac_signal_at_full_scale', _C.dac_signal_at_full_scale,
              'Signal the DAC gives at 2^dac_bits - 1 counts', 'signal unit', -1e3, 1e3,
              read_only=True),
    ParamSpec('monitor_offset_pa', _C.monitor_offset_pa, 'Measured pressure at 0 ADC counts',
              'Pa', -1e6, 1e6, read_only=True),
    ParamSpec('monitor_gain_pa_per_count', _C.monitor_gain_pa_per_count,
              'Measured pressure per ADC count of the monitor output', 'Pa/count', 0.0, 1e6,
              read_only=True),
)
_CALIBRATION_NAMES = ('rated_max_pa', 'safety_cap_pa', 'signal_unit', 'signal_offset',
                      'signal_gain_per_pa', 'signal_min', 'signal_max', 'dac_bits',
                      'dac_signal_at_zero', 'dac_signal_at_full_scale', 'monitor_offset_pa',
                      'monitor_gain_pa_per_count')


@dataclass(frozen=True)
class RegulatorConfig:
    """Everything the regulator node is configured with."""

    backend: str
    options: BackendOptions
    calibration: RegulatorCalibration
    command_timeout_s: float
    resend_period_s: float
    retry: BackoffParameters

    @property
    def tick_s(self) -> float:
        """Period of the node's timer: fine enough to meet the timeout within 1/5 of it [s]."""
        return min(self.resend_period_s, self.command_timeout_s / 5.0)


def build_regulator_config(values: dict) -> RegulatorConfig:
    """RegulatorConfig from parameter values {name: value}; ValueError with the reason."""
    calibration = RegulatorCalibration(**{name: values[name] for name in _CALIBRATION_NAMES})
    options = BackendOptions(port=values['port'], baud_rate=values['baud_rate'],
                             ack_timeout_s=values['ack_timeout_s'],
                             watchdog_ms=values['firmware_watchdog_ms'])
    watchdog_s = options.watchdog_ms / 1000.0
    if watchdog_s and watchdog_s < 2.0 * values['resend_period_s'] + options.ack_timeout_s:
        raise ValueError(f'firmware_watchdog_ms = {options.watchdog_ms} would fire between two '
                         f're-sends: make it >= 2 x resend_period_s + ack_timeout_s = '
                         f'{1000 * (2 * values["resend_period_s"] + options.ack_timeout_s):g} '
                         'ms, or 0 (off)')
    retry = BackoffParameters(initial_s=values['retry_initial_s'], max_s=values['retry_max_s'])
    return RegulatorConfig(values['backend'], options, calibration,
                           values['command_timeout_s'], values['resend_period_s'], retry)


class Action(NamedTuple):
    """What to send now, and why.

    event: None (a plain command), 'resend', 'timeout', 'resumed', 'zero'.
    """

    setpoint: Setpoint
    event: Optional[str] = None


class RegulatorLogic:
    """Current setpoint, command timeout and resend schedule (times: monotonic s)."""

    def __init__(self, calibration: RegulatorCalibration, command_timeout_s: float,
                 resend_period_s: float):
        self.calibration = calibration
        self.resend_period_s = resend_period_s
        self._timeout = CommandTimeout(command_timeout_s)
        self.current = calibration.zero()
        self._last_send_s = None
        self.ignored = 0
        self.clamped = 0

    @property
    def timed_out(self) -> bool:
        return self._timeout.timed_out

    def command(self, pressure_pa, now_s: float) -> Optional[Action]:
        """Return the action for a received command, or None if it is not a finite number."""
        if not (isinstance(pressure_pa, (int, float)) and math.isfinite(pressure_pa)):
            self.ignored += 1
            return None
        setpoint = self.calibration.setpoint(pressure_pa)
        self.clamped += setpoint.clamped
        event = self._timeout.command(now_s)
        self.current = setpoint
        return Action(setpoint, 'resumed' if event == 'resumed' else None)

    def tick(self, now_s: float) -> Optional[Action]:
        """'timeout' (0 Pa, once), 'resend' when due, else None."""
        if self._timeout.check(now_s) == 'timeout':
            self.current = self.calibration.zero()
            return Action(self.current, 'timeout')
        if self._last_send_s is None or now_s - self._last_send_s >= self.resend_period_s:
            return Action(self.current, 'resend')
        return None

    def mark_sent(self, now_s: float) -> None:
        self._last_send_s = now_s

    def force_zero(self) -> Action:
        """0 Pa now (backend error, shutdown); the next command sets a new setpoint."""
        self.current = self.calibration.zero()
        return Action(self.current, 'zero')
