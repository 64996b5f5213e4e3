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

"""Simulated pneumatic bending actuator: regulator, tube, dead zone, bending dynamics.

Signal chain (all SI: Pa, rad, s), advanced with a fixed internal step dt:

    command u --clamp--> tube delay T_d --> regulator lag tau --> p (chamber)
    p --dead zone + static law (true parameters)--> theta_static(p)
    theta_static --2nd order (omega_n, zeta)--> theta

* The electro-pneumatic regulator is a first-order lag, tau dp/dt = u(t - T_d) - p,
  discretised exactly for a piecewise-constant input (zero-order hold):
  p[k+1] = p[k] + (u[k - N_d] - p[k]) (1 - exp(-dt/tau)), N_d = round(T_d/dt).
  A pure delay commutes with a linear lag, so putting the tube's delay in front
  of the regulator gives the same chamber pressure as putting it behind.
* The setpoint is clamped to [regulator_min_pa, min(regulator_max_pa,
  safety_cap_pa)] (the regulator's range and the 60 kPa safety regulator of
  the paper's Fig. 10). Non-finite commands are ignored: the setpoint stays.
* Static bending, p_eff = max(0, p - p_dead), with the plant's own "true"
  ActuatorParameters, by one of two laws (PlantParameters.static_model):
  'bellows' (default): eq. (10) of the paper. Above p_dead + p_crit eq. (10)
  has no real solution; the actuator stays at theta_crit = n C2/(2 C1) and the
  simulator warns once.
  'exact': the exact moment balance of eqs. (5)-(9) (actuator_model.exact_balance,
  normalisation 'paper': the same small-pressure slope as eq. 10). It has no
  critical pressure and keeps bending; at theta = 2 pi the constant-curvature
  body closes into a full circle and its tip meets its base, so the angle is
  held at 2 pi above that pressure (about 24.6 kPa for Table 1; warned once).
  Evaluated from a lookup table on a uniform p_eff grid, linear interpolation
  (exact_static_table).
* Bending dynamics: theta'' = omega_n^2 (theta_static - theta) - 2 zeta omega_n theta',
  discretised exactly (matrix exponential, zero-order hold on theta_static).

There is no rclpy here; the ROS node in plant_node.py holds one PlantSimulator.
"""

import functools
import math
import warnings
from dataclasses import dataclass, field, replace
from typing import Callable, NamedTuple, Optional

import numpy as np
import scipy.linalg

from actuator_model.rig import NOMINAL_LAG, SAFETY_CAP_PA
from actuator_ros_utils.param_spec import is_real

from actuator_model import (TABLE1, ActuatorParameters, coefficients, critical_angle_rad,
                            critical_pressure_pa, pressure_from_angle_exact)
from actuator_model.grip import DiscObject, contact_geometry

from .contact import ContactDynamics, StaticLaw, ZohStep, static_slope_bellows

#: Static pressure -> angle laws of the true plant (PlantParameters.static_model).
STATIC_MODELS = ('bellows', 'exact')

#: Largest angle of the 'exact' plant [rad]: the constant-curvature body of
#: inextensible flat-side length L has curvature theta / L; at theta = 2 pi it
#: is a full circle and the tip meets the base (self-contact).
CONTACT_ANGLE_RAD = 2.0 * math.pi

#: Intervals of the 'exact' lookup table over 0 ... p_contact (linear
#: interpolation error below 1e-6 rad for Table 1, see the tests).
EXACT_TABLE_INTERVALS = 2048
_EXACT_TABLE_KNOTS = 512  # explicit p(theta) evaluations behind the spline


class PlantSaturationWarning(RuntimeWarning):
    """The pressure went beyond the static law's range: the angle is held at its limit.

    ('bellows': above p_dead + p_crit, held at theta_crit; 'exact': above
    p_dead + p_contact, held at 2 pi.)
    """


class ExactStaticTable(NamedTuple):
    """theta_exact on p_eff = k * step_pa, k = 0 ... intervals (one repeated end value)."""

    step_pa: float
    contact_pressure_pa: float
    angles_rad: tuple


