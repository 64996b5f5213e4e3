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

"""Pressure [Pa] -> the regulator's input signal -> DAC counts, and back (pure).

The electro-pneumatic regulator sets an output pressure proportional to an
analog input signal over its rated range. With the paper's SMC ITV0010
(set pressure range 0.001-0.1 MPa; see docs/bench.md for the sources and
what is an assumption) and a 0-5 V input, 5 V asks for 100 kPa:

    signal = signal_offset + signal_gain_per_pa * p                     (1)

A bench calibration replaces the data-sheet line by a measured one
(`fit_signal_line`). The microcontroller's DAC turns counts into the signal:

    signal = dac_signal_at_zero + counts / (2**dac_bits - 1)
             * (dac_signal_at_full_scale - dac_signal_at_zero)          (2)

Commands are clamped to [0, min(safety_cap_pa, rated_max_pa)] before (1);
the signal to [signal_min, signal_max] before (2); counts are rounded to the
nearest and then lowered, if need be, so that the pressure they stand for
(`pressure_of_counts`) never exceeds the cap. An optional pressure reading
(the regulator's monitor output through the microcontroller's ADC) is
`measured = monitor_offset_pa + monitor_gain_pa_per_count * adc_counts`.
"""

import math
from dataclasses import dataclass, fields, replace
from typing import NamedTuple, Sequence

import numpy as np

from actuator_model.rig import SAFETY_CAP_PA
from actuator_ros_utils.param_spec import is_finite_real

#: SMC ITV0010 set pressure range, upper end (0.1 MPa); docs/bench.md has the source.
ITV0010_RATED_MAX_PA = 100e3
SIGNAL_UNITS = ('V', 'mA')


class Setpoint(NamedTuple):
    """One command as the driver sends it.

    requested_pa: the command received; pressure_pa: after clamping;
    signal: regulator input [signal_unit]; counts: DAC code;
    sent_pa: the pressure the counts stand for (quantised); clamped: True
    if the request was outside [0, max_pressure_pa].
    """

    requested_pa: float
    pressure_pa: float
    signal: float
    counts: int
    sent_pa: float
    clamped: bool


