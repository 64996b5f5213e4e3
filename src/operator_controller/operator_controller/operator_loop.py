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

"""The paper's loop (Figs. 6-7) with the Bezout pair A = 0, B = D^-1: the default controller.

Operators (operators.Operators on the NOMINAL Table 1 actuator, SI units;
docs/controller.md, "The shipped loop"):

    N(w)      = (n C2 - w) / (2 C1)                 eq. (17)   m^2 -> rad
    D^-1(u)   = n sqrt(C2^2 - 4 C1 C3 (u - p_dead))  eq. (18)   Pa -> m^2 (continued below p_dead)
    A         = 0,   B = D^-1                       A N + B D = D^-1 D = I (eq. 14, M = I)
    Z(y)      = D(N^-1(y)) - p_dead                 the model's effective pressure of an angle [Pa]
    e~_1      = Z(r) - Z(y)                         eq. (21)'s error, in Pa
    C(e~)     = D^-1(p_dead + F(r) + kp e~_1 + ki int e~_1)   eq. (21) in Pa, then to w [m^2]
    F(r)      = g^ Z(r) + b^                        feed-forward part of C (2-DOF) [Pa]
    u         = B^-1(C(e~) - A(y)) = D(C(e~))       = p_dead + F(r) + kp e~_1 + x   [Pa]

clamped to [p_min, p_max]. Why this pair: with the angle sampled late, the
inner loop of the paper (A != 0) feeds y back statically through A and
fails (docs/controller.md, section 4); A = 0 removes that path and the
Bezout identity still holds, so the inner loop is the exact static inverse
of the model and the plant seen by C is, in the Z domain, a gain
E_nominal / E_true times the plant's lag, delay and bending (plus an offset
for a dead-zone error): nearly linear over the whole declared set, a PI
whose gains are chosen for the plant's dead time holds everywhere.

Small named elements, all covered by the stability argument (the PI loop's
at every corner of the set with the gains it is scheduled to;
docs/controller.md, section 0.3):

* anti-windup: conditional integration with back-calculation: when the
  unclamped command passes a limit, the integral is set so that the command
  lies exactly on it;
* feed-forward calibration: F's slope and offset start at the prior
  (g0, b0) and are refined at every level where the loop has come to rest
  (reference held, |e~_1| inside a band for rest_samples samples, not
  saturated): the rest command's effective pressure s = u - p_dead
  satisfies s = g Z(r) + b for the true plant; one pair moves F through it
  with the slope g0, two or more give the least-squares line (base_pa). F
  acts on the reference only, outside the feedback loop; a change of F is
  compensated in the integral (the command does not jump);
* dead-time meter and scheduling: at every reference step the samples n
  until the angle has moved by max(onset_threshold_rad, onset_fraction x
  step); the earliest n seen schedules C's gains and M's delay
  (scheduled_design); after two rest pairs the gains are also scaled by the
  calibrated slope. The angle cannot move before the command reaches it, so
  n never under-states the dead time;
* at reference 0 the integral holds while the angle is within zero_band_rad
  of 0 (the angle, clipped at 0 in the dead zone, gives a one-sided error
  there, and noise alone would wind the integral down); above the band it
  runs, so the loop brings the angle into the band: to the dead zone's edge
  for a plant whose dead zone lies below p_dead + F(0);
* model bank (model_bank, the default): a bank of Z-domain plant models
  (model_bank.ModelBank: dead zone x regulator lag x bending x delay, the
  gain kappa = 1/alpha fitted per model) sees every (command, Z(y)) pair.
  From the first reference step on (at the step if the rest at reference 0
  moved the angle by at least model_bank.BENT_AT_REST_PA of Z, else
  model_bank_onset_samples after the response's onset) and at every sample
  after, F is the best model's static line s = alpha Z + (dead zone -
  p_dead) and M the best model's response to F's part of the command (the
  whole command before the switch), so that the PI acts only on what the
  model does not explain. The fit's delay is kept within [n - 2, n]
  periods of the meter's onset n. It replaces the calibration at rest.
"""

