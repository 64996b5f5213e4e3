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

"""The default loop (Figs. 6-7, A = 0, B = D^-1, 2-DOF C) and the linearised-PI baseline.

Operators, composition, anti-windup, feed-forward calibration, scheduling.
"""

import collections
import math

import numpy as np
import pytest

from actuator_model import TABLE1, angle_from_pressure_saturated, pressure_from_angle
from operator_controller import (ControllerParameters, LinearisedPI, OperatorLoopController,
                                 make_controller)
from operator_controller.model_bank import (BENT_AT_REST_PA, MEMORY_S, SLOPE_BOUNDS, BankModel,
                                           ModelBank)
from operator_controller.operator_loop import scheduled_design

DEAD = TABLE1.replace(dead_zone_pa=2000.0)
PARAMS = ControllerParameters(actuator=DEAD)


def test_the_default_mode_is_the_operator_loop():
    assert ControllerParameters().mode == 'operator'
    assert type(make_controller(ControllerParameters())) is OperatorLoopController
    assert type(make_controller(ControllerParameters(mode='linearised_pi'))) is LinearisedPI


@pytest.mark.parametrize('angle', [0.1, 0.5, 1.0, 2.0, 3.0, 4.0, 4.4])
def test_operators_satisfy_the_bezout_identity_and_z_is_eq10_inverted(angle):
    ctrl = OperatorLoopController(PARAMS)
    ops = ctrl.operators
    w = float(ops.n_inv(angle))
    # A N + B D = 0 + D^-1 D = I on the range of D (eq. 14 with M = I).
    assert ctrl.a_op(float(ops.n_op(w))) + ctrl.b_op(float(ops.d_op(w))) == \
        pytest.approx(w, rel=1e-12)
    assert ctrl.b_inv(ctrl.b_op(7000.0)) == pytest.approx(7000.0, rel=1e-12)
    # continued below p_dead
    assert ctrl.b_inv(ctrl.b_op(500.0)) == pytest.approx(500.0, rel=1e-9)
    assert ctrl.z_pa(angle) == pytest.approx(float(pressure_from_angle(angle, DEAD)) - 2000.0,
                                             rel=1e-9)
    with pytest.raises(ValueError, match='no real value'):
        ctrl.b_op(2000.0 + ops.p_crit_pa * 1.01)


def _recorded_inputs():
    """(angle, reference) pairs of a plausible run: noisy first-order approach to a staircase."""
    rng = np.random.default_rng(5)
    refs = np.repeat([0.5, 1.0, 2.0, 1.5], 15)
    y, out = 0.0, []
    for r in refs:
        out.append((y + 0.005 * rng.standard_normal(), float(r)))
        y += 0.3 * (r - y)
    return out


def _recorded_run(limit=400):
    """(angle, reference) of the committed reference run (bags/reference_paper), in order.

    The paper scenario over DDS with the default controller: a 3.0 rad step (bags/README.md).

    The CSV beside the bag has one row per message of any topic, each column holding its
    topic's latest value: a new estimated angle is a row whose angle changed. The
    reference is 0 rad (the node's parameter) until the first actuator/angle_ref; the run
    ends at `limit` angles or a return to 0 rad.
    """
    import csv
    import pathlib
    path = (pathlib.Path(__file__).resolve().parents[3] / 'bags' / 'reference_paper'
            / 'paper.csv')
    if not path.is_file():
        pytest.skip(f'{path} is not in this checkout (the workspace\'s committed run)')
    out, last = [], None
    with path.open() as f:
        for row in csv.DictReader(f):
            if not row['actuator/angle'] or row['actuator/angle'] == last:
                continue
            last = row['actuator/angle']
            reference = float(row['actuator/angle_ref'] or 0.0)
            if reference == 0.0 and any(r != 0.0 for _, r in out):
                break
            out.append((float(last), reference))
    return out[:limit]


