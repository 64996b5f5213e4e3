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

"""The controller node's parameters: ParamSpecs and their one translation to ControllerParameters.

ControllerParameters (parameters.py) is the single source of defaults and
validity rules, and its fields carry the node parameters' names: every
default below is read from `ControllerParameters()` (the actuator's from
actuator_model.overrides, shared with the plant), and `build_parameters`
is the only function that turns parameter values into a
ControllerParameters, for the node, the analysis of a recorded run and the
launch path alike. A ParamSpec range is what a parameter UI shows: at an
edge where the dataclass has a bound it is that bound (k_ratio > 0.5 is the
dataclass's, shown as [0.5, ...]); the other edges are sanity limits of
the node (test_ctrl_parameters.py checks every edge against the dataclass).
The node's own policies: K <= 0 (a positive K diverges; the dataclass
accepts one for the paper's gain study), and the reference's reachable
maximum, which `check_reference` gives for the parameters in force.

Not fields: the fail-safe parameters (watchdog_timeout_s, startup_grace_s,
angle_margin_rad) feed the node's Supervisor; reference is the node's
state; actuator_yaml, youngs_modulus_pa and dead_zone_pa make the nominal
actuator (ControllerParameters.actuator).
"""

import math
from dataclasses import fields
from typing import Mapping, Optional

from actuator_model import ActuatorParameters, critical_angle_rad
from actuator_model.limits import NOMINAL_RATED_PRESSURE_PA
from actuator_model.overrides import ACTUATOR_YAML, resolve_actuator
from actuator_model.rig import NOMINAL_DEAD_ZONE_PA
from actuator_ros_utils.command_timeout import MAX_TIMEOUT_REASON, MAX_TIMEOUT_S
from actuator_ros_utils.param_spec import ParamSpec

from .models import DESIGN_MODELS
from .parameters import (MIN_K_RATIO, MODES, SAFETY_CAP_PA, ControllerParameters,
                         check_reference)

DEFAULTS = ControllerParameters()

def _spec(name, description, unit='', low=None, high=None, **kwargs):
    """Return the ParamSpec of the ControllerParameters field `name`, its default the field's."""
    return ParamSpec(name, getattr(DEFAULTS, name), description, unit, low, high, **kwargs)