import math
from collections import deque

import numpy as np

from .model_bank import (BENT_AT_REST_PA, MEMORY_S, SLOPE_BOUNDS, BankModel,
                         ModelBank)
from .operators import Operators
from .parameters import ControllerParameters, check_reference
from .tracking import PITracker, require_finite


#: A response that has not moved this many samples after a step is not timed.
MAX_ONSET_SAMPLES = 20
#: The camera period the defaults were tuned at [s]: the schedule's unit of dead time.
DESIGN_PERIOD_S = 0.1
#: The model bank starts a new record after this many periods measured > 5 % off its own.
BANK_PERIOD_PERSIST = 16


def scheduled_design(params: ControllerParameters, onset_samples=None, slope=None,
                     period_s: float = DESIGN_PERIOD_S):
    """Return C's (kp, ki [1/s]) and M's delay [samples] for a measured dead time and slope.

    n = onset_samples at the sample period period_s (None: not measured yet), its
    dead time in design periods n' = n period_s / DESIGN_PERIOD_S, n_ref =
    reference_model_delay_samples - reference_model_delay_offset_samples (the dead
    time the unscheduled design assumes, in design periods):

        ki = tracking_ki (n_ref / n')^dead_time_exponent (alpha^)^loop_gain_exponent
        kp = tracking_kp (n_ref / n')^dead_time_kp_exponent (alpha^)^loop_gain_exponent
        M's delay = n + reference_model_delay_offset_samples DESIGN_PERIOD_S / period_s

    alpha^ = slope (the calibrated F's slope, clipped; None before two rest pairs: 1):
    the plant seen by C has the gain dZ/ds = 1 / alpha, so the scaling moves the loop
    gain towards 1. Without a measurement the unscheduled design (n' = n_ref).
    """
    p = params
    ratio = float(period_s) / DESIGN_PERIOD_S
    n_ref = max(p.reference_model_delay_samples - p.reference_model_delay_offset_samples, 1)
    n = n_ref if onset_samples is None else max(int(onset_samples), 1) * ratio
    scale = 1.0 if slope is None else float(slope) ** p.loop_gain_exponent
    kp = p.tracking_kp * (n_ref / n) ** p.dead_time_kp_exponent * scale
    ki = p.tracking_ki * (n_ref / n) ** p.dead_time_exponent * scale
    if onset_samples is None:
        return kp, ki, int(round(p.reference_model_delay_samples / ratio))
    delay = int(onset_samples) + int(round(p.reference_model_delay_offset_samples / ratio))
    return kp, ki, min(max(delay, 0), MAX_ONSET_SAMPLES + 20)


