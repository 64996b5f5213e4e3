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

"""The paper's loop (Fig. 6 sampled literally) and the baseline PI (controller protocol, no rclpy).

Protocol (shared with plant_sim.closed_loop): `reset()`,
`update(angle_rad, reference_rad, dt_s=None) -> pressure_pa`, called once per
camera sample with the newest measurement; `set_sample_period(period_s)`.

* PaperLoopController: Figure 6 of the paper sampled at the camera period,
  the inner loop closed through the MEASURED angle.
      e_k  = r_k - y_k                               [rad]
      v_k  = kp e_k + x_k,  x_k = x_{k-1} + ki T e_k  [rad]   (C, eq. 21)
      r~_k = N^-1(v_k)                               [m^2]
      u_k  = B^-1(r~_k - A(y_k))                      [Pa]    (eqs. 17-20)
           = p(y_k) + (N^-1(v_k) - N^-1(y_k)) / K,   p(y) = D(N^-1(y))
  clamped to [p_min, p_max]; anti-windup by conditional integration with
  back-calculation to the limit. K fixed, or scheduled on the reference.
  It cannot meet the staircase specification (docs/controller.md, section 4);
  kept to show why and for the paper's gain sets.
* BaselinePI: u_k = kp e_k + x_k [Pa], kp [Pa/rad], ki [Pa/(rad s)], the
  same clamp and anti-windup: what control_toolbox's Pid would do.

The shipped controller is controller.OperatorController.
"""

from .operators import Operators, deadbeat_k_m2_per_pa
from .parameters import ControllerParameters, check_reference
from .tracking import PITracker, require_finite


class _ClampedController:
    """Shared clamp + anti-windup around a PITracker (subclasses give the command law)."""

    def __init__(self, params: ControllerParameters, kp: float, ki: float):
        self.params = params
        self.p_min_pa = float(params.p_min_pa)
        self.p_max_pa = params.max_pressure_pa
        self.tracker = PITracker(kp, ki, params.sample_period_s)
        self.saturated = False
        self.last_command_pa = 0.0

    @property
    def period_s(self) -> float:
        """Sample period T in force [s] (the integrator step ki T)."""
        return self.tracker.period_s

    @property
    def valid_period_range_s(self):
        return self.params.valid_period_range_s

    def set_sample_period(self, period_s: float) -> bool:
        """Use period_s [s] from the next sample on; False if outside valid_period_range_s.

        The gains are continuous-time (ki in 1/s or Pa/(rad s)), so only the
        integrator step ki T follows the period; outside the range the loop
        was never verified (the node warns once, see scheduling.PeriodWatch).
        """
        period = require_finite('period_s', period_s, 's')
        if period <= 0.0:
            raise ValueError(f'period_s must be > 0, got {period_s!r} s')
        self.tracker.period_s = period
        low, high = self.valid_period_range_s
        return low <= period <= high

    def reset(self) -> None:
        self.tracker.reset()
        self.saturated = False
        self.last_command_pa = 0.0

    def _command(self, v: float, y: float, r: float) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def _du_dx(self) -> float:  # pragma: no cover - abstract
        """Return d command / d integral [Pa per unit of the tracker output]."""
        raise NotImplementedError

    def update(self, angle_rad: float, reference_rad: float, dt_s: float = None) -> float:
        """One sample: measured angle [rad], reference [rad] -> clamped pressure command [Pa].

        dt_s is accepted for the common protocol and ignored: these loops use
        the scheduled period (set_sample_period).
        """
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


class PaperLoopController(_ClampedController):
    """Figure 6 of the paper sampled every period_s (see module doc).

    With params.K = 0, K follows the reference,
    K = k_ratio / D'(N^-1(r)); it is recomputed only when r changes.
    """

    def __init__(self, params: ControllerParameters = ControllerParameters(mode='paper_loop')):
        super().__init__(params, params.kp, params.ki)
        self._scheduled = params.K == 0.0
        self._k_reference = None
        k = params.K if not self._scheduled else \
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
        """Return u = B^-1(N^-1(v) - A(y)) [Pa] composed from the operators (reference path)."""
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
        super().__init__(params, params.pi_kp, params.pi_ki)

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