def _check_composition(params, inputs):
    """Feed inputs to a fresh loop and to the operators composed here; the onsets seen.

    u_k = B^-1(C(e~)_k - A(y_k)), C = B(p_dead + F(r) + kp e~ + ki T sum e~),
    e~ = M(Z(r)) - Z(y), M = a delay of samples then the first-order lag, F of the
    prefiltered Z(r), kp, ki, M's delay scheduled on the earliest measured onset
    (scheduled_design), the integral held at reference 0 inside the zero band.
    With the model bank (params.model_bank): a ModelBank of the test's own fed with
    every (command, Z(y)); from the first step on, once the rest before it moved Z(y) by
    BENT_AT_REST_PA or model_bank_onset_samples after the first onset, F = the best
    fit's line (slope within SLOPE_BOUNDS), M = the fit's model run on the commands (F's
    part of them after the switch; a new model replays the last MEMORY_S of them from rest
    under the one before) with the gain 1 / F's slope, the integral 0 at the
    switch; refitted every sample, the fit's delay within [n - 2, n] periods of the
    earliest onset n.
    """
    ctrl = OperatorLoopController(params)
    bank = ModelBank(params.sample_period_s) if params.model_bank else None
    line = fit = bank_model = rest_z = since = onset_at = None
    history = collections.deque(maxlen=math.ceil(MEMORY_S / params.sample_period_s))
    history_rest, armed = 0.0, False
    ops, period = ctrl.operators, params.sample_period_s

    def z(y):
        return float(ops.d_op(ops.n_inv(min(max(y, 0.0), ops.theta_crit_rad)))) - 2000.0

    alpha = -math.expm1(-period / params.reference_model_time_constant_s)
    kp, ki, delay = scheduled_design(params)
    assert (kp, ki, delay) == (params.tracking_kp, params.tracking_ki,
                               params.reference_model_delay_samples)
    tau_f = params.feedforward_time_constant_s
    assert tau_f > 0.0   # the default prefilters F's reference
    beta = -math.expm1(-period / tau_f)
    queue, model, integral, zf = None, None, 0.0, None
    last_r, onset, best, onsets, saturated = None, None, None, [], 0
    for y, r in inputs:
        step = r != 0.0 and r != last_r
        if last_r is not None and r != last_r:   # a step: time its response
            onset = [0, y, max(params.onset_threshold_rad,
                               params.onset_fraction * abs(r - last_r)), np.sign(r - last_r)]
        elif onset is not None:
            onset[0] += 1
            if (y - onset[1]) * onset[3] > onset[2]:
                onsets.append(onset[0])
                if best is None or onset[0] < best:
                    best = onset[0]
                    kp, ki, delay = scheduled_design(params, best)
                    while len(queue) > delay:
                        queue.pop(0)
                    while len(queue) < delay:
                        queue.insert(0, queue[0])
                onset = None
        last_r = r
        zr = z(r)
        if queue is None:   # M and the prefilter start at rest at the first reference
            queue, model, zf = [zr] * delay, zr, zr
        queue.append(zr)
        model += alpha * (queue.pop(0) - model)
        zf += beta * (zr - zf)
        if bank_model is not None:
            bank_model.advance()     # one period on: M at this sample
        e = (model if bank_model is None else bank_model.expected_pa()) - z(y)
        ff = (params.feedforward_gain * zf + params.feedforward_offset_pa if line is None
              else line[0] * zf + line[1])
        held = r == 0.0 and y <= params.zero_band_rad     # held at 0 inside the zero band
        stepped = integral + (0.0 if held else ki * period * e)
        raw = 2000.0 + ff + kp * e + stepped
        low, high = params.p_min_pa, params.max_pressure_pa
        got = ctrl.update(y, r)
        if raw > high or raw < low:      # anti-windup: back-calculation to the clamp
            expected = high if raw > high else low
            integral = expected - (2000.0 + ff + kp * e)
            saturated += 1
        else:
            integral = stepped
            w = ctrl.b_op(raw)                                          # C's output [m^2]
            expected = ctrl.b_inv(w - ctrl.a_op(y))                     # u = B^-1(C - A(y))
        assert ctrl.saturated == (raw > high or raw < low)
        assert got == pytest.approx(expected, rel=1e-9, abs=1e-6)
        expected_z = model if bank_model is None else bank_model.expected_pa()
        if bank is None or ctrl.bank_fit is None:
            assert ctrl.tracker.integral == pytest.approx(integral, rel=1e-9, abs=1e-6)
            assert got == pytest.approx(ctrl.command_from_operators(
                y, r, expected_z, ctrl.tracker.integral), rel=1e-9, abs=1e-6)
        if bank is None:
            continue
        bank.add(got, z(y))
        if len(history) == history.maxlen:
            history_rest = history[0]    # M's memory: a new model replays the last MEMORY_S
        if bank_model is None:
            history.append(got)
        else:
            history.append(min(max(2000.0 + ff, low), high))
            bank_model.send(history[-1])
        if since is None and not step:
            rest_z = (min(rest_z[0], z(y)), max(rest_z[1], z(y))) if rest_z else (z(y), z(y))
            continue
        since = 0 if since is None else since
        since += 1
        onset_at = since if onset_at is None and best is not None else onset_at
        spread = rest_z[1] - rest_z[0] if rest_z else 0.0
        armed = armed or spread >= BENT_AT_REST_PA or (
            onset_at is not None and since - onset_at >= params.model_bank_onset_samples)
        if not armed:
            continue
        new_fit = bank.best(max(best - 2, 0) * period if best else 0.0,
                            best * period if best else None)
        if line is None:
            integral = 0.0
        line = (min(max(new_fit.slope, SLOPE_BOUNDS[0]), SLOPE_BOUNDS[1]),
                new_fit.dead_zone_pa - 2000.0)
        if fit is None or new_fit.index != fit.index:
            bank_model = BankModel(bank, new_fit, history_rest)
            for command in history:
                bank_model.advance()
                bank_model.send(command)
        bank_model.kappa = 1.0 / line[0]   # M at rest expects Z(r): F's inverse slope
        fit = new_fit
        assert ctrl.bank_fit == fit
        assert ctrl.tracker.integral == pytest.approx(integral, rel=1e-9, abs=1e-6)
    assert ctrl.dead_time_samples == best == min(onsets)
    assert (ctrl.tracker.kp, ctrl.tracker.ki_per_s) == (kp, ki) != scheduled_design(params)[:2]
    assert (fit is not None) == params.model_bank   # with the bank, its fit took over
    return onsets, saturated


