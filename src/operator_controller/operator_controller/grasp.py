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

"""Grasp: approach by angle tracking, contact, force regulation, release (no rclpy).

GraspController sits on an angle controller of the package's protocol
(`update(angle_rad, reference_rad, dt_s) -> pressure_pa`, `reset()`,
`track(command_pa, angle_rad, reference_rad)`: whatever make_controller
returns) and a GripForceEstimator (grip_estimator.py). States:

* TRACK: plain angle tracking of the angle reference (no grasp asked); the
  estimator runs and reports, nothing switches on it, and it does not
  calibrate (the steps of plain tracking are pressure transients its lag
  alignment does not model: over DDS a start-up step taught it a 1.35 kPa
  offset, 0.14 mN).
* APPROACH (grasp asked): angle tracking of a reference ramped from the
  angle at the start towards the angle reference at approach_rate_rad_s (a
  step would drive the body into the object at full pressure). The
  estimator calibrates the free curve on the way (docs/grip.md), and only
  here.
* GRIP (the estimator sees contact): force regulation,
      u = p_free(y) + F_c h(y) / G + I,    I += (F_c - F^) h(y) / G * dt / T_i,
  p_free the estimator's calibrated free curve, F_c = min(F_ref, force limit)
  the force command, h the tip's lever arm, G the pressure moment: the
  model's inverse of the force (feed-forward; the estimate uses the same
  model, so it alone brings F^ to F_c once the chamber follows) plus a slow
  integral on the estimated force for what the model does not see (a
  regulator offset), integrating only while |F_c - F^| < integral_band of
  F_c: a set-point step is the regulator's lag, not an error to integrate.
  Leaves for RELEASE when the contact is lost (the estimate below the off
  threshold: an object removed or crushed), when the angle runs more than
  slip_angle_rad past the contact angle, or when the grasp is cancelled.
* RELEASE: the command is 0 Pa (vent: the angle controller's model may not
  know the dead zone well enough to bring the body back to 0 rad); TRACK
  once the angle is below released_below_rad or after release_timeout_s,
  the angle controller taking over bumplessly from 0 Pa.

Limits, in every state: the command never exceeds the pressure that, by the
calibrated model, presses with force_limit_n at the present angle (so no
approach or regulation asks for more than the limit), nor the angle
controller's clamp (max pressure, itself below the 60 kPa safety cap), and
is never below 0 Pa. Every switch is appended to `events` (time, from, to,
reason) and passed to `on_switch`.
"""

from dataclasses import dataclass, replace
from typing import Callable, NamedTuple, Optional

from actuator_model.grip import pressure_moment_per_pa_m3, tip_motion_m_per_rad
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA
from actuator_model.rig import SAFETY_CAP_PA
from actuator_ros_utils.param_spec import ParamSpec, is_finite_real

from .controller import make_controller
from .grip_estimator import SPECS as ESTIMATOR_SPECS
from .grip_estimator import GripForceEstimator, estimator_parameters

TRACK, APPROACH, GRIP, RELEASE = 'track', 'approach', 'grip', 'release'
STATES = (TRACK, APPROACH, GRIP, RELEASE)


@dataclass(frozen=True)
class GraspParameters:
    """Settings of the grasp state machine and force regulator (SI units)."""

    force_limit_n: float = 1.0e-3
    approach_rate_rad_s: float = 0.5
    force_integral_time_s: float = 1.0
    integral_band: float = 0.2
    slip_angle_rad: float = 0.5
    released_below_rad: float = 0.2
    release_timeout_s: float = 2.0
    max_pressure_pa: float = NOMINAL_RATED_PRESSURE_PA

    def __post_init__(self):
        for name in ('force_limit_n', 'approach_rate_rad_s', 'force_integral_time_s',
                     'integral_band',
                     'slip_angle_rad', 'released_below_rad', 'release_timeout_s',
                     'max_pressure_pa'):
            value = getattr(self, name)
            if not (is_finite_real(value) and value > 0.0):
                raise ValueError(f'{name} must be a finite number > 0, got {value!r}')
        if self.max_pressure_pa > SAFETY_CAP_PA:
            raise ValueError(f'max_pressure_pa must be <= the safety cap {SAFETY_CAP_PA:g} Pa, '
                             f'got {self.max_pressure_pa!r}')

    def replace(self, **changes) -> 'GraspParameters':
        return replace(self, **changes)


class GraspEvent(NamedTuple):
    time_s: float
    from_state: str
    to_state: str
    reason: str