@dataclass(frozen=True)
class RegulatorCalibration:
    """Linear map of eq. (1) and (2) with its limits; defaults: ITV0010, 0-5 V, 12-bit DAC."""

    rated_max_pa: float = ITV0010_RATED_MAX_PA
    safety_cap_pa: float = SAFETY_CAP_PA
    signal_unit: str = 'V'
    signal_offset: float = 0.0
    signal_gain_per_pa: float = 5.0 / ITV0010_RATED_MAX_PA
    signal_min: float = 0.0
    signal_max: float = 5.0
    dac_bits: int = 12
    dac_signal_at_zero: float = 0.0
    dac_signal_at_full_scale: float = 5.0
    monitor_offset_pa: float = 0.0
    monitor_gain_pa_per_count: float = ITV0010_RATED_MAX_PA / 1023.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in (float, 'float') and not is_finite_real(value):
                raise ValueError(f'{f.name} must be a finite number, got {value!r}')
        if self.signal_unit not in SIGNAL_UNITS:
            raise ValueError(f'signal_unit must be one of {", ".join(SIGNAL_UNITS)}, '
                             f'got {self.signal_unit!r}')
        if self.rated_max_pa <= 0.0:
            raise ValueError(f'rated_max_pa must be > 0 Pa, got {self.rated_max_pa!r}')
        if not 0.0 < self.safety_cap_pa <= SAFETY_CAP_PA:
            raise ValueError(f'safety_cap_pa must be in (0, {SAFETY_CAP_PA:g}] Pa, '
                             f'got {self.safety_cap_pa!r}')
        if self.signal_gain_per_pa <= 0.0:
            raise ValueError('signal_gain_per_pa must be > 0 (more signal, more pressure), '
                             f'got {self.signal_gain_per_pa!r}')
        if self.signal_max <= self.signal_min:
            raise ValueError(f'signal_max ({self.signal_max!r}) must exceed signal_min '
                             f'({self.signal_min!r})')
        if not self.signal_min <= self.signal_offset <= self.signal_max:
            raise ValueError(f'signal_offset ({self.signal_offset!r} {self.signal_unit}, the '
                             f'signal for 0 Pa) must lie in [signal_min, signal_max] = '
                             f'[{self.signal_min!r}, {self.signal_max!r}]: 0 Pa must be sendable')
        if not isinstance(self.dac_bits, int) or not 1 <= self.dac_bits <= 24:
            raise ValueError(f'dac_bits must be an integer in [1, 24], got {self.dac_bits!r}')
        if self.dac_signal_at_full_scale <= self.dac_signal_at_zero:
            raise ValueError('dac_signal_at_full_scale must exceed dac_signal_at_zero, got '
                             f'{self.dac_signal_at_full_scale!r} <= {self.dac_signal_at_zero!r}')
        if not (self.dac_signal_at_zero <= self.signal_offset <= self.dac_signal_at_full_scale):
            raise ValueError(f'the DAC range [{self.dac_signal_at_zero!r}, '
                             f'{self.dac_signal_at_full_scale!r}] {self.signal_unit} cannot '
                             f'produce the 0 Pa signal {self.signal_offset!r}')

    def replace(self, **changes) -> 'RegulatorCalibration':
        return replace(self, **changes)

    @property
    def max_pressure_pa(self) -> float:
        """Highest pressure ever sent: min(safety cap, rated range) [Pa]."""
        return min(self.safety_cap_pa, self.rated_max_pa)

    @property
    def max_counts(self) -> int:
        return (1 << self.dac_bits) - 1

    def signal_of_pressure(self, pressure_pa: float) -> float:
        """Eq. (1), clamped to [signal_min, signal_max] [signal_unit]."""
        signal = self.signal_offset + self.signal_gain_per_pa * pressure_pa
        return min(self.signal_max, max(self.signal_min, signal))

    def pressure_of_signal(self, signal: float) -> float:
        """Inverse of eq. (1) [Pa]."""
        return (signal - self.signal_offset) / self.signal_gain_per_pa

    def counts_of_signal(self, signal: float) -> int:
        """Inverse of eq. (2), rounded to the nearest code in [0, max_counts]."""
        span = self.dac_signal_at_full_scale - self.dac_signal_at_zero
        counts = round((signal - self.dac_signal_at_zero) / span * self.max_counts)
        return int(min(self.max_counts, max(0, counts)))

    def signal_of_counts(self, counts: int) -> float:
        """Eq. (2) [signal_unit]."""
        span = self.dac_signal_at_full_scale - self.dac_signal_at_zero
        return self.dac_signal_at_zero + counts / self.max_counts * span

    def pressure_of_counts(self, counts: int) -> float:
        """Return the pressure a DAC code asks the regulator for [Pa]."""
        return self.pressure_of_signal(self.signal_of_counts(counts))

    def measured_pa(self, adc_counts: int) -> float:
        """Pressure read back through the monitor output [Pa]."""
        return self.monitor_offset_pa + self.monitor_gain_pa_per_count * adc_counts

    def setpoint(self, requested_pa: float) -> Setpoint:
        """Clamp, map and quantise one command; ValueError if it is not a finite number."""
        if not (isinstance(requested_pa, (int, float)) and math.isfinite(requested_pa)):
            raise ValueError(f'pressure command must be a finite number, got {requested_pa!r}')
        top = self.max_pressure_pa
        pressure = min(top, max(0.0, float(requested_pa)))
        signal = self.signal_of_pressure(pressure)
        counts = self.counts_of_signal(signal)
        # Rounding up by half a code must not take the regulator over the cap.
        while counts > 0 and self.pressure_of_counts(counts) > top:
            counts -= 1
        return Setpoint(float(requested_pa), pressure, signal, counts,
                        self.pressure_of_counts(counts), pressure != requested_pa)

    def zero(self) -> Setpoint:
        """Return the safe state: 0 Pa."""
        return self.setpoint(0.0)


class SignalLine(NamedTuple):
    """Eq. (1) fitted to bench data: offset, gain and the RMS pressure residual [Pa]."""

    signal_offset: float
    signal_gain_per_pa: float
    rms_residual_pa: float


def fit_signal_line(signals: Sequence[float], pressures_pa: Sequence[float]) -> SignalLine:
    """Least-squares eq. (1) from pairs (signal applied, pressure read on a reference gauge).

    Fits p = a + b * signal (the gauge's error is in p), then inverts it:
    signal_offset = -a / b, signal_gain_per_pa = 1 / b.
    """
    s = np.asarray(signals, dtype=float)
    p = np.asarray(pressures_pa, dtype=float)
    if s.shape != p.shape or s.ndim != 1 or s.size < 2:
        raise ValueError('need at least two (signal, pressure) pairs of equal length')
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(p))):
        raise ValueError('signals and pressures must be finite')
    if np.ptp(s) == 0.0:
        raise ValueError('the signals must not all be equal')
    b, a = np.polyfit(s, p, 1)
    if b <= 0.0:
        raise ValueError(f'pressure falls as the signal rises (slope {b:.6g} Pa per unit): '
                         'check the wiring and the readings')
    residual = p - (a + b * s)
    return SignalLine(float(-a / b), float(1.0 / b), float(np.sqrt(np.mean(residual ** 2))))