@functools.lru_cache(maxsize=16)
def exact_static_table(actuator: ActuatorParameters,
                       intervals: int = EXACT_TABLE_INTERVALS) -> ExactStaticTable:
    """Lookup table of the exact moment balance, theta(p_eff) [rad], 0 <= p_eff <= p_contact.

    The dead zone of `actuator` is ignored (the table is in p_eff).
    p_contact [Pa] is the effective pressure of theta = 2 pi. Built from the
    explicit inverse p(theta) (actuator_model.pressure_from_angle_exact,
    normalisation 'paper') on a uniform angle grid, a cubic spline theta(p)
    through it (p(theta) rises strictly, docs/model.md finding 1), sampled on a
    uniform pressure grid so that the simulator finds its interval in O(1).
    Cached per actuator (about 20 ms to build).
    """
    from scipy.interpolate import CubicSpline
    base = actuator.replace(dead_zone_pa=0.0)
    knot_angles = np.linspace(0.0, CONTACT_ANGLE_RAD, _EXACT_TABLE_KNOTS + 1)
    knot_pressures = np.asarray(pressure_from_angle_exact(knot_angles, base))
    spline = CubicSpline(knot_pressures, knot_angles)
    contact_pa = float(knot_pressures[-1])
    grid = np.linspace(0.0, contact_pa, intervals + 1)
    angles = spline(grid)
    angles[0], angles[-1] = 0.0, CONTACT_ANGLE_RAD
    # One repeated end value: p_eff * (intervals / p_contact) may round up to `intervals`.
    return ExactStaticTable(contact_pa / intervals, contact_pa,
                            tuple(float(a) for a in angles) + (CONTACT_ANGLE_RAD,))


