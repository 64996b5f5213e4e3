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

"""The model-inverse feed-forward with lag predictor and online adaptation, and the factory.

InverseAdaptiveController (mode 'inverse_adaptive') is the former default;
it is NOT the paper's loop (A = 0 and no tracking controller C: the only
feedback is the online estimate) and it is not robust over the declared
uncertainty set (docs/controller.md, "Held-out plants"). The default is
operator_loop.OperatorLoopController (mode 'operator').

Protocol (shared with plant_sim.closed_loop and the node): `reset()`,
`update(angle_rad, reference_rad, dt_s=None) -> pressure_pa` once per
camera sample with the newest measurement, `track(command_pa, angle_rad,
reference_rad)` for a bumpless start, `set_sample_period(period_s) -> bool`.

InverseAdaptiveController inverts the model with an online estimate
(docs/controller.md, sections 5-7). Per sample k:

    z_k     = Z(y_k),  z^_k = Z(y^_k)               [Pa]  measured / predicted
    g_k, b_k = Kalman update of z = g z^ + b        [1, Pa]  stiffness.py
    u_k     = p_dead + (Z(r_k) - b_k) / g_k         [Pa]  = D_gb(N^-1(r_k)), clamped
    predictor: u_k reaches the regulator after L + T_d; y^ is the NOMINAL
    plant (lag, delay, bending, eq. 10) driven by the commands sent.

Z = D(N^-1(.)) - p_dead is the design model's effective pressure of an
angle (models.py): the operators N^-1 (eq. 17) and D (eq. 18 inverted);
the estimate (g = E_nominal / E_true, b = the dead zone's error) turns D
into the factor of the true plant, D_gb. With the Bezout pair A = 0,
B = D_gb^-1 (eq. 14 with M = I) the inner loop is exactly u = B^-1(r~) with
r~ = N^-1(r), and the only feedback is the estimate, which moves its
prediction towards the measurement by a fraction in (0, 1) per sample.
"""

from .models import StaticModel
from .operator_loop import LinearisedPI, OperatorLoopController
from .parameters import (MODES, SAFETY_CAP_PA, VALID_PERIOD_RANGE_S, ControllerParameters,
                         check_reference)
from .predictor import PlantPredictor
from .sampled_loops import BaselinePI, PaperLoopController
from .stiffness import StiffnessEstimator
from .tracking import require_finite

__all__ = ['MODES', 'SAFETY_CAP_PA', 'VALID_PERIOD_RANGE_S', 'BaselinePI', 'ControllerParameters',
           'InverseAdaptiveController', 'LinearisedPI', 'OperatorLoopController',
           'PaperLoopController', 'check_reference', 'make_controller', 'state_values']