class OperatorLoopController:
    """Figs. 6-7 with A = 0, B = D^-1 and the 2-DOF tracking controller C (module doc)."""

    MODE = 'operator'
    SCHEDULED = True   # the dead-time meter and gain scheduling (module doc)
    PREFILTER_FIELD = 'feedforward_time_constant_s'
    BANK = True        # F and M from the model bank (model_bank; module doc)

    def __init__(self, params: ControllerParameters = ControllerParameters()):
        if params.mode != self.MODE:
            raise ValueError(f'{type(self).__name__} needs mode {self.MODE!r}, '
                             f'got {params.mode!r}')
        self.params = params
        kp, ki, prior, rest, model = self._design(params)
        self._model_delay0, self._model_tau_s = model
        # K of B(u) = K u is not used (B = D^-1); Operators needs one for its B methods.
        self.operators = Operators(params.actuator, -1.0)
        ops = self.operators
        self.p_dead_pa = ops.p_dead_pa
        self.p_min_pa = float(params.p_min_pa)
        self.p_max_pa = params.max_pressure_pa
        self._theta_crit = ops.theta_crit_rad
        # Z of another static design model (the previous-model stand-in, models.py): the
        # same loop with N^-1 and D of that model; 'bellows' keeps the operators of eq. 17-18.
        self._stand_in = params.design() if params.design_model != 'bellows' else None
        self.tracker = PITracker(kp, ki, params.sample_period_s)
        self._gains = (kp, ki)
        self._rest_samples = rest
        self._prior = np.array(prior)
        self._gain_bounds = (params.feedforward_gain, params.feedforward_max_gain)
        # The bank works in the bellows Z, where a plant of the family is linear above its
        # dead zone; a stand-in design model keeps the calibration at rest.
        self._bank_on = self.BANK and params.model_bank and self._stand_in is None
        self.reset()

    @staticmethod
    def _design(params):
        """(kp, ki [1/s], (g0, b0 [Pa]), rest samples) of this law."""
        return (params.tracking_kp, params.tracking_ki,
                (params.feedforward_gain, params.feedforward_offset_pa), params.rest_samples,
                (int(params.reference_model_delay_samples),
                 params.reference_model_time_constant_s))

    # --- operators that run ------------------------------------------------------------
    def z_pa(self, angle_rad: float) -> float:
        """Z(y) = D(N^-1(y)) - p_dead [Pa], y clipped to [0, theta_crit]."""
        y = min(max(float(angle_rad), 0.0), self._theta_crit)
        if self._stand_in is not None:
            return float(self._stand_in.effective_pressure_pa(y))
        ops = self.operators
        return float(ops.d_op(ops.n_inv(y))) - self.p_dead_pa

    def a_op(self, angle_rad: float) -> float:
        """A(y) = 0 [m^2] for every y (the Bezout pair of this loop)."""
        return 0.0

    def b_op(self, pressure_pa: float) -> float:
        """B(u) = D^-1(u) [m^2]: eq. (18) continued below p_dead (sqrt of a larger number)."""
        ops = self.operators
        root = ops.c2_m2 ** 2 - 4.0 * ops.c1_m2 * ops.c3_m2_per_pa * (float(pressure_pa)
                                                                       - self.p_dead_pa)
        if root < 0.0:
            raise ValueError(f'pressure {pressure_pa!r} Pa is above p_dead + p_crit: '
                             'D^-1 (eq. 18) has no real value')
        return ops.n * math.sqrt(root)

    def b_inv(self, w_m2: float) -> float:
        """B^-1(w) = D(w) = p_dead + (n^2 C2^2 - w^2) / (4 C1 C3 n^2) [Pa]."""
        return float(self.operators.d_op(float(w_m2)))

    def feedforward_pa(self, reference_rad: float) -> float:
        """F(r) [Pa]: the feed-forward part of C (base_pa of Z(r))."""
        return self.base_pa(self.z_pa(reference_rad))

    # --- state -------------------------------------------------------------------------
    def reset(self) -> None:
        """Integral 0, feed-forward back to its prior, no rest pairs."""
        self.tracker.reset()
        self._model_queue = []
        self._model_pa = None
        self._model_delay = self._model_delay0
        self._onset = None   # [samples since the step, y at the step, threshold, sign]
        self.dead_time_samples = None   # measured onset of the response [samples]
        self.tracker.kp, self.tracker.ki_per_s = self._gains
        self._rest_count = 0
        self._rest_sum = 0.0
        self._calibrated_reference = None
        self._last_reference = None
        self.rest_pairs = []
        self.saturated = False
        self.last_command_pa = 0.0
        self._z_ff = None          # Z(r) through the feed-forward's prefilter [Pa]
        self._bank_line = None     # (alpha, b [Pa]) of the bank's fit, once it took over
        self._bank_restart(0.0)

    @property
    def period_s(self) -> float:
        return self.tracker.period_s

    @property
    def valid_period_range_s(self):
        return self.params.valid_period_range_s

    def set_sample_period(self, period_s: float) -> bool:
        """Use period_s [s] from the next sample on; False if outside valid_period_range_s."""
        period = require_finite('period_s', period_s, 's')
        if period <= 0.0:
            raise ValueError(f'period_s must be > 0, got {period_s!r} s')
        self.tracker.period_s = period
        bank = self.bank
        if bank is not None:
            # The bank's models are discretised for its period: a new record at a period
            # measured off by more than 5 % for BANK_PERIOD_PERSIST samples (a burst of
            # queued angles on a busy machine is not a new camera rate).
            off = abs(period - bank.period_s) > 0.05 * bank.period_s
            self._bank_period_off = self._bank_period_off + 1 if off else 0
            if self._bank_period_off >= BANK_PERIOD_PERSIST:
                self._bank_restart(self.last_command_pa)
        low, high = self.valid_period_range_s
        return low <= period <= high

    # --- model bank (module doc) ----------------------------------------------------------
    def _bank_restart(self, rest_pa: float) -> None:
        """Start a new bank record at rest under rest_pa [Pa]; F keeps the line it has."""
        self.bank = ModelBank(self.tracker.period_s, rest_pa) if self._bank_on else None
        self.bank_fit = None       # the fit in force (model_bank.BankFit)
        self._bank_model = None    # its model, run on F's part of the command (M)
        # M's input over the models' memory: a new model replays it from rest under its
        # first entry (model_bank.MEMORY_S), not the whole record.
        self._bank_history = deque(maxlen=max(2, math.ceil(MEMORY_S / self.tracker.period_s)))
        self._bank_history_rest = rest_pa
        self._bank_rest_z = None   # (min, max) Z(y) before the record's first step [Pa]
        self._bank_since_step = None
        self._bank_onset_at = None
        self._bank_armed = False
        self._bank_period_off = 0   # consecutive periods measured off the bank's

    def _bank_sample(self, stepped: bool, z_y: float, command: float, dt_s) -> None:
        """Add this sample to the bank; from the first step on, refit F and M (module doc).

        dt_s: the time since the previous sample [s] (None: one period); a sample off the
        period by more than half of it advances the models by it and is not fitted.
        """
        bank = self.bank
        bank.add(command, z_y, dt_s)
        history = self._bank_history
        if len(history) == history.maxlen:
            self._bank_history_rest = history[0][1]   # the command that leaves
        if self._bank_model is None:
            history.append((dt_s, command))
        else:
            feedforward = min(max(self.p_dead_pa + self.base_pa(self._z_ff), self.p_min_pa),
                              self.p_max_pa)
            history.append((dt_s, feedforward))
            self._bank_model.send(feedforward)
        if self._bank_since_step is None:
            if not stepped:
                low, high = self._bank_rest_z or (z_y, z_y)
                self._bank_rest_z = (min(low, z_y), max(high, z_y))
                return
            self._bank_since_step = 0
        self._bank_since_step += 1
        if self._bank_onset_at is None and self.dead_time_samples is not None:
            self._bank_onset_at = self._bank_since_step
        if not self._bank_armed:
            low, high = self._bank_rest_z or (0.0, 0.0)
            after = self.params.model_bank_onset_samples
            self._bank_armed = high - low >= BENT_AT_REST_PA or (
                self._bank_onset_at is not None
                and self._bank_since_step - self._bank_onset_at >= after)
        if self._bank_armed:
            self._bank_refit()

    def _bank_refit(self) -> None:
        n = self.dead_time_samples
        period = self.tracker.period_s
        fit = self.bank.best(max(n - 2, 0) * period if n is not None else 0.0,
                             n * period if n is not None else None)
        if fit is None:
            return
        low, high = SLOPE_BOUNDS
        if self._bank_line is None:
            # F takes over from the prior: what the integral carried is F's now.
            self.tracker.reset(0.0)
        slope = min(max(fit.slope, low), high)
        self._bank_line = (slope, fit.dead_zone_pa - self.p_dead_pa)
        if self.bank_fit is None or fit.index != self.bank_fit.index:
            model = BankModel(self.bank, fit, self._bank_history_rest)
            for elapsed_s, command in self._bank_history:
                model.advance(elapsed_s)
                model.send(command)
            self._bank_model = model
        # M's gain is F's inverse slope, the fit's clipped as F's is: at rest M then expects
        # Z(r) exactly, so the integral removes every static error of the fit.
        self._bank_model.kappa = 1.0 / slope
        self.bank_fit = fit

    # --- one sample ----------------------------------------------------------------------
    def command_from_operators(self, angle_rad: float, reference_rad: float, expected_pa: float,
                               integral_pa: float) -> float:
        """Return u = B^-1(C(e~) - A(y)) composed from the operators, unclamped [Pa] (test path).

        C(e~) = B(p_dead + F(r) + kp e~_1 + integral), e~_1 = expected_pa - Z(y)
        (expected_pa = M(Z(r)), see expected_pa; F of this sample's prefiltered
        Z(r)); the integral already includes this sample's increment.
        """
        e = float(expected_pa) - self.z_pa(angle_rad)
        z_f = self._z_ff if self._z_ff is not None else self.z_pa(reference_rad)
        s = self.base_pa(z_f) + self.tracker.kp * e + integral_pa
        w = self.b_op(min(self.p_dead_pa + s, self.p_max_pa))
        return self.b_inv(w - self.a_op(angle_rad))

    def update(self, angle_rad: float, reference_rad: float, dt_s: float = None) -> float:
        """One sample: measured angle [rad], reference [rad] -> clamped pressure command [Pa].

        dt_s, the time since the previous sample [s] (None: one period), is used by
        the model bank only (the integral uses the scheduled period,
        set_sample_period): the models advance by it, and a sample off the period by
        more than half of it is not fitted (a stall or a burst of queued angles).
        """
        y = require_finite('angle', angle_rad, 'rad')
        r = check_reference(self.params, reference_rad)
        stepped = r != 0.0 and r != self._last_reference
        if self._bank_model is not None:
            self._bank_model.advance(dt_s)   # M at this sample's time
        if r != self._last_reference:
            self._rest_count, self._rest_sum = 0, 0.0
            if self._last_reference is not None:
                self._start_onset(y, r - self._last_reference)
            self._last_reference = r
        else:
            self._watch_onset(y)
        z_r = self.z_pa(r)
        z_y = self.z_pa(y)
        if self._model_pa is None:   # M starts at rest at the first reference (tuned so)
            self._model_pa = z_r
            self._model_queue = [z_r] * self._model_delay
        e = self.expected_pa(z_r) - z_y
        tracker = self.tracker
        base = self.p_dead_pa + self.base_pa(self._prefilter(z_r))
        frozen = base + tracker.output(e, freeze=True)
        raw = base + tracker.output(e)
        low, high = self.p_min_pa, self.p_max_pa
        self.saturated = raw > high or raw < low
        if self.saturated:
            limit = high if raw > high else low
            tracker.reset(tracker.integral + (limit - frozen))   # du/dx = 1
            command = limit
        elif self._holds_integral(r) and y <= self.params.zero_band_rad:
            command = frozen   # at reference 0 the error is one-sided (module doc)
        else:
            tracker.step(e)
            command = raw
            if r != 0.0 or not self._holds_integral(r):
                self._watch_rest(r, z_r, e, command)
        self.last_command_pa = command
        if self.bank is not None:
            self._bank_sample(stepped, z_y, command, dt_s)
        return command

    # --- dead-time meter and scheduling (module doc) -------------------------------------
    def _start_onset(self, y: float, step_rad: float) -> None:
        """Start timing the response to a reference step of step_rad [rad] from angle y."""
        p = self.params
        if self.SCHEDULED and p.dead_time_scheduling:
            self._onset = [0, y, max(p.onset_threshold_rad, p.onset_fraction * abs(step_rad)),
                           math.copysign(1.0, step_rad)]

    def _watch_onset(self, y: float) -> None:
        """Count one sample of a step; at the response's onset reschedule if it came earlier."""
        if self._onset is None:
            return
        onset = self._onset
        onset[0] += 1
        if (y - onset[1]) * onset[3] <= onset[2]:
            if onset[0] >= MAX_ONSET_SAMPLES:
                self._onset = None
            return
        self._onset = None
        if self.dead_time_samples is None or onset[0] < self.dead_time_samples:
            self.dead_time_samples = onset[0]
            self._schedule()

    def _schedule(self) -> None:
        """Apply scheduled_design to the tracker and M (a delay change keeps M's output)."""
        slope = self._slope() if len(self.rest_pairs) >= 2 else None
        kp, ki, delay = scheduled_design(self.params, self.dead_time_samples, slope,
                                         self.tracker.period_s)
        self.tracker.kp, self.tracker.ki_per_s = kp, ki
        queue = self._model_queue
        while len(queue) > delay:
            queue.pop(0)
        while len(queue) < delay:
            queue.insert(0, queue[0] if queue else self._model_pa)
        self._model_delay = delay

    def _prefilter(self, z_r: float) -> float:
        """Z(r) through the first-order prefilter of F (feedforward_time_constant_s) [Pa]."""
        tau = getattr(self.params, self.PREFILTER_FIELD)
        if self._z_ff is None or tau <= 0.0:
            self._z_ff = z_r
        else:
            self._z_ff += -math.expm1(-self.tracker.period_s / tau) * (z_r - self._z_ff)
        return self._z_ff

    def _watch_rest(self, r: float, z_r: float, e: float, command: float) -> None:
        """Feed-forward calibration: one rest pair per level (module doc)."""
        params = self.params
        if self._rest_samples <= 0 or r == self._calibrated_reference or self.bank is not None:
            return
        if abs(e) > params.rest_band_pa:
            self._rest_count, self._rest_sum = 0, 0.0
            return
        self._rest_count += 1
        self._rest_sum += command - self.p_dead_pa
        if self._rest_count < self._rest_samples:
            return
        s = self._rest_sum / self._rest_count
        self._calibrated_reference = r
        old = self.base_pa(z_r)
        self.rest_pairs = sorted([p for p in self.rest_pairs if abs(p[0] - z_r) > 1e-9]
                                 + [(z_r, s)])
        # Bumpless: the command at this reference stays what it was.
        self.tracker.reset(self.tracker.integral + old - self.base_pa(z_r))
        if self.SCHEDULED and len(self.rest_pairs) >= 2:
            self._schedule()

    def _slope(self) -> float:
        """Least-squares slope of the rest pairs (>= 2), clipped to the feed-forward's bounds."""
        z = np.array([p[0] for p in self.rest_pairs])
        v = np.array([p[1] for p in self.rest_pairs])
        zm, vm = float(z.mean()), float(v.mean())
        low, high = self._gain_bounds
        return min(max(float(np.dot(z - zm, v - vm) / np.dot(z - zm, z - zm)), low), high)

    def base_pa(self, z_r: float) -> float:
        """F at an effective reference pressure z_r [Pa] (module doc, feed-forward calibration).

        No rest pair: g0 z + b0. One pair (z1, s1): s1 + g_lo (z - z1), the
        slope of the softest plant of the set, which never overshoots in
        either direction (moving it towards s1 / z1 did not help on the
        tuning set). Two or more: the least-squares line through them,
        its slope clipped to [g_lo, g_hi].
        """
        if self._bank_line is not None:
            return float(self._bank_line[0] * z_r + self._bank_line[1])
        pairs = self.rest_pairs
        if not pairs:
            return float(self._prior[0] * z_r + self._prior[1])
        if len(pairs) == 1:
            z1, s1 = pairs[0]
            return float(s1 + self._gain_bounds[0] * (z_r - z1))
        zm = float(np.mean([p[0] for p in pairs]))
        vm = float(np.mean([p[1] for p in pairs]))
        return float(vm + self._slope() * (z_r - zm))

    def expected_pa(self, z_r: float) -> float:
        """M(Z(r)) [Pa]: the reference through the nominal response model (one sample on).

        M = delay of reference_model_delay_samples samples, then a first-order
        lag of reference_model_time_constant_s (exact for a held input); what
        the angle's Z should show if the plant were nominal. At rest M(Z(r)) = Z(r);
        after reset() or track() M starts at rest at the first reference (so the first
        step's error is Z(r) - Z(y) at once; starting M at the angle measured worse
        on the tuning set: 9 plants of 24 passed instead of 13).
        """
        queue = self._model_queue
        queue.append(z_r)
        target = queue.pop(0)
        if self._model_tau_s > 0.0:
            alpha = -math.expm1(-self.tracker.period_s / self._model_tau_s)
            self._model_pa += alpha * (target - self._model_pa)
        else:
            self._model_pa = target
        if self._bank_model is not None:
            return self._bank_model.expected_pa()
        return self._model_pa

    def track(self, command_pa: float, angle_rad: float, reference_rad: float) -> None:
        """Start bumplessly: the integral makes the command for (angle, reference) command_pa.

        Except for a loop that has not stepped since its reset, at reference 0
        where its integral holds (hold_integral_at_zero): the angle there says
        nothing about the command (0 for every pressure below the dead zone),
        and winding the fresh integral to give command_pa (the node's start from
        the safe 0 Pa once an applier follows: -(p_dead + F(0))) would carry a
        false deficit into the first step. It starts as a fresh loop at rest.
        The reference model M and F's prefilter start at the angle's Z, so that
        a start far from the reference (a grasp's release, then the reference)
        approaches it as a step does.
        """
        u = require_finite('command', command_pa, 'Pa')
        y = require_finite('angle', angle_rad, 'rad')
        r = check_reference(self.params, reference_rad)
        z_y = self.z_pa(y)
        # M and F's prefilter start where the plant is (error 0): from there the loop
        # approaches the reference through M as after a step, not as from a jump of it.
        self._model_pa = z_y
        self._model_queue = [z_y] * self._model_delay
        self._z_ff = z_y
        if not (self._last_reference is None and self._holds_integral(r)):
            self.tracker.track(u - self.p_dead_pa - self.base_pa(z_y), 0.0)
        self.last_command_pa = u
        if self._bank_on:
            # The plant has held u (the node starts from a command known to be applied):
            # a new record at rest there; F keeps the line of an earlier fit.
            self._bank_restart(u)

    def _holds_integral(self, reference_rad: float) -> bool:
        """Tell whether the integral may hold at this reference (0, hold_integral_at_zero).

        In update() it holds there only while the angle is inside zero_band_rad.
        """
        return reference_rad == 0.0 and self.SCHEDULED and self.params.hold_integral_at_zero


class LinearisedPI(OperatorLoopController):
    """Baseline: PI on the linearised angle Z(y) (eq. 10 inverted) + fixed feed-forward.

    u = p_dead + f Z(r) + kp (Z(r) - Z(y)) + x, clamped, the same anti-windup;
    f = linearised_feedforward_gain (tuned by the same rule: 0.08, i.e. hardly any; the
    issue's practitioner used 0.8 x the nominal
    stiffness), no calibration. What a practitioner would write from the same
    model; the operator loop differs only in its designed gains and the
    calibrated feed-forward.
    """

    MODE = 'linearised_pi'
    BANK = False

    @staticmethod
    def _design(params):
        return (params.linearised_kp, params.linearised_ki,
                (params.linearised_feedforward_gain, 0.0), 0, (0, 0.0))

    SCHEDULED = False   # no dead-time meter, no slope scaling, integral runs at 0 too
    PREFILTER_FIELD = 'linearised_feedforward_time_constant_s'   # its own, tuned with it
