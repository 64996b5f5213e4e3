"""The two controllers of the package (controller protocol, no rclpy).

Protocol (shared with plant_sim.closed_loop): `reset()`,
`update(angle_rad, reference_rad) -> pressure_pa`, called once per camera
sample with the newest measurement; the sample period is fixed at
construction (ControllerParameters.period_s).

* OperatorController: Figure 6 of the paper sampled at the camera period.
      e_k  = r_k - y_k                               [rad]
      v_k  = kp e_k + x_k,  x_k = x_{k-1} + ki T e_k  [rad]   (C, eq. 21)
      r~_k = N^-1(v_k)                               [m^2]
      u_k  = B^-1(r~_k - A(y_k))                      [Pa]    (eqs. 17-20)
           = p(y_k) + (N^-1(v_k) - N^-1(y_k)) / K,   p(y) = D(N^-1(y))
  clamped to [p_min, p_max]; anti-windup by conditional integration with
  back-calculation to the limit. K fixed, or scheduled on the reference.
* BaselinePI: u_k = kp e_k + x_k [Pa], kp [Pa/rad], ki [Pa/(rad s)], the
  same clamp and anti-windup: what control_toolbox's Pid would do.

docs/controller.md derives the signals, units, the sign of K and the
stability conditions; the shipped gains are the defaults here and in config/.
"""

import math
from dataclasses import dataclass, field, replace

from actuator_model import TABLE1, ActuatorParameters, critical_angle_rad, critical_pressure_pa

from .operators import Operators, deadbeat_k_m2_per_pa
from .tracking import PITracker, require_finite

#: The safety regulator of the paper (Fig. 10): never command more.
SAFETY_CAP_PA = 60e3

MODES = ('operator', 'pi')