@pytest.mark.parametrize('bank', [True, False])
def test_the_command_is_the_composition_of_the_operators_on_synthetic_inputs(bank):
    """The composition on a noisy first-order approach to a staircase, three onsets."""
    onsets, saturated = _check_composition(PARAMS.replace(rest_samples=0, model_bank=bank),
                                           _recorded_inputs())
    assert len(onsets) == 3 and saturated == 0


@pytest.mark.parametrize('bank', [True, False])
def test_the_command_is_the_composition_of_the_operators_on_recorded_inputs(bank):
    """The composition on the angles and the reference of the committed recorded run.

    The default (the model bank) and without it; rest_samples=0: without the bank F
    keeps its prior (the calibration at rest levels is tested below).
    """
    inputs = _recorded_run()
    assert len(inputs) >= 50 and {r for _, r in inputs} == {0.0, 3.0}
    onsets, saturated = _check_composition(PARAMS.replace(rest_samples=0, model_bank=bank),
                                           inputs)
    # Replayed open loop (the angles those of the run's own commands), the loop sits at
    # the clamp on part of the samples (the anti-windup is composed too); the others go
    # through the whole composition.
    assert len(onsets) == 1 and len(inputs) - saturated >= 20
    print(f'recorded run: {len(inputs)} angles, onset {onsets[0]} samples, {saturated} at '
          'the clamp')