class GraspController:
    """The grasp state machine on an angle controller and a force estimator (module doc)."""

    def __init__(self, angle_controller, estimator: GripForceEstimator,
                 params: GraspParameters = GraspParameters(),
                 on_switch: Optional[Callable[[GraspEvent], None]] = None):
        self.angle_controller = angle_controller
        self.estimator = estimator
        self.params = params
        self._on_switch = on_switch
        actuator = estimator.params.actuator
        self._g = pressure_moment_per_pa_m3(actuator)
        self._length_m = actuator.length_m
        self.force_ref_n = 0.0
        self.reset()

    def reset(self) -> None:
        """Back to TRACK with nothing asked, the estimator uncalibrated, no events."""
        self.angle_controller.reset()
        self.estimator.reset()
        self.state = TRACK
        self.events = []
        self._time_s = 0.0
        self._grasp = False
        self._ramp_rad = None
        self._integral_pa = 0.0
        self._contact_angle_rad = None
        self._release_start_s = 0.0
        self.last_command_pa = 0.0
        self.limited = False

    # --- commands -------------------------------------------------------------------
    @property
    def asked(self) -> bool:
        """Whether a grasp is asked (and not yet released or abandoned)."""
        return self._grasp

    def grasp(self, on: bool) -> None:
        """Ask for a grasp (approach, grip) or a release."""
        self._grasp = bool(on)

    def set_force_ref(self, force_n: float) -> None:
        """Set the force reference [N]; ValueError if it is not a finite number >= 0."""
        if not (is_finite_real(force_n) and force_n >= 0.0):
            raise ValueError(f'force reference must be a finite number >= 0 N, got {force_n!r}')
        self.force_ref_n = float(force_n)

    @property
    def force_command_n(self) -> float:
        """The force regulated to [N]: the reference, at most the force limit."""
        return min(self.force_ref_n, self.params.force_limit_n)

    # --- model pieces ---------------------------------------------------------------
    def pressure_for_force_pa(self, angle_rad: float, force_n: float) -> float:
        """Return p [Pa] that presses with force_n [N] at angle_rad by the calibrated model."""
        h = tip_motion_m_per_rad(max(angle_rad, 0.0), self._length_m)
        return self.estimator.free_pressure_pa(angle_rad) + force_n * h / self._g

    def _switch(self, to_state, reason):
        event = GraspEvent(self._time_s, self.state, to_state, reason)
        self.events.append(event)
        self.state = to_state
        if self._on_switch is not None:
            self._on_switch(event)

    # --- one sample -----------------------------------------------------------------
    def update(self, angle_rad: float, pressure_pa: float, angle_ref_rad: float,
               dt_s: float, certain: bool = True) -> float:
        """Return the command [Pa] for the angle [rad], pressure [Pa], reference [rad], dt [s].

        certain False: the pair of angle and pressure may not be one frame's
        (grip_estimator.FramePairing): it neither calibrates nor switches a contact on.
        """
        # validates the inputs; the free curve is learnt on the approach only (module doc)
        estimate = self.estimator.update(angle_rad, pressure_pa, dt_s,
                                         learn=self.state == APPROACH and certain,
                                         switch_on=certain)
        if not is_finite_real(angle_ref_rad):
            raise ValueError(f'angle reference must be a finite number, got {angle_ref_rad!r}')
        self._time_s += dt_s
        p = self.params
        self._transitions(angle_rad, angle_ref_rad, estimate)
        if self.state == GRIP:
            h = tip_motion_m_per_rad(max(angle_rad, 0.0), self._length_m)
            error_n = self.force_command_n - estimate.force_n
            if abs(error_n) < p.integral_band * self.force_command_n:
                self._integral_pa += error_n * h / self._g * dt_s / p.force_integral_time_s
            raw = self.pressure_for_force_pa(angle_rad, self.force_command_n) + self._integral_pa
        else:
            reference = angle_ref_rad
            if self.state == APPROACH:
                self._ramp_rad = min(self._ramp_rad + p.approach_rate_rad_s * dt_s,
                                     angle_ref_rad)
                reference = self._ramp_rad
            raw = (0.0 if self.state == RELEASE
                   else self.angle_controller.update(angle_rad, reference, dt_s))
        command = self._limit(raw, angle_rad)
        if self.state == GRIP and command != raw:
            self._integral_pa -= raw - command   # no wind-up against a limit
        self.last_command_pa = command
        return command

    def _limit(self, raw_pa, angle_rad):
        force_cap = self.pressure_for_force_pa(angle_rad, self.params.force_limit_n)
        high = min(force_cap, self.params.max_pressure_pa, SAFETY_CAP_PA)
        command = min(max(raw_pa, 0.0), max(high, 0.0))
        self.limited = command != raw_pa
        return command

    def _transitions(self, angle_rad, angle_ref_rad, estimate):
        p = self.params
        if self.state == TRACK and self._grasp:
            self._ramp_rad = max(angle_rad, 0.0)
            self._switch(APPROACH, f'grasp asked: approach towards {angle_ref_rad:.3g} rad')
        if self.state == APPROACH:
            if not self._grasp:
                self._to_release(angle_rad, 'grasp cancelled during the approach')
            elif estimate.contact:
                self._contact_angle_rad = angle_rad
                self._integral_pa = 0.0
                self._switch(GRIP, f'contact at {angle_rad:.3g} rad, {estimate.force_n * 1e3:.3g}'
                             f' mN: force regulation to {self.force_command_n * 1e3:.3g} mN')
        elif self.state == GRIP:
            if not self._grasp:
                self._to_release(angle_rad, 'release asked')
            elif not estimate.contact:
                self._to_release(angle_rad, f'contact lost at {angle_rad:.3g} rad (estimate '
                                 f'{estimate.force_n * 1e3:.3g} mN): object gone or crushed')
            elif angle_rad > self._contact_angle_rad + p.slip_angle_rad:
                self._to_release(angle_rad, f'angle {angle_rad:.3g} rad ran more than '
                                 f'{p.slip_angle_rad:g} rad past the contact: slipping')
        if self.state == RELEASE:
            waited = self._time_s - self._release_start_s
            if angle_rad <= p.released_below_rad or waited >= p.release_timeout_s:
                # Bumpless back to angle tracking: the controller starts from 0 Pa.
                self.angle_controller.track(0.0, angle_rad, angle_ref_rad)
                self._switch(TRACK, f'released at {angle_rad:.3g} rad after {waited:.2g} s')

    def abandon(self, reason: str) -> None:
        """Drop any grasp for a safe state the caller has entered (0 Pa sent by it).

        The switch to TRACK is an event like any other (kept in `events`);
        the angle controller and the estimator start afresh (the next grasp
        calibrates again on its approach); the force reference is kept.
        """
        if self.state != TRACK:
            self._switch(TRACK, reason)
        self.angle_controller.reset()
        self.estimator.reset()
        self._grasp = False
        self._ramp_rad = None
        self._integral_pa = 0.0
        self._contact_angle_rad = None
        self.last_command_pa = 0.0
        self.limited = False

    def _to_release(self, angle_rad, reason):
        self._grasp = False
        self._release_start_s = self._time_s
        self._switch(RELEASE, reason + ': venting to 0 Pa')

    def values(self) -> dict:
        """/diagnostics: state, force reference and command, the last estimate, limits."""
        e = self.estimator.last
        return {'grasp_state': self.state, 'force_ref_n': self.force_ref_n,
                'force_command_n': self.force_command_n, 'grip_force_n': e.force_n,
                'contact': e.contact, 'command_pa': self.last_command_pa,
                'limited': self.limited, 'force_limit_n': self.params.force_limit_n,
                'switches': len(self.events),
                'last_switch': self.events[-1].reason if self.events else ''}


