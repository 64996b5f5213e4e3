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

"""The known lag of the plant and a predictor that runs the nominal plant on the commands
(no rclpy).

The camera sees the angle through a chain the static model of the paper
leaves out (docs/controller.md, section 5): command latency L (frame ->
command over DDS), tube delay T_d, first-order regulator lag tau, and
second-order bending dynamics (omega_n, zeta):

    u(t - L - T_d) --tau--> p --dead zone + static design model--> theta_s --(omega_n, zeta)--> y

`PlantPredictor` integrates exactly this chain with the NOMINAL static model
from the commands the controller sent, so that at every camera sample it
says what the nominal plant would show now. The controller compares that
with the measurement (the model error, not the lag, is what it corrects).

Integration between events (sample times, command arrivals) in equal
substeps of at most max_substep_s: the lag exactly (zero-order hold on the
regulator setpoint), the bending exactly (closed-form matrix exponential of
the second-order system) driven by the mean of theta_s at both ends of the
substep. Against plant_sim's 1 ms simulation the predicted angle agrees to
better than 1e-3 rad on staircase steps (tests).
"""

import math
from dataclasses import dataclass

from actuator_model.rig import NOMINAL_LAG
from actuator_ros_utils.param_spec import is_finite_real


@dataclass(frozen=True)
class LagModel:
    """Linear pressure-to-angle dynamics of the plant (defaults: actuator_model.rig, SI units).

    internal_step_s is the resolution of the linearised analysis
    (stability.lifted_plant); the predictor has its own substep.
    """

    regulator_time_constant_s: float = NOMINAL_LAG.regulator_time_constant_s
    tube_delay_s: float = NOMINAL_LAG.tube_delay_s
    natural_frequency_rad_s: float = NOMINAL_LAG.natural_frequency_rad_s
    damping_ratio: float = NOMINAL_LAG.damping_ratio
    internal_step_s: float = 1e-3

    def __post_init__(self):
        for name in ('regulator_time_constant_s', 'natural_frequency_rad_s', 'damping_ratio',
                     'internal_step_s'):
            value = getattr(self, name)
            if not (is_finite_real(value) and value > 0):
                raise ValueError(f'{name} must be a finite number > 0, got {value!r}')
        if not (is_finite_real(self.tube_delay_s) and self.tube_delay_s >= 0):
            raise ValueError(f'tube_delay_s must be finite and >= 0, got {self.tube_delay_s!r}')


def bending_transition(lag: LagModel, step_s: float):
    """e^(A h) of theta'' = wn^2 (theta_s - theta) - 2 zeta wn theta', as (a11, a12, a21, a22).

    A = [[0, 1], [-wn^2, -2 zeta wn]]; e^(A h) = e^(-sigma h) (c I + s (A + sigma I)),
    sigma = zeta wn, c = cos(wd h), s = sin(wd h) / wd with wd^2 = wn^2 (1 - zeta^2)
    (cosh/sinh for zeta > 1, c = 1 and s = h for zeta = 1).
    """
    wn, zeta, h = lag.natural_frequency_rad_s, lag.damping_ratio, float(step_s)
    sigma = zeta * wn
    wd2 = wn * wn * (1.0 - zeta * zeta)
    if wd2 > 0.0:
        wd = math.sqrt(wd2)
        c, s = math.cos(wd * h), math.sin(wd * h) / wd
    elif wd2 < 0.0:
        wd = math.sqrt(-wd2)
        c, s = math.cosh(wd * h), math.sinh(wd * h) / wd
    else:
        c, s = 1.0, h
    e = math.exp(-sigma * h)
    return (e * (c + sigma * s), e * s, -e * wn * wn * s, e * (c - sigma * s))


class PlantPredictor:
    """Nominal plant (static `model` + `lag`) driven by the commands, on its own clock.

    Use: `advance(dt_s)` to the next sample, read `angle_rad`, then
    `command(u_pa)` for the command computed now (it reaches the regulator
    after latency_s + tube delay).
    """

    def __init__(self, model, lag: LagModel = LagModel(), latency_s: float = 0.0,
                 max_substep_s: float = 0.005):
        if not (math.isfinite(latency_s) and latency_s >= 0):
            raise ValueError(f'latency_s must be finite and >= 0, got {latency_s!r}')
        if not (math.isfinite(max_substep_s) and max_substep_s > 0):
            raise ValueError(f'max_substep_s must be > 0, got {max_substep_s!r}')
        self.model = model
        self.lag = lag
        self.delay_s = float(latency_s) + lag.tube_delay_s
        self.max_substep_s = float(max_substep_s)
        self._tau = lag.regulator_time_constant_s
        self._cache = {}
        self.reset()

    def reset(self, pressure_pa: float = 0.0) -> None:
        """At rest at chamber pressure pressure_pa [Pa] (also the setpoint), no command pending."""
        p = float(pressure_pa)
        self.time_s = 0.0
        self.pressure_pa = p
        self.setpoint_pa = p
        self.angle_rad = self._static(p)
        self.angular_velocity_rad_s = 0.0
        self._queue = []  # (time the command reaches the regulator, pressure)

    def _static(self, pressure_pa: float) -> float:
        return self.model.angle_rad(pressure_pa - self.model.dead_zone_pa)

    @property
    def static_angle_rad(self) -> float:
        """theta_s of the chamber pressure now: where the angle is heading [rad]."""
        return self._static(self.pressure_pa)

    def command(self, pressure_pa: float) -> None:
        """The command computed now [Pa]; it reaches the regulator delay_s later."""
        self._queue.append((self.time_s + self.delay_s, float(pressure_pa)))

    def advance(self, duration_s: float) -> None:
        """Integrate the model duration_s [s] forward, applying the commands as they arrive."""
        if not (math.isfinite(duration_s) and duration_s >= 0):
            raise ValueError(f'duration_s must be finite and >= 0, got {duration_s!r}')
        end = self.time_s + duration_s
        queue = self._queue
        while True:
            while queue and queue[0][0] <= self.time_s + 1e-12:
                self.setpoint_pa = queue.pop(0)[1]
            stop = min(end, queue[0][0]) if queue else end
            if stop <= self.time_s + 1e-12:
                break
            self._integrate(stop - self.time_s)
            self.time_s = stop
        self.time_s = end

    def _transition(self, step_s):
        key = round(step_s, 12)
        value = self._cache.get(key)
        if value is None:
            if len(self._cache) > 64:  # jittery periods: do not grow without bound
                self._cache.clear()
            value = bending_transition(self.lag, step_s) + (math.exp(-step_s / self._tau),)
            self._cache[key] = value
        return value

    def _integrate(self, span_s: float) -> None:
        count = max(1, math.ceil(span_s / self.max_substep_s - 1e-9))
        a11, a12, a21, a22, decay = self._transition(span_s / count)
        u, p, theta, omega = self.setpoint_pa, self.pressure_pa, self.angle_rad, \
            self.angular_velocity_rad_s
        static = self._static
        ts_old = static(p)
        for _ in range(count):
            p = u + (p - u) * decay
            ts_new = static(p)
            target = 0.5 * (ts_old + ts_new)
            # Exact step of the second-order system towards a constant target.
            d_theta = theta - target
            theta, omega = target + a11 * d_theta + a12 * omega, a21 * d_theta + a22 * omega
            ts_old = ts_new
        self.pressure_pa, self.angle_rad, self.angular_velocity_rad_s = p, theta, omega