def test_scheduled_design_and_its_stability_for_every_onset():
    """scheduled_design: the unscheduled design at n_ref, ki ~ 1/n, M's delay n + offset.

    And the gains x slope^exponent.
    """
    p = ControllerParameters()
    n_ref = p.reference_model_delay_samples - p.reference_model_delay_offset_samples
    assert scheduled_design(p, n_ref)[:2] == pytest.approx(scheduled_design(p)[:2])
    kp1, ki1, delay1 = scheduled_design(p, 1)
    assert ki1 == pytest.approx(p.tracking_ki * n_ref ** p.dead_time_exponent)
    assert delay1 == 1 + p.reference_model_delay_offset_samples
    kp_s, ki_s, _ = scheduled_design(p, 2, slope=1.3)
    kp_u, ki_u, _ = scheduled_design(p, 2)
    assert ki_s / ki_u == pytest.approx(1.3 ** p.loop_gain_exponent)
    # Stability of the scheduled loops over the declared set:
    # actuator_bringup's test_scheduled_loops_are_stable_at_every_corner_of_the_set.


def test_anti_windup_puts_the_command_on_the_limit_and_recovers_at_once():
    ctrl = OperatorLoopController(PARAMS.replace(rest_samples=0))
    top = PARAMS.max_pressure_pa
    commands = [ctrl.update(0.0, 4.4) for _ in range(100)]  # the angle never moves
    assert commands[-80:] == [pytest.approx(top)] * 80 and ctrl.saturated
    # Back-calculation: the integral holds exactly what puts the command on the limit.
    base = 2000.0 + ctrl.base_pa(ctrl.z_pa(4.4))
    e = ctrl._model_pa - ctrl.z_pa(0.0)
    assert base + ctrl.tracker.kp * e + ctrl.tracker.integral == pytest.approx(top, rel=1e-9)
    # The angle arrives: the command leaves the limit within a few samples, not after the
    # hundred samples of wind-up a plain integral would have stored.
    left = [ctrl.update(4.4, 4.4) < top for _ in range(3)]
    assert any(left)


def test_feed_forward_calibration_learns_the_true_line_without_a_jump():
    """A plant with E x1.25 (s = 1.25 Z) and 1 kPa more dead zone (b = 1000 Pa) at rest.

    The calibration of the loop without its model bank (the bank replaces it).
    """
    ctrl = OperatorLoopController(PARAMS.replace(rest_samples=3, model_bank=False))

    def truth(zr):
        return 1.25 * zr + 1000.0

    for level in (0.5, 1.0, 2.0):
        zr = ctrl.z_pa(level)
        # Hold the plant at the level with the command it needs (set the integral to it).
        ctrl.track(2000.0 + truth(zr), level, level)
        before = ctrl.update(level, level)
        for _ in range(5):
            after = ctrl.update(level, level)
        assert after == pytest.approx(before, abs=1e-6)           # bumpless calibration
    assert len(ctrl.rest_pairs) == 3
    for level in (3.0, 4.0):   # the calibrated F predicts unseen levels
        assert ctrl.feedforward_pa(level) == pytest.approx(truth(ctrl.z_pa(level)), rel=1e-6)


def test_one_rest_pair_extrapolates_with_the_softest_slope():
    ctrl = OperatorLoopController(PARAMS)
    ctrl.rest_pairs = [(3000.0, 4000.0)]
    g_lo = PARAMS.feedforward_gain
    assert ctrl.base_pa(5000.0) == pytest.approx(4000.0 + g_lo * 2000.0)
    assert ctrl.base_pa(1000.0) == pytest.approx(4000.0 - g_lo * 2000.0)
    ctrl.reset()
    assert ctrl.rest_pairs == [] and ctrl.base_pa(1000.0) == pytest.approx(
        g_lo * 1000.0 + PARAMS.feedforward_offset_pa)


def test_linearised_pi_is_a_pi_on_z_with_a_fixed_feed_forward():
    params = PARAMS.replace(mode='linearised_pi')
    ctrl = LinearisedPI(params)
    z1, z0 = ctrl.z_pa(1.0), ctrl.z_pa(0.3)
    e = z1 - z0
    expected = 2000.0 + params.linearised_feedforward_gain * z1 + params.linearised_kp * e + \
        params.linearised_ki * params.sample_period_s * e
    assert ctrl.update(0.3, 1.0) == pytest.approx(expected, rel=1e-12)
    for _ in range(30):
        ctrl.update(1.0, 1.0)
    assert ctrl.rest_pairs == []   # no calibration in the baseline