@dataclass(frozen=True)
class ControllerParameters:
    """Everything both controllers need, SI units.

    actuator: the NOMINAL model (its dead_zone_pa is compensated).
    k_m2_per_pa: K of B(u) = K u (eq. 19) [m^2/Pa], fixed; must be < 0 for the
        sampled inner loop to contract (docs/controller.md, section 5). None
        (default) schedules K on the reference: K = k_ratio / D'(N^-1(r)).
    k_ratio: K D' at the reference when K is scheduled; the static per-sample
        inner-loop gain is 1 - 1/k_ratio, contracting for k_ratio > 1/2.
    kp [1], ki_per_s [1/s]: tracking controller C (eq. 21) on the angle error.
    pi_kp_pa_per_rad, pi_ki_pa_per_rad_s: the baseline PI's gains.
    period_s: sample period T (the camera period).
    p_min_pa, p_max_pa: command clamp; p_max_pa=None means
        min(60 kPa, p_dead + (1 - pressure_margin) p_crit).
    """

    mode: str = 'operator'
    actuator: ActuatorParameters = field(default_factory=lambda: TABLE1)
    k_m2_per_pa: float = None
    k_ratio: float = 0.6
    kp: float = 0.05
    ki_per_s: float = 2.8
    pi_kp_pa_per_rad: float = 1000.0
    pi_ki_pa_per_rad_s: float = 15000.0
    period_s: float = 0.1
    p_min_pa: float = 0.0
    p_max_pa: float = None
    pressure_margin: float = 0.05

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f'mode must be one of {", ".join(MODES)}, got {self.mode!r}')
        if not isinstance(self.actuator, ActuatorParameters):
            raise ValueError(f'actuator must be ActuatorParameters, got {self.actuator!r}')
        for name in ('k_ratio', 'kp', 'ki_per_s', 'pi_kp_pa_per_rad',
                     'pi_ki_pa_per_rad_s', 'period_s', 'p_min_pa', 'pressure_margin'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise ValueError(f'{name} must be a finite number, got {value!r}')
        if self.k_m2_per_pa is not None:
            k = self.k_m2_per_pa
            if isinstance(k, bool) or not isinstance(k, (int, float)) or not math.isfinite(k) \
                    or k == 0.0:
                raise ValueError('k_m2_per_pa must be a finite nonzero number (B(u) = K u must be '
                                 f'invertible) or None, got {k!r}')
        if self.k_ratio <= 0.0:
            raise ValueError(f'k_ratio must be > 0 (K D\' > 1/2 for contraction), '
                             f'got {self.k_ratio!r}')
        for name in ('kp', 'ki_per_s', 'pi_kp_pa_per_rad', 'pi_ki_pa_per_rad_s'):
            if getattr(self, name) < 0.0:
                raise ValueError(f'{name} must be >= 0, got {getattr(self, name)!r}')
        if self.period_s <= 0.0:
            raise ValueError(f'period_s must be > 0, got {self.period_s!r} s')
        if not 0.0 <= self.pressure_margin < 1.0:
            raise ValueError(f'pressure_margin must be in [0, 1), got {self.pressure_margin!r}')
        if self.p_min_pa < 0.0:
            raise ValueError(f'p_min_pa must be >= 0, got {self.p_min_pa!r} Pa')
        limit = self.model_limit_pa
        if self.p_max_pa is not None:
            value = self.p_max_pa
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise ValueError(f'p_max_pa must be a finite number or None, got {value!r}')
            if value > limit:
                raise ValueError(f'p_max_pa = {value:g} Pa is above min(60 kPa, p_dead + p_crit) '
                                 f'= {limit:g} Pa of the nominal model')
        if self.max_pressure_pa <= self.p_min_pa:
            raise ValueError(f'p_max ({self.max_pressure_pa:g} Pa) must be > p_min '
                             f'({self.p_min_pa:g} Pa)')

    @property
    def model_limit_pa(self) -> float:
        """min(60 kPa, p_dead + p_crit): beyond it eq. (18) has no real value or the cap bites."""
        return min(SAFETY_CAP_PA, self.actuator.dead_zone_pa + critical_pressure_pa(self.actuator))

    @property
    def max_pressure_pa(self) -> float:
        """The upper clamp in force [Pa]."""
        if self.p_max_pa is not None:
            return float(self.p_max_pa)
        return min(SAFETY_CAP_PA, self.actuator.dead_zone_pa
                   + (1.0 - self.pressure_margin) * critical_pressure_pa(self.actuator))

    @property
    def max_reference_rad(self) -> float:
        """References must lie in [0, theta_crit) of the nominal model."""
        return critical_angle_rad(self.actuator)

    def replace(self, **changes) -> 'ControllerParameters':
        return replace(self, **changes)


def check_reference(params: ControllerParameters, reference_rad: float) -> float:
    """The reference as float; ValueError naming it if not finite or outside [0, theta_crit)."""
    r = float(reference_rad)
    if not math.isfinite(r) or r < 0.0 or r >= params.max_reference_rad:
        raise ValueError(f'reference {reference_rad!r} rad is outside [0, '
                         f'{params.max_reference_rad:.6g}) rad (theta_crit of the nominal model)')
    return r


class _ClampedController:
    """Shared clamp + anti-windup around a PITracker (subclasses give the command law)."""

    def __init__(self, params: ControllerParameters, kp: float, ki: float):
        self.params = params
        self.p_min_pa = float(params.p_min_pa)
        self.p_max_pa = params.max_pressure_pa
        self.tracker = PITracker(kp, ki, params.period_s)
        self.saturated = False
        self.last_command_pa = 0.0

    def reset(self) -> None:
        self.tracker.reset()
        self.saturated = False
        self.last_command_pa = 0.0

    def _command(self, v: float, y: float, r: float) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def _du_dx(self) -> float:  # pragma: no cover - abstract
        """d command / d integral [Pa per unit of the tracker output]."""
        raise NotImplementedError

    def update(self, angle_rad: float, reference_rad: float) -> float:
        """One sample: measured angle [rad], reference [rad] -> clamped pressure command [Pa]."""
        y = require_finite('angle', angle_rad, 'rad')
        r = check_reference(self.params, reference_rad)
        e = r - y
        tracker, low, high = self.tracker, self.p_min_pa, self.p_max_pa
        frozen = self._command(tracker.output(e, freeze=True), y, r)
        raw = self._command(tracker.output(e), y, r)
        beyond = raw > high or raw < low
        if beyond:
            # Anti-windup: conditional integration with back-calculation to the
            # limit. The unclamped output is affine in the integral x (slope
            # du/dx), so x is set to the value that puts it exactly on the limit
            # it would pass: never further out (no wind-up), and pulled back at
            # once when the measured angle alone would keep it beyond.
            limit = high if raw > high else low
            tracker.reset(tracker.integral + (limit - frozen) / self._du_dx())
            raw = limit
        else:
            tracker.step(e)
        command = raw
        self.saturated = beyond  # the unclamped command is outside the limits
        self.last_command_pa = command
        return command


class OperatorController(_ClampedController):
    """Figure 6 of the paper sampled every period_s (see module doc).

    With params.k_m2_per_pa None, K follows the reference,
    K = k_ratio / D'(N^-1(r)); it is recomputed only when r changes.
    """

    def __init__(self, params: ControllerParameters = ControllerParameters()):
        super().__init__(params, params.kp, params.ki_per_s)
        self._scheduled = params.k_m2_per_pa is None
        self._k_reference = None
        k = params.k_m2_per_pa if not self._scheduled else \
            self._scheduled_k(0.0, params)
        self._set_k(k)

    @staticmethod
    def _scheduled_k(reference_rad: float, params: ControllerParameters) -> float:
        return params.k_ratio * deadbeat_k_m2_per_pa(params.actuator, reference_rad)

    def _set_k(self, k: float) -> None:
        self.operators = ops = Operators(self.params.actuator, k)
        self._theta_crit = ops.theta_crit_rad
        # Constants of u = (N^-1(v) - A(y)) / K with A expanded (eq. 20 corrected).
        self._inv_k = 1.0 / k
        self._two_c1 = 2.0 * ops.c1_m2
        self._a0 = -k * ops.p_dead_pa
        self._a1 = 2.0 * ops.c1_m2 + k * ops.c2_m2 / (ops.n * ops.c3_m2_per_pa)
        self._a2 = k * ops.c1_m2 / (ops.n**2 * ops.c3_m2_per_pa)

    @property
    def k_m2_per_pa(self) -> float:
        """K in force [m^2/Pa]."""
        return self.operators.k_m2_per_pa

    def _schedule(self, r: float) -> None:
        if self._scheduled and r != self._k_reference:
            self._k_reference = r
            self._set_k(self._scheduled_k(r, self.params))

    def _command(self, v: float, y: float, r: float) -> float:
        if r != self._k_reference and self._scheduled:
            self._schedule(r)
        # The model is only defined on [0, theta_crit]: evaluate A at the clipped
        # angle (noise can make y slightly negative); the error keeps the raw y.
        y = 0.0 if y < 0.0 else self._theta_crit if y > self._theta_crit else y
        # N^-1(v) - A(y) = -2 C1 v - (-K p_dead - a1 y + a2 y^2): the n C2 terms cancel.
        return (-self._two_c1 * v - self._a0 + self._a1 * y - self._a2 * y * y) * self._inv_k

    def _du_dx(self) -> float:
        return -self._two_c1 * self._inv_k

    def command_from_operators(self, v_rad: float, angle_rad: float) -> float:
        """u = B^-1(N^-1(v) - A(y)) [Pa] composed from the operator objects (reference path)."""
        ops = self.operators
        y = min(max(angle_rad, 0.0), self._theta_crit)
        return float(ops.b_inv(ops.n_inv(v_rad) - ops.a_op(y)))

    def track(self, command_pa: float, angle_rad: float, reference_rad: float) -> None:
        """Bumpless transfer: set the integral so that the output is command_pa now."""
        y_raw = require_finite('angle', angle_rad, 'rad')
        r = check_reference(self.params, reference_rad)
        self._schedule(r)
        ops = self.operators
        y = min(max(y_raw, 0.0), self._theta_crit)
        v = float(ops.n_op(ops.k_m2_per_pa * float(command_pa) + ops.a_op(y)))
        self.tracker.track(v, r - y_raw)
        self.last_command_pa = float(command_pa)


class BaselinePI(_ClampedController):
    """Plain PI from angle error [rad] to pressure [Pa], clamped, with anti-windup."""

    def __init__(self, params: ControllerParameters = ControllerParameters(mode='pi')):
        super().__init__(params, params.pi_kp_pa_per_rad, params.pi_ki_pa_per_rad_s)

    def _command(self, v: float, y: float, r: float) -> float:
        return v

    def _du_dx(self) -> float:
        return 1.0

    def track(self, command_pa: float, angle_rad: float, reference_rad: float) -> None:
        """Bumpless transfer: set the integral so that the output is command_pa now."""
        y = require_finite('angle', angle_rad, 'rad')
        e = check_reference(self.params, reference_rad) - y
        self.tracker.track(float(command_pa), e)
        self.last_command_pa = float(command_pa)


def make_controller(params: ControllerParameters):
    """OperatorController or BaselinePI according to params.mode."""
    return OperatorController(params) if params.mode == 'operator' else BaselinePI(params)
