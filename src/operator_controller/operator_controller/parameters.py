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

"""Parameters of every controller of the package and the reference check (no rclpy).

ControllerParameters holds what the four control laws need (SI units);
each law reads its own fields, named as the node parameters they come
from (node_parameters.py):

* 'operator' (OperatorLoopController, the default: the paper's loop of
  Figs. 6-7 with A = 0, B = D^-1 and a 2-DOF C, operator_loop.py):
  tracking_kp, tracking_ki, the feed-forward's prior and calibration, the
  reference model, design_model.
* 'paper_loop' (PaperLoopController, Fig. 6 sampled literally): K or
  k_ratio, kp, ki.
* 'pi' (BaselinePI): pi_kp, pi_ki.
* 'linearised_pi' (LinearisedPI: PI on the linearised angle Z(y) with a
  fixed model feed-forward and anti-windup): linearised_kp, linearised_ki,
  linearised_feedforward_gain.
* 'grasp' (grasp.GraspLoop: approach with the 'operator' law and its
  fields, contact, force regulation, release; its own parameters are the
  controller node's grasp.*, docs/grip.md).

All share sample_period_s (the camera period, replaced at run time through
set_sample_period), the command clamp [p_min_pa, max_pressure_pa] and the
nominal plant dynamics (regulator_time_constant_s, tube_delay_s,
natural_frequency_rad_s, damping_ratio: `lag`), which the node's
applied-pressure monitor uses. docs/controller.md derives the defaults.
"""

import math
from dataclasses import dataclass, field, replace
from functools import cached_property

from actuator_model import ActuatorParameters, critical_angle_rad, critical_pressure_pa
from actuator_model.limits import rated_pressure_pa
from actuator_model.overrides import resolve_actuator
from actuator_model.rig import NOMINAL_LAG, SAFETY_CAP_PA
from actuator_ros_utils.param_spec import is_finite_real

from .models import DESIGN_MODELS, make_design_model


MODES = ('operator', 'paper_loop', 'pi', 'linearised_pi', 'grasp')

#: Sample periods [s] over which each law was verified headless on the
#: staircase (docs/controller.md): tuned at 10 Hz, each behaves as at 10 Hz
#: from 8 to 100 Hz and degrades or diverges below 8 Hz.
VALID_PERIOD_RANGE_S = {'operator': (0.01, 0.125), 'paper_loop': (0.01, 0.125),
                        'pi': (0.01, 0.125), 'linearised_pi': (0.01, 0.125),
                        'grasp': (0.01, 0.125)}

#: The paper loop's inner loop contracts per sample iff K D'(N^-1(r)) > 1/2
#: (docs/controller.md, section 4): k_ratio must be above this (exclusive).
MIN_K_RATIO = 0.5

#: The nominal model when nothing says otherwise: Table 1 with the nominal dead
#: zone (actuator_model.overrides, the rule the nodes share).
NOMINAL_ACTUATOR = resolve_actuator({})