@dataclass(frozen=True)
class PlantParameters:
    """Parameters of the simulated plant (SI units). See docs/plant_sim.md for the defaults.

    actuator: the TRUE actuator (may differ from the controller's nominal model).
    regulator_time_constant_s: first-order lag tau of the electro-pneumatic regulator.
    tube_delay_s: transport delay between command and regulator output change.
    regulator_min_pa / regulator_max_pa: output range of the regulator.
    safety_cap_pa: the safety regulator's cap (60 kPa in the paper).
    natural_frequency_rad_s, damping_ratio: second-order bending dynamics.
    internal_step_s: fixed integration step (<= 1 ms).
    noise_std_rad: standard deviation of measure_angle_rad() noise.
    seed: seed of the noise generator (same seed, same run).
    initial_pressure_pa: chamber pressure (and setpoint) after reset(); the
        angle starts at rest at theta_static of that pressure.
    static_model: the static pressure -> angle law, 'bellows' (eq. 10) or
        'exact' (the exact moment balance, held at 2 pi); see the module docstring.
    grip_object: an object in the body's way (actuator_model.grip.DiscObject,
        rigid or soft), or None; plant_sim.contact, docs/grip.md.
    """

    actuator: ActuatorParameters = field(default_factory=lambda: TABLE1)
    regulator_time_constant_s: float = NOMINAL_LAG.regulator_time_constant_s
    tube_delay_s: float = NOMINAL_LAG.tube_delay_s
    regulator_min_pa: float = 0.0
    regulator_max_pa: float = 100e3
    safety_cap_pa: float = SAFETY_CAP_PA
    natural_frequency_rad_s: float = NOMINAL_LAG.natural_frequency_rad_s
    damping_ratio: float = NOMINAL_LAG.damping_ratio
    internal_step_s: float = 1e-3
    noise_std_rad: float = 0.0
    seed: int = 0
    initial_pressure_pa: float = 0.0
    static_model: str = 'bellows'
    grip_object: Optional[DiscObject] = None

    def __post_init__(self):
        if not isinstance(self.actuator, ActuatorParameters):
            raise ValueError(f'actuator must be ActuatorParameters, got {self.actuator!r}')
        for name in ('regulator_time_constant_s', 'tube_delay_s', 'regulator_min_pa',
                     'regulator_max_pa', 'safety_cap_pa', 'natural_frequency_rad_s',
                     'damping_ratio', 'internal_step_s', 'noise_std_rad',
                     'initial_pressure_pa'):
            value = getattr(self, name)
            if not is_real(value):
                raise ValueError(f'{name} must be a number, got {value!r}')
            if not math.isfinite(value):
                raise ValueError(f'{name} must be finite, got {value!r}')
        _check(self.regulator_time_constant_s > 0, 'regulator_time_constant_s must be > 0',
               self.regulator_time_constant_s)
        _check(self.tube_delay_s >= 0, 'tube_delay_s must be >= 0', self.tube_delay_s)
        _check(self.regulator_min_pa >= 0, 'regulator_min_pa must be >= 0',
               self.regulator_min_pa)
        _check(self.regulator_max_pa > self.regulator_min_pa,
               f'regulator_max_pa must be > regulator_min_pa ({self.regulator_min_pa!r})',
               self.regulator_max_pa)
        _check(self.safety_cap_pa > self.regulator_min_pa,
               f'safety_cap_pa must be > regulator_min_pa ({self.regulator_min_pa!r})',
               self.safety_cap_pa)
        _check(self.natural_frequency_rad_s > 0, 'natural_frequency_rad_s must be > 0',
               self.natural_frequency_rad_s)
        _check(self.damping_ratio > 0, 'damping_ratio must be > 0', self.damping_ratio)
        _check(0 < self.internal_step_s <= 1e-3, 'internal_step_s must be in (0, 1e-3] s',
               self.internal_step_s)
        _check(self.noise_std_rad >= 0, 'noise_std_rad must be >= 0', self.noise_std_rad)
        _check(self.regulator_min_pa <= self.initial_pressure_pa <= self.max_setpoint_pa,
               f'initial_pressure_pa must be in [{self.regulator_min_pa:g}, '
               f'{self.max_setpoint_pa:g}] Pa', self.initial_pressure_pa)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise ValueError(f'seed must be an integer, got {self.seed!r}')
        if self.static_model not in STATIC_MODELS:
            raise ValueError(f'static_model must be one of {", ".join(STATIC_MODELS)}, '
                             f'got {self.static_model!r}')
        if self.grip_object is not None:
            if not isinstance(self.grip_object, DiscObject):
                raise ValueError(
                    f'grip_object must be a DiscObject or None, got {self.grip_object!r}')
            if contact_geometry(0.0, self.actuator.length_m, self.grip_object).gap_m <= 0.0:
                raise ValueError(f'grip_object {self.grip_object!r} overlaps the straight '
                                 'actuator: it must start outside the body')

    @property
    def max_setpoint_pa(self) -> float:
        """Largest pressure the chain can deliver: min(regulator max, safety cap)."""
        return min(self.regulator_max_pa, self.safety_cap_pa)

    @property
    def delay_steps(self) -> int:
        """Tube delay in internal steps (the delay is rounded to a multiple of the step)."""
        return int(round(self.tube_delay_s / self.internal_step_s))

    def replace(self, **changes) -> 'PlantParameters':
        """Return a copy with some fields changed (validated)."""
        return replace(self, **changes)


def _check(condition, message, value):
    if not condition:
        raise ValueError(f'{message}, got {value!r}')


class CommandStatus(NamedTuple):
    """What set_command did: the setpoint now in force and whether it was changed."""

    setpoint_pa: float
    clamped: bool
    ignored: bool