_G = GraspParameters()
#: The grasp state machine's node parameters (the controller node declares them as grasp.*).
SPECS = (
    ParamSpec('force_limit_n', _G.force_limit_n, 'No command asks for more force than this '
              '(by the calibrated model, at the present angle)', 'N', 1e-6, 0.1),
    ParamSpec('approach_rate_rad_s', _G.approach_rate_rad_s, 'Rate of the approach reference',
              'rad/s', 0.01, 10.0),
    ParamSpec('force_integral_time_s', _G.force_integral_time_s, 'Integral time of the force '
              'correction', 's', 0.05, 100.0),
    ParamSpec('integral_band', _G.integral_band, 'Integrate only while the force error is '
              'below this fraction of the force command', '', 0.01, 1.0),
    ParamSpec('slip_angle_rad', _G.slip_angle_rad, 'Release when the angle runs this far past '
              'the contact angle', 'rad', 0.01, 6.0),
    ParamSpec('released_below_rad', _G.released_below_rad, 'Release done below this angle',
              'rad', 0.01, 6.0),
    ParamSpec('release_timeout_s', _G.release_timeout_s, 'Release done after this long at the '
              'latest', 's', 0.1, 60.0),
)


def grasp_parameters(values) -> GraspParameters:
    """GraspParameters from node parameter values (missing names: defaults)."""
    names = [f for f in GraspParameters.__dataclass_fields__]
    return GraspParameters(**{n: values.get(n, getattr(_G, n)) for n in names})