@pytest.mark.parametrize('change', [{'feedforward_gain': 0.0}, {'feedforward_gain': 1.2},
                                    {'feedforward_max_gain': 0.9}, {'rest_samples': -1},
                                    {'reference_model_delay_samples': 2.5},
                                    {'tracking_ki': -1.0},
                                    {'feedforward_time_constant_s': -0.1}])
def test_bad_parameters_raise(change):
    with pytest.raises(ValueError):
        ControllerParameters(**change)


def test_track_gives_a_bumpless_start():
    ctrl = OperatorLoopController(PARAMS)
    ctrl.track(6000.0, 1.0, 1.0)
    assert ctrl.update(1.0, 1.0) == pytest.approx(6000.0, abs=1e-6)


def test_a_resume_at_reference_0_carries_no_deficit_into_the_first_step():
    """Check that a fresh loop's track(0 Pa) at reference 0 leaves it a fresh loop at rest.

    Bumpless there would wind the integral to -(p_dead + F(0)) and start the
    first step with that deficit. A loop that has run stays bumpless at 0 too
    (a grasp's release, a resume after the watchdog).
    """
    angles = [0.0] * 5 + [0.0, 0.0, 0.05, 0.2, 0.45, 0.7, 0.85, 0.95, 1.0, 1.0]
    refs = [0.0] * 5 + [1.0] * 10

    def run(resume):
        ctrl = OperatorLoopController(PARAMS)
        if resume:
            ctrl.track(0.0, 0.0, 0.0)     # the node's start after a freeze
        return [ctrl.update(y, r) for y, r in zip(angles, refs)], ctrl
    fresh, _ = run(False)
    resumed, ctrl = run(True)
    assert resumed == pytest.approx(fresh, abs=1e-9)
    assert fresh[0] > 0.0   # the loop at rest commands its feed-forward, not 0 Pa
    # A loop that has run, away from 0 or at 0, and the baseline (whose integral runs at
    # 0): the start stays bumpless.
    ctrl.track(4000.0, 0.5, 0.5)
    assert ctrl.update(0.5, 0.5) == pytest.approx(4000.0, abs=1e-6)
    ctrl.track(0.0, 0.0, 0.0)
    assert ctrl.update(0.0, 0.0) == pytest.approx(0.0, abs=1e-6)
    baseline = LinearisedPI(PARAMS.replace(mode='linearised_pi'))
    baseline.track(0.0, 0.0, 0.0)
    assert baseline.update(0.0, 0.0) == pytest.approx(0.0, abs=1e-6)


def _at_reference_0(dead_zone_pa, samples, params=PARAMS, seed=3):
    """Run the loop at reference 0 on a static eq. (10) plant with a lagged pressure.

    Return (angles, commands); the angle carries the declared 0.005 rad noise.
    """
    from actuator_model import angle_from_pressure
    plant = TABLE1.replace(dead_zone_pa=dead_zone_pa)
    ctrl, rng = OperatorLoopController(params), np.random.default_rng(seed)
    pressure, angles, commands = 0.0, [], []
    for _ in range(samples):
        y = float(angle_from_pressure(pressure, plant)) + 0.005 * rng.standard_normal()
        u = ctrl.update(y, 0.0)
        pressure += 0.6 * (u - pressure)        # the regulator's lag over one sample
        angles.append(y)
        commands.append(u)
    return np.array(angles), np.array(commands)


def test_at_reference_0_the_loop_brings_the_angle_into_the_zero_band():
    """A plant whose dead zone lies below p_dead + F(0) is brought to 0 rad, not held bent.

    At reference 0 the loop commands p_dead + F(0) (3.1 kPa by default); with the
    integral held whatever the angle, a 1 kPa dead zone bent the actuator to about
    0.38 rad at 0 rad. Above zero_band_rad the integral runs on the one-sided error
    and stops inside the band: at the dead zone's edge, not at 0 Pa.
    """
    band = PARAMS.zero_band_rad
    assert band == pytest.approx(3 * 0.005)
    angles, commands = _at_reference_0(1000.0, 60)
    assert angles[5] > 0.2                       # bent by the feed-forward at first
    assert np.abs(angles[-20:]).max() < band + 3 * 0.005
    assert 1000.0 <= commands[-1] < 1000.0 + pressure_from_angle(band, TABLE1)
    held, _ = _at_reference_0(1000.0, 60, PARAMS.replace(zero_band_rad=0.5))
    assert held[-20:].mean() > 0.3                # the former behaviour: held bent


