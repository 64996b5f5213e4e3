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

"""Grip force and contact from the measured angle and pressure, without a force sensor (no rclpy).

docs/grip.md derives the balance (actuator_model.grip). Per sample k, with
the measured angle y [rad] and the chamber pressure p [Pa]:

1. p_f: p delayed by `lag_s` (the bending's equivalent delay 2 zeta / omega_n
   of the nominal rig, 47 ms; a ramp through the second-order bending comes
   out exactly that late), by linear interpolation between the last two
   samples (a delay of at most one sample period): in free motion p_f and y
   belong together; at rest p_f = p. (A first-order filter of the same time
   constant, run at 10 Hz, delays a ramp by only 13 ms.)
2. The free curve, calibrated: p_free(y) = p_dead + b + s * Z(y), Z the
   nominal p_free_eff (eq. 10 inverted), (s, b) a two-state Kalman filter
   fed only by samples taken without contact, above `min_calibration_angle_rad`:
   z = p_f - p_dead = s Z(y) + b + noise, with the noise
   R = sigma_p^2 + (Z'(y) sigma_y)^2 + (Z'(y) |dy/dt| delta)^2 (a sample taken
   while the angle moves counts less: the lag is only approximately known).
   A sample more than calibration_gate_sigma (4) from the predicted curve
   is left out (an outlier: over DDS, an angle paired with another frame's
   pressure). s = E_true / E_nominal and b = the dead zone's error (minus) for a plant
   of the model's family; on the approach the filter learns them, which is
   what brings the E x0.8-1.2 and dead zone +-1 kPa errors (docs/grip.md,
   section 4) down. Frozen while in contact.
3. M = G (p_f - p_free(y)) [N m], F = M / h_tip(y) [N] (head-on tip contact).
4. Contact with hysteresis: on after `on_samples` consecutive samples with
   F > contact_on_n, off at the first sample with F < contact_off_n; armed
   (with calibration) once arm_samples free samples were fitted and the
   calibrated free pressure at the present angle is known to arm_std_pa
   (1 sigma; 150 Pa is 0.017 mN at the tip, below the on threshold).

The noise floor (no contact): sigma_F = G sqrt(R) / h_tip (reported with
every estimate); the thresholds are parameters, their defaults argued in
docs/grip.md ("The estimator").
"""

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

from actuator_model import TABLE1, ActuatorParameters
from actuator_model.grip import (free_effective_pressure_pa,
                                 free_effective_pressure_slope_pa_per_rad,
                                 pressure_moment_per_pa_m3, tip_motion_m_per_rad)
from actuator_model.rig import NOMINAL_DEAD_ZONE_PA, NOMINAL_LAG
from actuator_ros_utils.param_spec import ParamSpec, is_finite_real

#: The bending's equivalent delay 2 zeta / omega_n of the nominal rig [s].
NOMINAL_BENDING_LAG_S = 2.0 * NOMINAL_LAG.damping_ratio / NOMINAL_LAG.natural_frequency_rad_s