class InverseAdaptiveController:
    """Model-inverse feed-forward with lag predictor and online adaptation (module doc)."""

    def __init__(self, params: ControllerParameters = ControllerParameters(
            mode='inverse_adaptive')):
        if params.mode != 'inverse_adaptive':
            raise ValueError("InverseAdaptiveController needs mode 'inverse_adaptive', "
                             f"got {params.mode!r}")
        self.params = params
        self.model: StaticModel = params.design()
        self.p_min_pa = float(params.p_min_pa)
        self.p_max_pa = params.max_pressure_pa
        self.predictor = PlantPredictor(self.model, params.lag, params.assumed_latency_s)
        self.estimator = make_estimator(params)
        self._period_s = float(params.period_s)
        self.reset()

    # --- state -------------------------------------------------------------------
    def reset(self) -> None:
        """Plant assumed at rest at 0 Pa, stiffness estimate back to its prior."""
        self.predictor.reset(0.0)
        self.estimator.reset()
        self._started = False
        self.saturated = False
        self.last_command_pa = 0.0

    @property
    def period_s(self) -> float:
        """Scheduled sample period [s] (used when update() gets no dt_s)."""
        return self._period_s

    @property
    def valid_period_range_s(self):
        return self.params.valid_period_range_s

    def set_sample_period(self, period_s: float) -> bool:
        """Use period_s [s] from the next sample on; False if outside valid_period_range_s.

        Nothing else is scheduled: the predictor integrates the model over the
        period and the estimator's drift scales with it, so the same
        parameters hold at any rate inside the verified range.
        """
        period = require_finite('period_s', period_s, 's')
        if period <= 0.0:
            raise ValueError(f'period_s must be > 0, got {period_s!r} s')
        self._period_s = period
        low, high = self.valid_period_range_s
        return low <= period <= high

    @property
    def stiffness_ratio(self) -> float:
        """Estimated E_true / E_nominal (1 / g)."""
        return self.estimator.stiffness_ratio

    @property
    def offset_pa(self) -> float:
        """Estimated offset b [Pa] of the effective pressure (minus the dead zone's error)."""
        return self.estimator.offset_pa

    @property
    def predicted_angle_rad(self) -> float:
        """The nominal plant's angle now, from the commands sent [rad]."""
        return self.predictor.angle_rad

    @property
    def estimated_reachable_max_rad(self) -> float:
        """The angle the TRUE plant reaches at the clamp, with the estimate [rad].

        Z(y_true) = g (p - p_dead) + b at rest, so y_max = Y(g (p_max - p_dead) + b).
        """
        return self.model.angle_rad(self.estimator.predicted_pa(
            self.p_max_pa - self.model.dead_zone_pa))

    def feedforward_pa(self, reference_rad: float) -> float:
        """Return u = p_dead + (Z(r) - b) / g [Pa], unclamped: the estimate's inverse at r."""
        return self.model.dead_zone_pa + self.estimator.command_effective_pa(
            self.model.effective_pressure_pa(reference_rad))

    # --- one sample ----------------------------------------------------------------
    def update(self, angle_rad: float, reference_rad: float, dt_s: float = None) -> float:
        """Measured angle [rad], reference [rad] -> clamped pressure command [Pa].

        dt_s: time since the previous sample [s] (arrival times); None uses the
        scheduled period. The first sample after reset() or track() only
        starts the predictor's clock.
        """
        y = require_finite('angle', angle_rad, 'rad')
        r = check_reference(self.params, reference_rad)
        dt = self._period_s if dt_s is None else require_finite('dt_s', dt_s, 's')
        if dt <= 0.0:
            raise ValueError(f'dt_s must be > 0, got {dt_s!r} s')
        model, predictor = self.model, self.predictor
        if self._started:
            predictor.advance(dt)
        self._started = True
        y_hat = predictor.angle_rad
        rate = model.slope_pa_per_rad(y_hat) * abs(predictor.angular_velocity_rad_s)
        self.estimator.update(model.effective_pressure_pa(y), model.effective_pressure_pa(y_hat),
                              model.slope_pa_per_rad(y), rate, dt)
        raw = self.feedforward_pa(r)
        command = min(max(raw, self.p_min_pa), self.p_max_pa)
        # No integrator to wind up: the predictor is told the CLAMPED command, so
        # model and plant receive the same input and the estimate stays valid.
        self.saturated = command != raw
        predictor.command(command)
        self.last_command_pa = command
        return command

    def track(self, command_pa: float, angle_rad: float, reference_rad: float) -> None:
        """Bumpless start: the plant is held at command_pa [Pa] and shows angle_rad [rad].

        The predictor starts at rest at that command; if the command is above
        the dead zone and the angle measurable, g is set to the value that
        explains the pair with b = 0, Z(y) / (u - p_dead), so the next command
        for reference = angle repeats command_pa. Otherwise the estimate keeps
        its value.
        """
        u = require_finite('command', command_pa, 'Pa')
        y = require_finite('angle', angle_rad, 'rad')
        check_reference(self.params, reference_rad)
        self.predictor.reset(u)
        effective = u - self.model.dead_zone_pa
        measured = self.model.effective_pressure_pa(y)
        if effective > StiffnessEstimator.MIN_PREDICTED_PA \
                and measured > StiffnessEstimator.MIN_PREDICTED_PA:
            self.estimator.set_estimate(measured / self.model.effective_pressure_pa(
                self.model.angle_rad(effective)))
        self._started = True
        self.last_command_pa = u


def make_estimator(params: ControllerParameters) -> StiffnessEstimator:
    """The estimator of the InverseAdaptiveController with these parameters."""
    return StiffnessEstimator(
        params.initial_stiffness_ratio, params.stiffness_prior_std, params.angle_noise_std_rad,
        params.timing_uncertainty_s, params.stiffness_drift_per_s, params.offset_prior_std_pa,
        params.offset_drift_pa2_per_s)


def state_values(controller, reference_rad: float = None) -> dict:
    """/diagnostics: what a controller of any mode says about itself now (SI units).

    Every mode: mode, saturated. The operator controller adds its estimate
    (stiffness_ratio = E_true / E_nominal, offset_pa), the nominal plant's
    predicted angle, the reach of the TRUE plant under the clamp with the
    estimate (estimated_reachable_max_rad) and, given the reference [rad],
    whether that reach covers it (reference_reachable; an accepted reference
    the true plant cannot hold shows here); the paper loop the K in force
    (k_m2_per_pa, scheduled on the reference unless fixed).
    """
    values = {'mode': controller.params.mode, 'saturated': bool(controller.saturated)}
    if isinstance(controller, InverseAdaptiveController):
        reach = controller.estimated_reachable_max_rad
        values.update(stiffness_ratio=controller.stiffness_ratio, offset_pa=controller.offset_pa,
                      predicted_angle_rad=controller.predicted_angle_rad,
                      estimated_reachable_max_rad=reach)
        if reference_rad is not None:
            values['reference_reachable'] = float(reference_rad) <= reach
    elif isinstance(controller, PaperLoopController):
        values['k_m2_per_pa'] = controller.k_m2_per_pa
    elif isinstance(controller, OperatorLoopController):
        values.update(integral_pa=controller.tracker.integral,
                      rest_pairs=len(controller.rest_pairs))
    return values


def make_controller(params: ControllerParameters):
    """The controller of params.mode (parameters.MODES)."""
    if params.mode == 'operator':
        return OperatorLoopController(params)
    if params.mode == 'linearised_pi':
        return LinearisedPI(params)
    if params.mode == 'inverse_adaptive':
        return InverseAdaptiveController(params)
    if params.mode == 'paper_loop':
        return PaperLoopController(params)
    return BaselinePI(params)