def test_at_reference_0_noise_alone_never_winds_the_integral():
    """A plant in its dead zone shows only noise: the command stays near p_dead + F(0).

    The proportional part follows the noise (kp Z(y) for y > 0, tens of Pa); the
    integral moves only at an excursion beyond the 3 sigma band, one step of ki T Z(y)
    each (about 15 Pa). With the integral running on the clipped noise instead (band 0)
    the command falls steadily: by 0.43 kPa over these 20 s.
    """
    rest = 2000.0 + PARAMS.feedforward_offset_pa
    angles, commands = _at_reference_0(4000.0, 200)
    assert np.abs(angles).max() < 0.025           # noise only, up to 5 sigma
    assert commands.max() <= rest + 1e-9 and commands.min() > rest - 100.0
    assert abs(commands[-50:].mean() - rest) < 40.0
    _a, wound = _at_reference_0(4000.0, 200, PARAMS.replace(zero_band_rad=0.0))
    assert wound[-1] < rest - 300.0


def test_stand_in_design_model_changes_only_z():
    """design_model hooke_fit: the same loop with Z of the Hooke stand-in (models.py)."""
    stand_in = PARAMS.replace(design_model='hooke_fit')
    ctrl = OperatorLoopController(stand_in)
    model = stand_in.design()
    for angle in (0.5, 2.0, 3.5):
        assert ctrl.z_pa(angle) == pytest.approx(model.effective_pressure_pa(angle), rel=1e-12)
        assert ctrl.z_pa(angle) != pytest.approx(OperatorLoopController(PARAMS).z_pa(angle),
                                                 rel=1e-3)


def test_pi_loop_stability_at_the_corners_of_the_set():
    """The linearised sampled PI loop (stability.pi_loop_matrix) at the set's worst corner.

    The worst corner: (largest loop gain, lag, tube delay, extra samples and latency + jitter):
    the gains scheduled on the earliest onset that corner can show are stable; four times
    their integral gain is not; the unscheduled gains (in force until the first onset is
    seen) sit on the edge there (docs/controller.md, section 0.3).
    """
    from operator_controller.stability import (LagModel, fastest_onset_samples,
                                               pi_loop_spectral_radius)
    p = ControllerParameters()
    worst = LagModel(0.15, 0.03, 15.0, 1.0)
    n = fastest_onset_samples(worst, 0.1, 0.009, 3, p.onset_fraction)
    assert n >= 4
    kp, ki, _ = scheduled_design(p, n)
    assert pi_loop_spectral_radius(kp, ki, 0.1, 1 / 0.6, worst, 0.024, 3) < 1.0
    assert pi_loop_spectral_radius(kp, 4 * ki, 0.1, 1 / 0.6, worst, 0.024, 3) > 1.0
    assert pi_loop_spectral_radius(p.tracking_kp, p.tracking_ki, 0.1, 1 / 0.6, worst,
                                   0.024, 3) < 1.02
    # A pure integrator on a static plant: y_{k+1} = k x_k, so the pole is 1 - ki T k; one
    # extra sample late: z^2 - z + ki T k = 0.
    fast = LagModel(1e-4, 0.0, 1e4, 1.0)
    assert pi_loop_spectral_radius(0.0, 2.0, 0.1, 1.0, fast, 0.0, 0) == pytest.approx(0.8,
                                                                                      abs=0.01)
    assert pi_loop_spectral_radius(0.0, 2.0, 0.1, 1.0, fast, 0.0, 1) == pytest.approx(
        abs(np.roots([1.0, -1.0, 0.2])).max(), abs=0.01)