SPECS = (
    _spec('mode', 'Control law: operator (the paper\'s loop, Figs. 6-7: A = 0, B = D^-1, 2-DOF '
          'C), paper_loop (Fig. 6 sampled literally), pi, linearised_pi; grasp (operator for '
          'the approach, then grip force control: grasp.*, docs/grip.md; start-up only)',
          choices=MODES),
    # --- operator: C of eq. (21) on e~_1 = M(Z(r)) - Z(y) [Pa] ---------------------------
    _spec('tracking_kp', 'operator: proportional gain of C (eq. 21) on the effective-pressure '
          'error', '1', 0.0, 10.0),
    _spec('tracking_ki', 'operator: integral gain of C (eq. 21)', '1/s', 0.0, 100.0),
    _spec('feedforward_gain', 'operator: slope of C\'s feed-forward before calibration and its '
          'lowest calibrated slope (E_nominal / E_true of the softest plant)', '1', 0.0, 1.0),
    _spec('feedforward_max_gain', 'operator: highest calibrated slope of the feed-forward', '1',
          1.0, 10.0),
    _spec('feedforward_offset_pa', 'operator: offset of the feed-forward before calibration',
          'Pa', -30e3, 30e3),
    _spec('rest_samples', 'operator: samples at rest that calibrate the feed-forward at a level '
          '(0 = no calibration)', '', 0, 1000),
    _spec('rest_band_pa', 'operator: |error| at rest', 'Pa', 0.0, 10e3),
    _spec('reference_model_delay_samples', 'operator: delay of the nominal response model M',
          'samples', 0, 20),
    _spec('reference_model_time_constant_s', 'operator: lag of the nominal response model M',
          's', 0.0, 5.0),
    _spec('feedforward_time_constant_s', 'operator: first-order prefilter of Z(r) in the '
          'feed-forward (0 = none)', 's', 0.0, 5.0),
    _spec('linearised_kp', 'linearised_pi: proportional gain on Z(r) - Z(y)', '1', 0.0, 10.0),
    _spec('linearised_ki', 'linearised_pi: integral gain', '1/s', 0.0, 100.0),
    _spec('linearised_feedforward_gain', 'linearised_pi: feed-forward f Z(r)', '1', 0.0, 10.0),
    # --- operator: the dead-time meter and the scheduling of C and M on it --------------
    _spec('dead_time_scheduling', 'operator: time the response to each reference step and '
          'schedule C\'s gains and M\'s delay on the earliest onset seen'),
    _spec('dead_time_exponent', 'operator: ki = tracking_ki (n_ref / n)^exponent for a measured '
          'onset of n samples', '1', 0.0, 3.0),
    _spec('dead_time_kp_exponent', 'operator: kp = tracking_kp (n_ref / n)^exponent', '1',
          0.0, 3.0),
    _spec('reference_model_delay_offset_samples', 'operator: M\'s delay = measured onset + this',
          'samples', -5, 5),
    _spec('onset_threshold_rad', 'operator: the response has begun once the angle moved by '
          'max(this, onset_fraction x step)', 'rad', 1e-4, 1.0),
    _spec('onset_fraction', 'operator: see onset_threshold_rad', '1', 0.0, 0.99),
    _spec('loop_gain_exponent', 'operator: C\'s gains x (calibrated slope)^exponent after two '
          'rest levels', '1', 0.0, 3.0),
    _spec('hold_integral_at_zero', 'operator: at reference 0 the integral holds while the '
          'angle is within zero_band_rad of 0'),
    _spec('zero_band_rad', 'operator: at reference 0 the integral runs only while the angle '
          'is above this band (3 sigma of the angle noise), bringing the angle into it',
          'rad', 0.0, 0.5),
    _spec('model_bank', 'operator: F and M of C from a bank of plant models fitted to the '
          'loop\'s own record from the first reference step on (instead of the prior F, its '
          'calibration at rest and the nominal M)'),
    _spec('model_bank_onset_samples', 'operator: samples after the response\'s onset at which '
          'the bank\'s fit takes over when the rest at reference 0 did not bend the plant',
          'samples', 0, 20),
    _spec('linearised_feedforward_time_constant_s', 'linearised_pi: first-order prefilter of '
          'Z(r) in its feed-forward (0 = none)', 's', 0.0, 5.0),
    _spec('design_model', 'operator, linearised_pi: static model whose effective pressure Z the '
          'loop works in: bellows (eq. 10), hooke / hooke_fit (previous-model stand-in)',
          choices=DESIGN_MODELS),
    # --- the plant's nominal dynamics: the applied-pressure monitor's settling time -------
    _spec('regulator_time_constant_s', 'Nominal regulator lag', 's', 1e-4, 5.0),
    _spec('tube_delay_s', 'Nominal tube delay', 's', 0.0, 1.0),
    _spec('natural_frequency_rad_s', 'Nominal bending natural frequency', 'rad/s', 0.1, 1e4),
    _spec('damping_ratio', 'Nominal bending damping ratio', '1', 0.01, 10.0),
    # --- paper_loop (eqs. 19-21) and pi ---------------------------------------------------
    _spec('K', 'paper_loop: K of B(u) = K u (eq. 19); 0 = scheduled on the reference, '
          'K = k_ratio / D\'(N^-1(r)); K > 0 diverges (per-sample gain 1 - 1/(K D\') > 1 '
          'since D\' < 0)', 'm^2/Pa', -1.0, 0.0),
    _spec('k_ratio', f'paper_loop: K D\'(N^-1(r)) when K is scheduled; must be > {MIN_K_RATIO:g} '
          'for the sampled inner loop to contract', '1', MIN_K_RATIO, 100.0),
    _spec('kp', 'paper_loop: proportional gain of C (eq. 21), angle error -> virtual angle', '1',
          0.0, 100.0),
    _spec('ki', 'paper_loop: integral gain of C (eq. 21)', '1/s', 0.0, 1000.0),
    _spec('pi_kp', 'pi: proportional gain', 'Pa/rad', 0.0, 1e6),
    _spec('pi_ki', 'pi: integral gain', 'Pa/(rad s)', 0.0, 1e7),
    # --- every mode -------------------------------------------------------------------------
    ParamSpec('reference', 0.0, 'Angle reference in force: the start-up value until '
              'actuator/angle_ref says otherwise, then the last accepted one (the parameter '
              'follows the topic); at most the reachable maximum of the design model under the '
              'clamp', 'rad',
              0.0, 2 * math.pi),
    _spec('sample_period_s', 'Sample period assumed until the angle samples give a measured '
          'one (median of the last 16 arrival intervals), which then schedules the controller',
          's', 1e-3, 10.0),
    _spec('p_min_pa', 'Lowest pressure command while controlling (stops still send 0 Pa); at '
          'most the nominal dead zone, so that the lowest command leaves the actuator straight',
          'Pa', 0.0, NOMINAL_DEAD_ZONE_PA),
    ParamSpec('p_max_pa', NOMINAL_RATED_PRESSURE_PA, 'The pressure limit: no command is ever '
              'above it, whatever the model, gains or dead zone in force (they can only lower '
              'the clamp, to p_dead + (1 - pressure_margin) p_crit of the model). Set at '
              'start-up only; default the nominal actuator\'s rated limit p_dead + 0.95 p_crit;'
              ' at most the 60 kPa of the safety regulator', 'Pa', 1e3, SAFETY_CAP_PA,
              read_only=True),
    _spec('pressure_margin', 'Margin below p_crit of the model in force: the clamp is '
          'min(p_max_pa, p_dead + (1 - margin) p_crit); it can only lower the clamp', '1',
          0.0, 0.5),
    ParamSpec('watchdog_timeout_s', 0.5, 'No plausible angle for this long after the first '
              'one -> 0 Pa; ' + MAX_TIMEOUT_REASON, 's', 0.01, MAX_TIMEOUT_S),
    ParamSpec('startup_grace_s', 10.0, 'No plausible angle this long after start -> 0 Pa and a '
              'warning (the watchdog counts from the first angle)', 's', 0.01, 600.0),
    ParamSpec('angle_margin_rad', 0.5, 'Angles outside [-theta_crit - margin, theta_crit + '
              'margin] are rejected as implausible', 'rad', 0.0, 2 * math.pi),
    ParamSpec(ACTUATOR_YAML, '', 'ActuatorParameters YAML of the NOMINAL model ("" = Table 1);'
              ' youngs_modulus_pa / dead_zone_pa override it when not at their defaults',
              read_only=True),
    ParamSpec('youngs_modulus_pa', DEFAULTS.actuator.youngs_modulus_pa,
              "Nominal Young's modulus E", 'Pa', 1e4, 1e9),
    ParamSpec('dead_zone_pa', DEFAULTS.actuator.dead_zone_pa,
              'Nominal dead zone p_dead (compensated)', 'Pa', 0.0, 30e3),
)
DEFAULT_VALUES = {spec.name: spec.default for spec in SPECS}
#: The node parameters that are ControllerParameters fields (the same name, the value unchanged).
FIELD_NAMES = tuple(name for name in DEFAULT_VALUES
                    if name in {f.name for f in fields(ControllerParameters)})