@dataclass(frozen=True)
class GripEstimatorParameters:
    """Settings of the grip force estimator (SI units; module docstring)."""

    actuator: ActuatorParameters = field(
        default_factory=lambda: TABLE1.replace(dead_zone_pa=NOMINAL_DEAD_ZONE_PA))
    lag_s: float = NOMINAL_BENDING_LAG_S
    angle_noise_std_rad: float = 0.005
    pressure_noise_std_pa: float = 30.0
    timing_uncertainty_s: float = 0.02
    contact_on_n: float = 3e-5
    contact_off_n: float = 1.5e-5
    on_samples: int = 1
    calibrate: bool = True
    scale_prior_std: float = 0.25
    offset_prior_std_pa: float = 1500.0
    scale_drift_per_s: float = 1e-5
    offset_drift_pa2_per_s: float = 100.0
    min_calibration_angle_rad: float = 0.1
    min_calibration_rate_rad_s: float = 0.2
    arm_samples: int = 5
    arm_std_pa: float = 150.0
    calibration_gate_sigma: float = 4.0

    def __post_init__(self):
        if not isinstance(self.actuator, ActuatorParameters):
            raise ValueError(f'actuator must be ActuatorParameters, got {self.actuator!r}')
        for name in ('lag_s', 'angle_noise_std_rad', 'pressure_noise_std_pa',
                     'timing_uncertainty_s', 'contact_off_n', 'scale_prior_std',
                     'offset_prior_std_pa', 'scale_drift_per_s', 'offset_drift_pa2_per_s',
                     'min_calibration_angle_rad', 'min_calibration_rate_rad_s', 'arm_std_pa',
                     'calibration_gate_sigma'):
            value = getattr(self, name)
            if not (is_finite_real(value) and value >= 0.0):
                raise ValueError(f'{name} must be a finite number >= 0, got {value!r}')
        if not (is_finite_real(self.contact_on_n) and self.contact_on_n > self.contact_off_n):
            raise ValueError(f'contact_on_n must be a number > contact_off_n '
                             f'({self.contact_off_n!r} N), got {self.contact_on_n!r}')
        for name, low in (('on_samples', 1), ('arm_samples', 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f'{name} must be an integer >= {low}, got {value!r}')
        if not isinstance(self.calibrate, bool):
            raise ValueError(f'calibrate must be a bool, got {self.calibrate!r}')

    def replace(self, **changes) -> 'GripEstimatorParameters':
        return replace(self, **changes)


class GripEstimate(NamedTuple):
    """One sample's output (SI)."""

    force_n: float          # estimated contact force (head-on tip contact) [N]
    moment_n_m: float       # G (p_f - p_free(y)) [N m]
    contact: bool
    noise_std_n: float      # the force's noise floor at this sample [N]
    scale: float            # s = E_true / E_nominal, calibrated
    offset_pa: float        # b [Pa], calibrated


class GripForceEstimator:
    """Grip force and contact from (angle, pressure) samples (module docstring)."""

    def __init__(self, params: GripEstimatorParameters = GripEstimatorParameters()):
        self.params = params
        self._g = pressure_moment_per_pa_m3(params.actuator)
        self._length_m = params.actuator.length_m
        self.reset()

    def reset(self) -> None:
        p = self.params
        self._filtered_pa = None
        self._last_pressure = None
        self._last_angle = None
        self.scale, self.offset_pa = 1.0, 0.0
        self._cov = [[p.scale_prior_std ** 2, 0.0], [0.0, p.offset_prior_std_pa ** 2]]
        self.contact = False
        self._above = 0
        self.last = GripEstimate(0.0, 0.0, False, 0.0, 1.0, 0.0)
        self.switches = 0
        self.calibration_samples = 0
        self.calibration_rejected = 0
        self._armed = False
        self._last_z = 0.0

    @property
    def armed(self) -> bool:
        """Whether contact detection is on (once on, it stays on).

        On when not calibrating, or once calibrated on at least arm_samples
        free samples with the free curve known to arm_std_pa at the last angle.
        """
        p = self.params
        if not p.calibrate or self._armed:
            return True
        if self.calibration_samples < p.arm_samples:
            return False
        z = self._last_z
        c = self._cov
        variance = z * z * c[0][0] + 2.0 * z * c[0][1] + c[1][1]
        self._armed = variance <= p.arm_std_pa ** 2
        return self._armed

    # --- pieces -----------------------------------------------------------------
    def _nominal(self, angle_rad):
        a = self.params.actuator
        return (free_effective_pressure_pa(angle_rad, a),
                free_effective_pressure_slope_pa_per_rad(angle_rad, a))

    def free_pressure_pa(self, angle_rad: float) -> float:
        """Calibrated free curve p_dead + b + s Z(y) [Pa] (0 at y <= 0 only through Z)."""
        z, _ = self._nominal(max(angle_rad, 0.0))
        return self.params.actuator.dead_zone_pa + self.offset_pa + self.scale * z

    def _calibrate(self, measured_pa, z_nom, variance, dt_s):
        p = self.params
        c = self._cov
        c[0][0] += p.scale_drift_per_s * dt_s
        c[1][1] += p.offset_drift_pa2_per_s * dt_s
        h0, h1 = z_nom, 1.0
        ph0 = c[0][0] * h0 + c[0][1] * h1
        ph1 = c[1][0] * h0 + c[1][1] * h1
        innovation_var = h0 * ph0 + h1 * ph1 + variance
        residual = measured_pa - (self.scale * z_nom + self.offset_pa)
        if p.calibration_gate_sigma > 0.0 and \
                residual * residual > p.calibration_gate_sigma ** 2 * innovation_var:
            # An outlier (over DDS: an angle paired with the pressure of another frame)
            self.calibration_rejected += 1
            return False
        k0, k1 = ph0 / innovation_var, ph1 / innovation_var
        self.scale += k0 * residual
        self.offset_pa += k1 * residual
        self._cov = [[c[0][0] - k0 * ph0, c[0][1] - k0 * ph1],
                     [c[1][0] - k1 * ph0, c[1][1] - k1 * ph1]]
        return True

    # --- one sample -------------------------------------------------------------
    def update(self, angle_rad: float, pressure_pa: float, dt_s: float,
               learn: bool = True, switch_on: bool = True) -> GripEstimate:
        """Estimate from the measured angle [rad], chamber pressure [Pa], time since the last [s].

        learn=False: this sample does not calibrate the free curve (whatever
        it looks like): the grasp learns only on its approach, a ramp, not
        from the steps of plain angle tracking, whose pressure transients the
        lag alignment does not model. switch_on=False: this sample cannot
        switch a contact on (nor count towards on_samples); it can still
        switch one off. Both False for a pair FramePairing is not certain of.
        """
        for name, value in (('angle_rad', angle_rad), ('pressure_pa', pressure_pa),
                            ('dt_s', dt_s)):
            if not is_finite_real(value):
                raise ValueError(f'{name} must be a finite number, got {value!r}')
        if dt_s <= 0.0:
            raise ValueError(f'dt_s must be > 0, got {dt_s!r} s')
        p = self.params
        previous = pressure_pa if self._last_pressure is None else self._last_pressure
        self._last_pressure = float(pressure_pa)
        self._filtered_pa = pressure_pa - min(p.lag_s / dt_s, 1.0) * (pressure_pa - previous)
        rate = 0.0 if self._last_angle is None else (angle_rad - self._last_angle) / dt_s
        self._last_angle = float(angle_rad)
        y = max(float(angle_rad), 0.0)
        z_nom, slope = self._nominal(y)
        self._last_z = z_nom
        variance = (p.pressure_noise_std_pa ** 2 + (slope * p.angle_noise_std_rad) ** 2
                    + (slope * rate * p.timing_uncertainty_s) ** 2)
        measured = self._filtered_pa - p.actuator.dead_zone_pa
        h = tip_motion_m_per_rad(y, self._length_m)
        force = self._g * (measured - self.offset_pa - self.scale * z_nom) / h
        # A free sample: the body moves (a blocked one does not: its samples would teach the
        # filter the object), above the dead zone's edge, and once armed it looks free.
        free = (not self.contact and y >= p.min_calibration_angle_rad
                and abs(rate) >= p.min_calibration_rate_rad_s
                and (not self.armed or force < p.contact_off_n))
        if p.calibrate and learn and free and self._calibrate(measured, z_nom, variance, dt_s):
            self.calibration_samples += 1
        moment = self._g * (measured - self.offset_pa - self.scale * z_nom)
        force = moment / h
        if self.armed:
            self._switch(force, switch_on)
        self.last = GripEstimate(force, moment, self.contact, self._g * math.sqrt(variance) / h,
                                 self.scale, self.offset_pa)
        return self.last

    def _switch(self, force, switch_on=True):
        p = self.params
        if self.contact:
            if force < p.contact_off_n:
                self.contact = False
                self.switches += 1
            return
        if not switch_on:
            return
        self._above = self._above + 1 if force > p.contact_on_n else 0
        if self._above >= p.on_samples:
            self.contact = True
            self._above = 0
            self.switches += 1


# --- node parameters (pure: the node declares them, this maps them) ---------------------

#: Where the estimator takes the chamber pressure from: the simulator's ground truth or a
#: regulator driver's sensor on the bench (any relative topic name; remaps work too).
PRESSURE_TOPICS = ('plant/pressure', 'actuator/pressure_measured')
_DEFAULTS = GripEstimatorParameters()

SPECS = (
    ParamSpec('pressure_topic', PRESSURE_TOPICS[0], 'Chamber pressure topic (Float64, Pa): '
              'plant/pressure in simulation, actuator/pressure_measured on the bench',
              choices=PRESSURE_TOPICS, read_only=True),
    ParamSpec('youngs_modulus_pa', TABLE1.youngs_modulus_pa, "Nominal Young's modulus E of "
              'the free curve (calibrated on the approach)', 'Pa', 1e4, 1e9),
    ParamSpec('dead_zone_pa', NOMINAL_DEAD_ZONE_PA, 'Nominal dead zone (calibrated on the '
              'approach)', 'Pa', 0.0, 30e3),
    ParamSpec('lag_s', _DEFAULTS.lag_s, 'Pressure lag that aligns it with the angle (the '
              "bending's 2 zeta / omega_n)", 's', 0.0, 1.0),
    ParamSpec('angle_noise_std_rad', _DEFAULTS.angle_noise_std_rad, 'Angle measurement noise',
              'rad', 0.0, 0.5),
    ParamSpec('pressure_noise_std_pa', _DEFAULTS.pressure_noise_std_pa,
              'Pressure measurement noise', 'Pa', 0.0, 5e3),
    ParamSpec('timing_uncertainty_s', _DEFAULTS.timing_uncertainty_s, 'How far the lag '
              'alignment may be off (moving samples count less)', 's', 0.0, 1.0),
    ParamSpec('contact_on_n', _DEFAULTS.contact_on_n, 'Contact when the force estimate is '
              'above this (on_samples in a row)', 'N', 1e-7, 1.0),
    ParamSpec('contact_off_n', _DEFAULTS.contact_off_n, 'No contact when the estimate falls '
              'below this (< contact_on_n: the hysteresis)', 'N', 0.0, 1.0),
    ParamSpec('on_samples', _DEFAULTS.on_samples, 'Samples above contact_on_n that make a '
              'contact', '', 1, 100),
    ParamSpec('calibrate', _DEFAULTS.calibrate, 'Calibrate the free curve (E, dead zone) on '
              'free moving samples'),
    ParamSpec('arm_samples', _DEFAULTS.arm_samples, 'Free samples calibrated before contact '
              'detection starts (with calibrate)', '', 0, 1000),
    ParamSpec('arm_std_pa', _DEFAULTS.arm_std_pa, 'Contact detection starts once the '
              'calibrated free pressure is known to this (1 sigma)', 'Pa', 1.0, 1e4),
    ParamSpec('calibration_gate_sigma', _DEFAULTS.calibration_gate_sigma, 'A calibration '
              'sample further than this many sigma from the curve is an outlier (0: no gate)',
              '', 0.0, 100.0),
    ParamSpec('min_calibration_angle_rad', _DEFAULTS.min_calibration_angle_rad,
              'Calibrate only above this angle (the dead zone edge)', 'rad', 0.0, 3.0),
    ParamSpec('min_calibration_rate_rad_s', _DEFAULTS.min_calibration_rate_rad_s,
              'Calibrate only while the angle moves at least this fast (a blocked body does '
              'not)', 'rad/s', 0.0, 100.0),
    ParamSpec('pressure_timeout_s', 0.5, 'A pressure older than this is stale: no estimate',
              's', 0.01, 60.0),
)


def estimator_parameters(values, actuator: ActuatorParameters = None) -> GripEstimatorParameters:
    """Return GripEstimatorParameters from node parameter values (missing names: defaults).

    `actuator`, if given, is the nominal model (the controller node's, which
    follows actuator_model.overrides); else Table 1 with youngs_modulus_pa
    and dead_zone_pa of `values`.
    """
    v = {spec.name: values.get(spec.name, spec.default) for spec in SPECS}
    if actuator is None:
        actuator = TABLE1.replace(youngs_modulus_pa=v['youngs_modulus_pa'],
                                  dead_zone_pa=v['dead_zone_pa'])
    names = [f for f in GripEstimatorParameters.__dataclass_fields__ if f in v]
    return GripEstimatorParameters(actuator=actuator, **{name: v[name] for name in names})


class FramePairing:
    """Pairs each angle sample with the chamber pressure of its own frame (no rclpy).

    The plant publishes a frame's pressure with its image; the angle comes
    from that image a few ms later, so the newest pressure at an angle's
    arrival is normally its frame's. On a loaded machine the pressure can
    arrive after the angle: then the newest one is the previous frame's,
    off by a whole period of pressure change (measured over DDS: every
    other sample during an approach, a 20-30 uN bias that tripped a false
    contact). An angle arriving more than `fresh_fraction` of the sample
    period after the newest pressure therefore waits for the next pressure,
    at most `max_wait_fraction` of a period, and is then paired with
    whatever is newest. Times in s of one clock.

    `certain` tells, for the pair just returned, whether it is known to be
    the frame's own: the angle arrived `regular_fraction` of a period or
    less away from one period after the previous angle, and was not paired
    by expiry. An angle of a starved process comes late or in a burst with
    the next, and its pressure may be another frame's either way (seen again
    at load 5-7: a false contact at 1.61 rad, 0.39 rad before the object,
    and a free curve learnt 0.038 mN low). Such a pair is used for the
    command but neither calibrates the free curve nor switches a contact on
    (GripForceEstimator.update). Only the angles' arrivals are judged: a
    regulator's pressure may come at any rate.
    """

    def __init__(self, fresh_fraction: float = 0.5, max_wait_fraction: float = 0.5,
                 regular_fraction: float = 0.5):
        self.fresh_fraction, self.max_wait_fraction = fresh_fraction, max_wait_fraction
        self.regular_fraction = regular_fraction
        self.pressure_pa = self.pressure_s = None
        self._waiting = None   # (angle_rad, arrival_s, regular)
        self._angle_s = None
        self.deferred = 0
        self.certain = False
        self.uncertain = 0     # pairs returned with certain False

    def _pair(self, angle_rad: float, certain: bool):
        self.certain = bool(certain)
        self.uncertain += not self.certain
        return angle_rad, self.pressure_pa

    def pressure(self, t_s: float, pressure_pa: float):
        """Take a pressure sample; return (angle, pressure) of a waiting angle, else None."""
        self.pressure_pa, self.pressure_s = float(pressure_pa), float(t_s)
        if self._waiting is None:
            return None
        angle, _, regular = self._waiting
        self._waiting = None
        return self._pair(angle, regular)

    def angle(self, t_s: float, angle_rad: float, period_s: float):
        """Take an angle sample; return (angle, pressure) to use now, or None (it waits)."""
        t_s = float(t_s)
        regular = (self._angle_s is not None
                   and abs(t_s - self._angle_s - period_s) <= self.regular_fraction * period_s)
        self._angle_s = t_s
        if self.pressure_s is not None and t_s - self.pressure_s <= self.fresh_fraction * period_s:
            return self._pair(float(angle_rad), regular)
        self._waiting = (float(angle_rad), t_s, regular)
        self.deferred += 1
        return None

    def expire(self, t_s: float, period_s: float):
        """(angle, newest pressure) of an angle that waited too long, else None."""
        if self._waiting is None or t_s - self._waiting[1] <= self.max_wait_fraction * period_s:
            return None
        angle = self._waiting[0]
        self._waiting = None
        return None if self.pressure_s is None else self._pair(angle, False)