class PlantSimulator:
    """The plant of PlantParameters, advanced in fixed internal steps.

    `on_warning(message)` is called once when the pressure first exceeds the
    model's range (default: warnings.warn with PlantSaturationWarning).
    """

    def __init__(self, params: PlantParameters,
                 on_warning: Optional[Callable[[str], None]] = None):
        self._on_warning = on_warning or _default_warning
        self._configure(params)
        self.reset()

    def retune(self, params: PlantParameters) -> None:
        """Switch to new parameters keeping the state (time, pressure, angle, setpoint).

        The internal step cannot change (time is counted in steps); the tube's
        delay line is refilled with the current setpoint; the setpoint is
        clamped to the new range.
        """
        if params.internal_step_s != self._params.internal_step_s:
            raise ValueError('internal_step_s cannot change on a running simulator, got '
                             f'{params.internal_step_s!r} (was {self._params.internal_step_s!r})')
        self._configure(params)
        low, high = params.regulator_min_pa, params.max_setpoint_pa
        self._setpoint = min(max(self._setpoint, low), high)
        self._delay = [self._setpoint] * max(params.delay_steps, 1)
        self._delay_index = 0

    def _configure(self, params: PlantParameters) -> None:
        self._params = params
        act = params.actuator
        c1, c2, c3 = coefficients(act)
        self._n = float(act.n_bellows)
        self._c1, self._c2, self._c3 = c1, c2, c3
        self._p_dead = float(act.dead_zone_pa)
        self._p_crit = critical_pressure_pa(act)
        self._theta_crit = critical_angle_rad(act)
        if params.static_model == 'exact':
            table = exact_static_table(act.replace(dead_zone_pa=0.0))
            self._table = table.angles_rad
            self._table_scale = 1.0 / table.step_pa
            # Beyond the contact pressure the angle is held at 2 pi: the same role
            # as (p_crit, theta_crit) of eq. (10) in the loop below.
            self._limit_pa, self._limit_rad = table.contact_pressure_pa, CONTACT_ANGLE_RAD
        else:
            self._table, self._table_scale = None, 0.0
            self._limit_pa, self._limit_rad = self._p_crit, self._theta_crit
        dt = params.internal_step_s
        self._dt = dt
        self._lag = -math.expm1(-dt / params.regulator_time_constant_s)
        wn, zeta = params.natural_frequency_rad_s, params.damping_ratio
        a = np.array([[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]])
        b = np.array([[0.0], [wn * wn]])
        big = np.zeros((3, 3))
        big[:2, :2], big[:2, 2:] = a * dt, b * dt
        phi = scipy.linalg.expm(big)
        # Plain floats: the inner loop runs ~1e5 steps/s in pure Python.
        self._a11, self._a12 = float(phi[0, 0]), float(phi[0, 1])
        self._a21, self._a22 = float(phi[1, 0]), float(phi[1, 1])
        self._b1, self._b2 = float(phi[0, 2]), float(phi[1, 2])
        previous, self._contact = getattr(self, '_contact', None), None
        if params.grip_object is not None:
            self._contact = ContactDynamics(
                params.grip_object, act, self._static_law(),
                ZohStep(self._a11, self._a12, self._a21, self._a22, self._b1, self._b2, wn, zeta,
                        dt))
            self._contact.carry_over(previous)

    def _static_law(self) -> StaticLaw:
        """Return the static law in force as callables of the effective pressure (for contact)."""
        limit_pa, limit_rad = self._limit_pa, self._limit_rad

        def angle(p_eff):
            if p_eff <= 0.0:  # a net moment backwards: the linear range at 0
                return slope(0.0) * p_eff
            return self.static_angle_rad(p_eff + self._p_dead)

        if self._table is None:
            c1, c2, c3, n = self._c1, self._c2, self._c3, self._n
            slope = static_slope_bellows(n, c1, c2, c3, limit_pa)

            def free(theta):
                th = min(max(theta, 0.0), limit_rad)
                return th * (n * c2 - c1 * th) / (n * n * c3)
        else:
            table, scale = self._table, self._table_scale
            grid = np.arange(len(table) - 1) / scale
            angles = np.asarray(table[:-1])

            def slope(p_eff):
                if p_eff >= limit_pa:
                    return 0.0
                i = int(max(p_eff, 0.0) * scale)
                return (table[i + 1] - table[i]) * scale

            def free(theta):
                return float(np.interp(theta, angles, grid))
        return StaticLaw(angle, slope, free, limit_rad)

    @property
    def params(self) -> PlantParameters:
        return self._params

    def reset(self) -> None:
        """Back to t = 0, at rest at initial_pressure_pa, noise generator re-seeded."""
        p0 = float(self._params.initial_pressure_pa)
        self._step_count = 0
        self._setpoint = p0
        self._pressure = p0
        self._delay = [p0] * max(self._params.delay_steps, 1)
        self._delay_index = 0
        self._theta = self.static_angle_rad(p0)
        self._omega = 0.0
        self._saturated = False
        self._warned = False
        self._rng = np.random.default_rng(self._params.seed)
        if self._contact is not None:
            self._contact.reset()

    def static_angle_rad(self, pressure_pa: float) -> float:
        """theta_static(p) [rad] of the static law in force, with the dead zone.

        'bellows': eq. (10) written as 2 n C3 p_eff / (C2 + sqrt(C2^2 - 4 C1 C3 p_eff)),
        the same as n (C2 - sqrt(...)) / (2 C1) without cancellation at small
        pressure, held at theta_crit above p_crit. 'exact': the lookup table of
        the exact moment balance, held at 2 pi above p_contact.
        """
        p_eff = pressure_pa - self._p_dead
        if p_eff <= 0.0:
            return 0.0
        if p_eff >= self._limit_pa:
            return self._limit_rad
        if self._table is not None:
            x = p_eff * self._table_scale
            i = int(x)
            return self._table[i] + (self._table[i + 1] - self._table[i]) * (x - i)
        root = math.sqrt(self._c2 * self._c2 - 4.0 * self._c1 * self._c3 * p_eff)
        return 2.0 * self._n * self._c3 * p_eff / (self._c2 + root)

    @property
    def static_limit(self) -> tuple:
        """(p_dead + limit pressure [Pa], limit angle [rad]) beyond which the angle is held.

        'bellows': (p_dead + p_crit, theta_crit); 'exact': (p_dead + p_contact, 2 pi).
        """
        return self._p_dead + self._limit_pa, self._limit_rad

    def set_command(self, pressure_pa) -> CommandStatus:
        """Set the regulator's setpoint [Pa]; clamps to the safe range, ignores NaN/inf."""
        try:
            value = float(pressure_pa)
        except (TypeError, ValueError):
            return CommandStatus(self._setpoint, False, True)
        if not math.isfinite(value):
            return CommandStatus(self._setpoint, False, True)
        low, high = self._params.regulator_min_pa, self._params.max_setpoint_pa
        clamped = min(max(value, low), high)
        self._setpoint = clamped
        return CommandStatus(clamped, clamped != value, False)

    def advance(self, duration_s: float) -> int:
        """Advance by round(duration_s / internal_step_s) internal steps; returns the count.

        Time is kept as an integer step count, so advancing in pieces gives
        the same state as one call.
        """
        if not math.isfinite(duration_s) or duration_s < 0:
            raise ValueError(f'duration_s must be finite and >= 0, got {duration_s!r}')
        target = int(round((self.time_s + duration_s) / self._dt))
        steps = target - self._step_count
        if steps > 0:
            self._run_steps(steps)
        return max(steps, 0)

    def _run_steps(self, steps: int) -> None:
        if self._contact is not None:
            self._run_contact_steps(steps)
            return
        delay, index, size = self._delay, self._delay_index, len(self._delay)
        use_delay = self._params.delay_steps > 0
        lag, u_now = self._lag, self._setpoint
        p, theta, omega = self._pressure, self._theta, self._omega
        a11, a12, a21, a22, b1, b2 = (self._a11, self._a12, self._a21, self._a22,
                                      self._b1, self._b2)
        p_dead, p_limit, theta_limit = self._p_dead, self._limit_pa, self._limit_rad
        table, table_scale = self._table, self._table_scale
        k4 = 4.0 * self._c1 * self._c3
        k2 = 2.0 * self._n * self._c3
        c2, c22 = self._c2, self._c2 * self._c2
        saturated = False
        for _ in range(steps):
            if use_delay:
                u = delay[index]
                delay[index] = u_now
                index += 1
                if index == size:
                    index = 0
            else:
                u = u_now
            p_eff = p - p_dead
            if p_eff <= 0.0:
                target = 0.0
            elif p_eff >= p_limit:
                target = theta_limit
                saturated = True
            elif table is None:
                target = k2 * p_eff / (c2 + math.sqrt(c22 - k4 * p_eff))
            else:
                x = p_eff * table_scale
                i = int(x)
                target = table[i] + (table[i + 1] - table[i]) * (x - i)
            theta, omega = (a11 * theta + a12 * omega + b1 * target,
                            a21 * theta + a22 * omega + b2 * target)
            p += (u - p) * lag
        self._delay_index = index
        self._pressure, self._theta, self._omega = p, theta, omega
        self._step_count += steps
        self._saturated = saturated
        if saturated and not self._warned:
            self._warned = True
            if table is None:
                self._on_warning(
                    f'chamber pressure above p_dead + p_crit = {p_dead + p_limit:.6g} Pa: '
                    f'eq. (10) has no real solution there; the actuator is held at '
                    f'theta_crit = {theta_limit:.6g} rad (warned once)')
            else:
                self._on_warning(
                    f'chamber pressure above p_dead + p_contact = {p_dead + p_limit:.6g} Pa: '
                    f'the exact balance bends past {theta_limit:.6g} rad (2 pi) there, where '
                    f'the tip meets the base; the actuator is held at 2 pi (warned once)')

    def _run_contact_steps(self, steps: int) -> None:
        # The same chain as _run_steps, the bending through ContactDynamics.step.
        delay, index, size = self._delay, self._delay_index, len(self._delay)
        use_delay = self._params.delay_steps > 0
        lag, u_now, p_dead = self._lag, self._setpoint, self._p_dead
        p, theta, omega = self._pressure, self._theta, self._omega
        step, p_limit = self._contact.step, self._limit_pa
        saturated = False
        for _ in range(steps):
            if use_delay:
                u = delay[index]
                delay[index] = u_now
                index += 1
                if index == size:
                    index = 0
            else:
                u = u_now
            saturated = saturated or p - p_dead >= p_limit
            theta, omega = step(p - p_dead, theta, omega)
            p += (u - p) * lag
        self._delay_index = index
        self._pressure, self._theta, self._omega = p, theta, omega
        self._step_count += steps
        # In contact the pressure may pass the free law's limit without the free runaway:
        # saturated says the chamber is there; the once-warning stays the free law's.
        self._saturated = saturated

    @property
    def grip_force_n(self) -> float:
        """True contact force of the object on the body [N] (0 without an object)."""
        return 0.0 if self._contact is None else self._contact.force_n

    @property
    def in_contact(self) -> bool:
        return self._contact is not None and self._contact.in_contact

    @property
    def contact_angle_rad(self) -> Optional[float]:
        """Angle [rad] where the body first touches the object (None: none or out of reach)."""
        return None if self._contact is None else self._contact.contact_angle_rad

    @property
    def time_s(self) -> float:
        return self._step_count * self._dt

    @property
    def angle_rad(self) -> float:
        """True bending angle [rad]."""
        return self._theta

    @property
    def angular_velocity_rad_s(self) -> float:
        return self._omega

    @property
    def pressure_pa(self) -> float:
        """Chamber pressure [Pa]: the regulator's output (after the tube delay)."""
        return self._pressure

    @property
    def command_pa(self) -> float:
        """Setpoint in force [Pa] (after clamping)."""
        return self._setpoint

    @property
    def saturated(self) -> bool:
        """True if the pressure was beyond static_limit during the last advance()."""
        return self._saturated

    @property
    def saturation_warned(self) -> bool:
        return self._warned

    def measure_angle_rad(self) -> float:
        """angle_rad plus Gaussian noise (noise_std_rad) from the seeded generator."""
        std = self._params.noise_std_rad
        if std <= 0.0:
            return self._theta
        return self._theta + std * float(self._rng.standard_normal())


def _default_warning(message: str) -> None:
    warnings.warn(message, PlantSaturationWarning, stacklevel=4)