def load_actuator_file(values: Mapping) -> Optional[ActuatorParameters]:
    """Return the actuator of values['actuator_yaml'] (read once: it is read-only), or None."""
    path = values.get(ACTUATOR_YAML, '')
    return ActuatorParameters.from_yaml(path) if path else None


def build_parameters(values: Mapping,
                     file_actuator: Optional[ActuatorParameters] = None) -> ControllerParameters:
    """Return the ControllerParameters of node parameter values; ValueError with the reason.

    Missing names take their defaults, so a partial set (a recorded run's
    parameter file) works. The actuator follows actuator_model.overrides'
    rule (actuator_yaml, then youngs_modulus_pa / dead_zone_pa when not at
    their defaults); `file_actuator` is the loaded actuator_yaml, if any.
    Every other value whose name is a field passes unchanged (K = 0 means
    scheduled; p_max_pa is the node's limit, read-only). The reference must
    pass check_reference for the result.
    """
    values = {**DEFAULT_VALUES, **values}
    params = ControllerParameters(
        actuator=resolve_actuator(values, file_actuator),
        **{name: values[name] for name in FIELD_NAMES})
    check_reference(params, values['reference'])
    return params


def plausible_angle_limit_rad(params: ControllerParameters, values: Mapping) -> float:
    """Return theta_crit of the nominal model + angle_margin_rad [rad], the plausible |angle|.

    theta_crit = n C2 / (2 C1) is the angle of eq. (10) at the critical
    pressure, the most the actuator bends; it depends on the geometry only.
    """
    return critical_angle_rad(params.actuator) + values['angle_margin_rad']