def test_a_start_far_below_the_reference_approaches_it_through_m():
    """Check that track() far from the reference starts M at the angle: no error at once.

    As after a grasp's release: 0 Pa at 0.3 rad, reference 3 rad. M then waits
    its delay before the error (and the integral) begins, as after a step;
    without M's start at the angle the whole Z(3 rad) - Z(0.3 rad) would be
    integrated from the first sample.
    """
    ctrl = OperatorLoopController(PARAMS)
    for _ in range(5):
        ctrl.update(1.0, 1.0)
    ctrl.track(0.0, 0.3, 3.0)
    held = ctrl.tracker.integral
    for _ in range(ctrl._model_delay):
        ctrl.update(0.3, 3.0)
        assert ctrl.tracker.integral == pytest.approx(held, abs=1e-9)
    ctrl.update(0.3, 3.0)
    assert ctrl.tracker.integral > held   # then M moves and the error begins


def _z_plant_step(ctrl, state, command_pa, e_factor, dead_zone_pa, lag=0.6):
    """One 10 Hz sample of a plant of the family: pressure lag, dead zone, static bend.

    The angle where Z(y) = (p - dead zone) / E factor: eq. (10) of the nominal model at
    p_dead + that effective pressure.
    """
    state['p'] += lag * (command_pa - state['p'])
    z_target = max(state['p'] - dead_zone_pa, 0.0) / e_factor
    state['y'] = float(angle_from_pressure_saturated(DEAD.dead_zone_pa + z_target, DEAD).value)
    return state['y']


def test_a_wrong_fit_costs_no_steady_state_error():
    """docs/controller.md section 0.9: at rest M expects Z(r), whatever the fit says.

    The bank's fit is replaced by a wrong one (slope 2.0, clipped to 1.5, dead zone
    3 kPa) on a plant with E x1.2 and a 2.5 kPa dead zone: F is off by tens of percent,
    and the integral still brings the angle to the reference. With M's gain the fit's
    own kappa (0.5) instead of F's inverse slope, M would expect 0.75 Z(r) at rest.
    """
    params = ControllerParameters()
    ctrl = OperatorLoopController(params)
    state = {'p': 0.0, 'y': 0.0}
    y = 0.0
    for _ in range(30):    # rest at reference 0
        y = _z_plant_step(ctrl, state, ctrl.update(y, 0.0), 1.2, 2500.0)
    real = None
    for k in range(80):
        y = _z_plant_step(ctrl, state, ctrl.update(y, 1.0), 1.2, 2500.0)
        if ctrl.bank_fit is not None and real is None:
            real = ctrl.bank_fit
            index = (30,) + real.index[1:]    # the dead zone 3000 Pa of the grid
            wrong = real.__class__(index, 0.5, 3000.0, real.lag_s, real.bending,
                                   real.delay_s, real.residual_pa2)
            ctrl.bank.best = lambda *args, **kwargs: wrong
    assert real is not None and ctrl.bank_fit.kappa == 0.5
    assert ctrl.bank.dead_zones_pa[30] == 3000.0
    assert ctrl.base_pa(ctrl.z_pa(1.0)) == pytest.approx(1.5 * ctrl.z_pa(1.0) + 1000.0)
    assert y == pytest.approx(1.0, abs=0.005)
    assert ctrl._bank_model.kappa == pytest.approx(1.0 / 1.5)


def test_the_bank_follows_a_new_camera_rate_but_not_a_burst():
    """A period measured off by > 5 % for 16 samples starts a bank at it; fewer do not."""
    ctrl = OperatorLoopController(ControllerParameters())
    bank = ctrl.bank
    for _ in range(15):          # a burst of queued angles: short periods for a while
        ctrl.set_sample_period(0.01)
        ctrl.update(0.0, 0.0)
    ctrl.set_sample_period(0.1)
    assert ctrl.bank is bank and bank.period_s == 0.1
    for k in range(16):          # a 30 Hz camera
        last = ctrl.last_command_pa
        ctrl.set_sample_period(1.0 / 30.0)
        assert (ctrl.bank is bank) == (k < 15)
        ctrl.update(0.0, 0.0)
    # The new record starts at rest under the command the plant was holding.
    assert ctrl.bank.period_s == pytest.approx(1.0 / 30.0) and ctrl.bank.rest_pa == last > 0.0
    assert ctrl.bank.samples == 1