#: The controller node's mode that runs GraspLoop.
GRASP_MODE = 'grasp'
#: Prefix of the grasp parameters on the controller node (YAML: a `grasp:` mapping).
PREFIX = 'grasp.'
#: Parameters the controller node already has under its own name (one fact, one place):
#: the nominal model (youngs_modulus_pa, dead_zone_pa), the pressure limit (p_max_pa).
_SHARED = ('youngs_modulus_pa', 'dead_zone_pa')
#: What the controller node declares for its grasp mode: the estimator's and the state
#: machine's parameters, prefixed.
MODE_SPECS = tuple(replace(spec, name=PREFIX + spec.name)
                   for spec in ESTIMATOR_SPECS + SPECS if spec.name not in _SHARED)


def unprefixed(values) -> dict:
    """Return {name: value} of the grasp.* entries of the node's `values`, prefix removed."""
    return {name[len(PREFIX):]: value for name, value in values.items()
            if name.startswith(PREFIX)}


class GraspLoop:
    """A GraspController behind the angle controllers' protocol: the controller's mode 'grasp'.

    The node steps it as any controller (`update(angle_rad, reference_rad,
    dt_s)`, `reset()`, `track(...)`, `set_sample_period(...)`), its
    Supervisor, AppliedMonitor and clamp around it; the chamber pressure of
    the angle's frame is set first (`pressure_pa` and `pairing_certain`,
    operator_controller.grasp_mode pairs them). The grasp's own dt is the period in
    force (the median of the arrival intervals, which SampleTiming schedules), not
    one arrival interval: over DDS a single interval jitters with the transport.
    `reset()` (the node's safe state) abandons any grasp.
    """

    def __init__(self, params, grasp: GraspController):
        self.params = params
        self.grasp = grasp
        self.pressure_pa = None
        self.pairing_certain = True   # whether pressure_pa is known to be the angle's frame's
        self.samples = 0

    @property
    def angle_controller(self):
        """The angle controller of the approach and of plain tracking."""
        return self.grasp.angle_controller

    @property
    def saturated(self) -> bool:
        """Whether the last command was limited (force cap, clamp) or the angle loop saturated."""
        return bool(self.grasp.limited or getattr(self.angle_controller, 'saturated', False))

    @property
    def period_s(self) -> float:
        """The sample period in force [s]."""
        return self.angle_controller.period_s

    @property
    def valid_period_range_s(self):
        """The angle controller's verified periods [s] (the grasp was tuned at 10 Hz)."""
        return self.angle_controller.valid_period_range_s

    def set_sample_period(self, period_s: float) -> bool:
        """Schedule the angle controller on period_s [s]; False outside its valid range."""
        return self.angle_controller.set_sample_period(period_s)

    def reset(self) -> None:
        """Safe state: abandon any grasp (an event), start afresh."""
        self.grasp.abandon('safe state of the controller node: grasp abandoned')

    def track(self, command_pa: float, angle_rad: float, reference_rad: float) -> None:
        """Bumpless start from command_pa [Pa] at angle_rad [rad] (angle tracking states)."""
        if self.grasp.state in (TRACK, APPROACH):
            self.angle_controller.track(command_pa, angle_rad, reference_rad)

    def update(self, angle_rad: float, reference_rad: float, dt_s: float = None) -> float:
        """Return the grasp's command [Pa] for the angle [rad] and the angle reference [rad]."""
        if self.pressure_pa is None:
            raise ValueError('no chamber pressure for this angle sample')
        command = self.grasp.update(angle_rad, self.pressure_pa, reference_rad, self.period_s,
                                    certain=self.pairing_certain)
        self.samples += 1
        return command


def check_grasp_values(values) -> None:
    """Raise ValueError with the reason if the node's grasp.* `values` are not valid together."""
    grasp_values = unprefixed(values)
    estimator_parameters(grasp_values)
    grasp_parameters(grasp_values)


def make_grasp_loop(params, values, on_switch=None, previous: Optional[GraspLoop] = None):
    """Return the GraspLoop for ControllerParameters `params` and the node's grasp.* `values`.

    The approach's angle controller is the default law ('operator') with the
    node's parameters; the estimator uses the node's nominal model; the
    grasp's pressure limit is the node's clamp. ValueError if a value is
    invalid. `previous`: its force reference carries over.
    """
    grasp_values = unprefixed(values)
    estimator = GripForceEstimator(estimator_parameters(grasp_values, params.actuator))
    grasp_params = grasp_parameters(grasp_values).replace(max_pressure_pa=params.max_pressure_pa)
    controller = GraspController(make_controller(params.replace(mode='operator')), estimator,
                                 grasp_params, on_switch)
    if previous is not None:
        controller.set_force_ref(previous.grasp.force_ref_n)
    return GraspLoop(params, controller)