@dataclass(frozen=True)
class LagModel:
    """Linear pressure-to-angle dynamics of the plant (defaults: actuator_model.rig, SI units).

    internal_step_s is the resolution of the linearised analysis
    (stability.lifted_plant).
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


_NUMBERS = ('K', 'k_ratio', 'kp', 'ki', 'pi_kp', 'pi_ki', 'sample_period_s', 'p_min_pa',
            'pressure_margin', 'tracking_kp', 'tracking_ki', 'feedforward_gain',
            'feedforward_offset_pa', 'feedforward_max_gain', 'rest_samples', 'rest_band_pa',
            'reference_model_delay_samples', 'feedforward_time_constant_s',
            'reference_model_time_constant_s', 'linearised_kp', 'linearised_ki',
            'linearised_feedforward_gain', 'dead_time_exponent', 'dead_time_kp_exponent',
            'reference_model_delay_offset_samples', 'onset_threshold_rad', 'onset_fraction',
            'loop_gain_exponent', 'linearised_feedforward_time_constant_s', 'zero_band_rad',
            'model_bank_onset_samples')


@dataclass(frozen=True)
class ControllerParameters:
    """Everything the controllers need, SI units; fields are named as the node parameters.

    tracking_kp [1], tracking_ki [1/s]: the operator loop's C (eq. 21)
        on e~_1 = Z(r) - Z(y) [Pa] (operator_loop.py).
    feedforward_gain, feedforward_max_gain [1], feedforward_offset_pa: C's
        feed-forward F(r) = g0 Z(r) + b0 [Pa] before any rest pair (both tuned
        by the rule on the tuning set, docs/controller.md section 0), the
        slope bounds of the calibrated F; rest_samples (0 = no calibration),
        rest_band_pa: a level is at rest after that many samples with
        |e~_1| <= band.
    feedforward_time_constant_s [s]: first-order prefilter of Z(r) in F
        (0 = none): F(r) = g Z_f + b, Z_f the filtered Z(r).
    reference_model_delay_samples, reference_model_time_constant_s: the
        nominal response model M through which C compares the reference
        with the angle (e~_1 = M(Z(r)) - Z(y)).
    linearised_kp, linearised_ki [1/s], linearised_feedforward_gain: the
        linearised-PI baseline (the same error, F = gain Z(r), no calibration).
    dead_time_scheduling, dead_time_exponent, dead_time_kp_exponent,
        reference_model_delay_offset_samples, onset_threshold_rad [rad],
        onset_fraction, loop_gain_exponent: the operator loop's dead-time meter
        (samples from a reference step until the angle has moved by
        max(threshold, fraction x step)) and the scheduling of C's gains and
        M's delay on it and on the calibrated slope
        (operator_loop.scheduled_design).
    hold_integral_at_zero, zero_band_rad [rad]: at reference 0 the operator
        loop's integral holds while the angle is within zero_band_rad of 0 (the
        clipped angle's error is one-sided there: noise alone would wind it down);
        above the band it runs, so the loop brings the angle into the band
        (default 0.015 rad: 3 sigma of the declared angle noise).
    linearised_feedforward_time_constant_s [s]: the linearised-PI baseline's
        own prefilter of Z(r) (the value it was tuned with).
    model_bank, model_bank_onset_samples: the operator loop's F and M from a
        bank of Z-domain plant models fitted to the loop's own record
        (operator_controller.model_bank; docs/controller.md section 0.9): from
        the first reference step on, once the rest at reference 0 bent the
        plant or model_bank_onset_samples after the response's onset; the
        calibration at rest (rest_samples) is then not used.
    actuator: the NOMINAL model (its dead_zone_pa is compensated); default
        Table 1 with the nominal 2 kPa dead zone (NOMINAL_ACTUATOR).
    design_model: static model whose Z the operator loop works in: 'bellows'
        (eq. 10, default: the operators of eqs. 17-18), 'hooke' / 'hooke_fit'
        (the previous-model stand-in, Table 1 slope / slope fitted to eq. 10
        up to the pressure limit).
    regulator_time_constant_s, tube_delay_s [s], natural_frequency_rad_s
        [rad/s], damping_ratio [1]: the plant's nominal dynamics (`lag`).
    K [m^2/Pa], k_ratio, kp [1], ki [1/s]: the paper loop (Fig. 6, eqs.
        19-21): K of B(u) = K u, fixed (nonzero) or 0 = scheduled
        K = k_ratio / D'(N^-1(r)).
    pi_kp [Pa/rad], pi_ki [Pa/(rad s)]: the baseline PI's gains.
    sample_period_s: sample period T (the camera period).
    p_min_pa, p_max_pa: command clamp [p_min_pa, max_pressure_pa]:
        min(p_max_pa, p_dead + (1 - pressure_margin) p_crit of the nominal
        bellows model), for every mode and design model; p_max_pa=None
        leaves the model term alone (the node always gives its limit).
    """

    mode: str = 'operator'
    tracking_kp: float = 0.185
    tracking_ki: float = 1.945
    feedforward_gain: float = 0.67085
    feedforward_max_gain: float = 1.4
    feedforward_offset_pa: float = 1100.0
    rest_samples: int = 12
    reference_model_delay_samples: int = 4
    reference_model_time_constant_s: float = 0.1669
    rest_band_pa: float = 220.0
    feedforward_time_constant_s: float = 0.15
    linearised_kp: float = 0.0422
    linearised_ki: float = 1.37
    linearised_feedforward_gain: float = 0.0813
    actuator: ActuatorParameters = field(default_factory=lambda: NOMINAL_ACTUATOR)
    design_model: str = 'bellows'
    regulator_time_constant_s: float = NOMINAL_LAG.regulator_time_constant_s
    tube_delay_s: float = NOMINAL_LAG.tube_delay_s
    natural_frequency_rad_s: float = NOMINAL_LAG.natural_frequency_rad_s
    damping_ratio: float = NOMINAL_LAG.damping_ratio
    K: float = 0.0
    k_ratio: float = 0.6
    kp: float = 0.05
    ki: float = 2.8
    pi_kp: float = 250.0
    pi_ki: float = 6000.0
    sample_period_s: float = 0.1
    p_min_pa: float = 0.0
    p_max_pa: float = None
    pressure_margin: float = 0.05
    dead_time_scheduling: bool = True
    dead_time_exponent: float = 1.0
    dead_time_kp_exponent: float = 0.125
    reference_model_delay_offset_samples: int = 1
    onset_threshold_rad: float = 0.03
    onset_fraction: float = 0.0625
    loop_gain_exponent: float = 0.28125
    hold_integral_at_zero: bool = True
    zero_band_rad: float = 0.015
    linearised_feedforward_time_constant_s: float = 0.1
    model_bank: bool = True
    model_bank_onset_samples: int = 3

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f'mode must be one of {", ".join(MODES)}, got {self.mode!r}')
        if not isinstance(self.actuator, ActuatorParameters):
            raise ValueError(f'actuator must be ActuatorParameters, got {self.actuator!r}')
        if self.design_model not in DESIGN_MODELS:
            raise ValueError(f'design_model must be one of {", ".join(DESIGN_MODELS)}, '
                             f'got {self.design_model!r}')
        for name in _NUMBERS:
            value = getattr(self, name)
            if not is_finite_real(value):
                raise ValueError(f'{name} must be a finite number, got {value!r}')
        self.lag   # LagModel checks the plant dynamics
        if not self.k_ratio > MIN_K_RATIO:
            raise ValueError(f'k_ratio must be > {MIN_K_RATIO:g} for the sampled inner loop to '
                             f'contract (K D\' > 1/2), got {self.k_ratio!r}')
        for name in ('kp', 'ki', 'pi_kp', 'pi_ki', 'tracking_kp', 'tracking_ki',
                     'feedforward_gain', 'rest_band_pa', 'reference_model_time_constant_s',
                     'linearised_kp', 'linearised_ki', 'linearised_feedforward_gain'):
            if getattr(self, name) < 0.0:
                raise ValueError(f'{name} must be >= 0, got {getattr(self, name)!r}')
        if not 0.0 < self.feedforward_gain <= 1.0 <= self.feedforward_max_gain:
            raise ValueError(f'need 0 < feedforward_gain <= 1 <= feedforward_max_gain (the '
                             f'lowest and highest E_nominal / E_true), got '
                             f'{self.feedforward_gain!r} and {self.feedforward_max_gain!r}')
        if (int(self.reference_model_delay_samples) != self.reference_model_delay_samples
                or not 0 <= self.reference_model_delay_samples <= 20):
            raise ValueError('reference_model_delay_samples must be an integer in [0, 20], got '
                             f'{self.reference_model_delay_samples!r}')
        for name in ('feedforward_time_constant_s', 'linearised_feedforward_time_constant_s'):
            if not 0.0 <= getattr(self, name) <= 5.0:
                raise ValueError(f'{name} must be in [0, 5] s, got {getattr(self, name)!r}')
        for name in ('dead_time_scheduling', 'hold_integral_at_zero', 'model_bank'):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f'{name} must be a bool, got {getattr(self, name)!r}')
        for name in ('dead_time_exponent', 'dead_time_kp_exponent', 'loop_gain_exponent'):
            if not 0.0 <= getattr(self, name) <= 3.0:
                raise ValueError(f'{name} must be in [0, 3], got {getattr(self, name)!r}')
        offset = self.reference_model_delay_offset_samples
        if int(offset) != offset or not -5 <= offset <= 5:
            raise ValueError(f'reference_model_delay_offset_samples must be an integer in '
                             f'[-5, 5], got {offset!r}')
        if not self.onset_threshold_rad > 0.0 or not 0.0 <= self.onset_fraction < 1.0:
            raise ValueError(f'need onset_threshold_rad > 0 and 0 <= onset_fraction < 1, got '
                             f'{self.onset_threshold_rad!r} and {self.onset_fraction!r}')
        if not 0.0 <= self.zero_band_rad <= 0.5:
            raise ValueError(f'zero_band_rad must be in [0, 0.5] rad, got '
                             f'{self.zero_band_rad!r}')
        onset = self.model_bank_onset_samples
        if int(onset) != onset or not 0 <= onset <= 20:
            raise ValueError(f'model_bank_onset_samples must be an integer in [0, 20], got '
                             f'{onset!r}')
        if int(self.rest_samples) != self.rest_samples or self.rest_samples < 0:
            raise ValueError(f'rest_samples must be an integer >= 0 (0: no feed-forward '
                             f'calibration), got {self.rest_samples!r}')
        if self.sample_period_s <= 0.0:
            raise ValueError(f'sample_period_s must be > 0, got {self.sample_period_s!r} s')
        if not 0.0 <= self.pressure_margin < 1.0:
            raise ValueError(f'pressure_margin must be in [0, 1), got {self.pressure_margin!r}')
        if self.p_min_pa < 0.0:
            raise ValueError(f'p_min_pa must be >= 0, got {self.p_min_pa!r} Pa')
        if self.p_max_pa is not None:
            value = self.p_max_pa
            if not is_finite_real(value) or not 0.0 < value <= SAFETY_CAP_PA:
                raise ValueError(f'p_max_pa must be a number in (0, {SAFETY_CAP_PA:g}] Pa (the '
                                 f'safety regulator) or None, got {value!r}')
        if self.max_pressure_pa <= self.p_min_pa:
            raise ValueError(f'p_max ({self.max_pressure_pa:g} Pa) must be > p_min '
                             f'({self.p_min_pa:g} Pa)')

    @property
    def lag(self) -> LagModel:
        """The nominal plant dynamics of these parameters as a LagModel."""
        return LagModel(self.regulator_time_constant_s, self.tube_delay_s,
                        self.natural_frequency_rad_s, self.damping_ratio)

    @property
    def model_limit_pa(self) -> float:
        """min(60 kPa, p_dead + p_crit): beyond it eq. (18) has no real value or the cap bites."""
        return min(SAFETY_CAP_PA, self.actuator.dead_zone_pa + critical_pressure_pa(self.actuator))

    @property
    def max_pressure_pa(self) -> float:
        """The upper clamp in force [Pa]: min(p_max_pa, p_dead + (1 - pressure_margin) p_crit).

        p_max_pa is the node's limit, fixed at start-up; the model term can
        only lower the clamp (a more compliant model has a lower p_crit), so
        no model or margin makes a command exceed p_max_pa. None: the model
        term alone (at most 60 kPa), for the analysis of a model.
        """
        model = rated_pressure_pa(self.actuator, self.pressure_margin)
        return model if self.p_max_pa is None else min(float(self.p_max_pa), model)

    def design(self):
        """Return the static design model (models.py) of these parameters (built once)."""
        return self._design

    @cached_property
    def _design(self):
        return make_design_model(self.design_model, self.actuator, self.max_pressure_pa)

    @cached_property
    def max_reference_rad(self) -> float:
        """Largest accepted reference [rad]: the design model's angle at the clamp in force.

        A reference above it cannot be reached under the pressure limit, so
        it is refused (check_reference). Always below theta_crit of the
        nominal bellows model, where the scheduled K of the paper loop and
        the inverse of eq. (10) are singular.
        """
        reach = self.design().reachable_angle_rad(self.max_pressure_pa)
        return min(reach, math.nextafter(critical_angle_rad(self.actuator), 0.0))

    @property
    def valid_period_range_s(self):
        """(shortest, longest) sample period [s] this mode's law was verified for."""
        return VALID_PERIOD_RANGE_S[self.mode]

    def replace(self, **changes) -> 'ControllerParameters':
        """Return a copy with `changes` (dataclasses.replace, checked again)."""
        return replace(self, **changes)


def check_reference(params: ControllerParameters, reference_rad: float) -> float:
    """Return the reference as float; ValueError with the reason if not finite, < 0 or unreachable.

    Unreachable: above params.max_reference_rad, the angle the design model
    reaches at the pressure limit in force; the message gives that maximum.
    """
    r = float(reference_rad)
    if not math.isfinite(r) or r < 0.0:
        raise ValueError(f'reference {reference_rad!r} rad must be finite and >= 0')
    top = params.max_reference_rad
    if r > top:
        raise ValueError(
            f'reference {r:.6g} rad is above the reachable maximum {top:.4f} rad: the '
            f'{params.design_model} model reaches {top:.4f} rad at the pressure limit in force '
            f'({params.max_pressure_pa / 1e3:.2f} kPa; theta_crit of the nominal model '
            f'{critical_angle_rad(params.actuator):.4f} rad)')
    return r
