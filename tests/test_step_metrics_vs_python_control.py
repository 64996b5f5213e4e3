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

"""plant_sim.metrics.step_metrics against python-control's step_info on the same samples.

python-control (`import control`, pinned in requirements.txt) has no rosdep
key, so this comparison lives at workspace level and out of every package
manifest.

How the two definitions differ (and what the test allows for it):

- Crossing times. step_info takes the sample time of the first sample at or
  beyond a level (10 %, 90 %) and of the first sample of the final in-band
  stretch; plant_sim interpolates linearly between the two samples around the
  crossing. So every crossing of plant_sim lies in (t[i-1], t[i]] where
  step_info reports t[i]: settling (and the dead time) differ by
  0 <= step_info - plant_sim < one sample period, the rise time (a difference
  of two crossings) by less than one sample period either way.
- What "settled" is measured against. step_info measures the band
  (SettlingTimeThreshold, relative: |y / y_final - 1| >= 0.02 is outside) and
  the rise limits (RiseTimeLimits = (0.1, 0.9)) against `final_output`, and
  without it against the LAST SAMPLE of the record; plant_sim measures them
  against the reference r (band_fraction * |r|, default 2 %). With
  final_output = r the definitions agree; without it, a response with a
  steady-state error "settles" in step_info and never in plant_sim (tested
  below). The band edge itself is outside in step_info (>=) and inside in
  plant_sim (<=), which matters only for a sample exactly on the edge.
- Unsettled at the end: step_info gives NaN, plant_sim inf.
- Overshoot: step_info in percent of the final value, plant_sim as a
  fraction of r; from the same maximum sample, so equal to rounding (tolerance
  1e-9 percentage points).
- Peak: step_info's Peak is max |y|; plant_sim has no peak field, but its
  overshoot gives the peak r (1 + overshoot) when there is one.
- Steady state: step_info's SteadyStateValue is final_output, else the last
  sample; plant_sim reports steady_state_error_rad = mean |r - y| over the last
  10 % of the record's duration. On a record that has settled they agree to
  the residual transient (tolerance 1e-3 |r|).
- Dead time (plant_sim only, first crossing of 2 % of r) is the crossing of
  step_info's rise-time logic with RiseTimeLimits = (-1, 0.02) (the lower
  limit one that t = 0 always passes).

The steps here go from 0 to r with |r| >= 1 rad, so that a band of "2 % of
the step" and "2 % of the step, at least 0.02 rad" are the same band.
"""

import math

import numpy as np
import pytest

from actuator_model import TABLE1
from plant_sim.dynamics import PlantParameters, PlantSimulator
from plant_sim.metrics import step_metrics

DURATION_S = 10.0
FINE_STEP_S = 0.0005  # grid of the reference simulation; every sample time and delay is on it


@pytest.fixture(scope='module')
def control():
    """Return python-control, imported when a test here runs (2.5 s: not at collection)."""
    return pytest.importorskip('control', reason='python-control (requirements.txt) is needed')


def first_order(control, tau_s):
    return control.tf([1.0], [tau_s, 1.0])


def second_order(control, omega_rad_s, zeta):
    return control.tf([omega_rad_s**2], [1.0, 2.0 * zeta * omega_rad_s, omega_rad_s**2])


#: name -> (builder, its arguments, dead time [s]); built with python-control in the test.
SYSTEMS = {
    'first order tau 0.5 s': (first_order, (0.5,), 0.0),
    'first order tau 0.37 s, dead time 0.235 s': (first_order, (0.37,), 0.235),
    'second order zeta 0.3 (underdamped)': (second_order, (4.0, 0.3), 0.0),
    'second order zeta 0.6, dead time 0.4125 s': (second_order, (6.0, 0.6), 0.4125),
    'second order zeta 2 (overdamped)': (second_order, (4.0, 2.0), 0.0),
    'second order zeta 1.5, dead time 0.1 s': (second_order, (5.0, 1.5), 0.1),
}


def fine_step_response(control, system):
    """Return the unit step response of system on the fine grid, 0 .. DURATION_S."""
    fine_t = np.arange(0.0, DURATION_S + FINE_STEP_S / 2, FINE_STEP_S)
    return control.step_response(system, T=fine_t).outputs


@pytest.fixture(scope='module')
def fine_responses(control):
    """Return name -> (fine unit step response, dead time [s]) for SYSTEMS, computed once.

    Each of the 24 cases samples one of 6 responses; simulating each once instead
    of per case took the module from 7.6 s to 3.6 s (2.6 s of it importing python-control).
    """
    responses = {}
    for name, (build, args, dead_time_s) in SYSTEMS.items():
        responses[name] = (fine_step_response(control, build(control, *args)), dead_time_s)
    return responses


def sampled_step(fine_y, dead_time_s, gain, period_s):
    """Sample t_k = k * period of gain * (the fine unit step response fine_y, delayed)."""
    t = np.arange(0.0, DURATION_S + period_s / 2, period_s)
    index = np.round((t - dead_time_s) / FINE_STEP_S).astype(int)
    y = np.where(index >= 0, fine_y[np.clip(index, 0, None)], 0.0)
    return t, gain * y


def compare(control, t, y, reference, period_s):
    ours = step_metrics(t, y, reference)
    theirs = control.step_info(y, T=t, yfinal=reference)
    # Lower limit -100 %: every sample (noise included) is past it, so the "rise
    # time" is the time of the first sample at 2 % of r counted from t[0] = 0.
    dead = control.step_info(y, T=t, yfinal=reference, RiseTimeLimits=(-1.0, 0.02))['RiseTime']
    return ours, theirs, dead


def check_agreement(ours, theirs, dead, reference, period_s):
    assert abs(ours.rise_time_s - theirs['RiseTime']) < period_s
    assert 0.0 <= theirs['SettlingTime'] - ours.settling_time_s < period_s
    assert 0.0 <= dead - ours.dead_time_s < period_s
    assert 100.0 * ours.overshoot_fraction == pytest.approx(theirs['Overshoot'], abs=1e-9)
    if ours.overshoot_fraction > 0.0:
        assert abs(reference) * (1.0 + ours.overshoot_fraction) == pytest.approx(
            theirs['Peak'], rel=1e-12)
    assert theirs['SteadyStateValue'] == reference


@pytest.mark.parametrize('period_s', [0.1, 0.01], ids=['10Hz', '100Hz'])
@pytest.mark.parametrize('gain', [3.0, -1.5], ids=['up 3 rad', 'down -1.5 rad'])
@pytest.mark.parametrize('name', list(SYSTEMS))
def test_step_metrics_agree_with_step_info_within_one_sample(control, fine_responses, name, gain,
                                                            period_s):
    fine_y, dead_time_s = fine_responses[name]
    t, y = sampled_step(fine_y, dead_time_s, gain, period_s)
    ours, theirs, dead = compare(control, t, y, gain, period_s)
    check_agreement(ours, theirs, dead, gain, period_s)
    # Steady state: python-control's last sample against plant_sim's tail mean error.
    last = control.step_info(y, T=t)['SteadyStateValue']
    assert last == y[-1]
    assert abs(abs(gain - last) - ours.steady_state_error_rad) < 1e-3 * abs(gain)


@pytest.mark.parametrize('period_s', [0.1, 0.01], ids=['10Hz', '100Hz'])
def test_step_metrics_agree_with_step_info_on_the_simulated_plant(control, period_s):
    # The project's own plant: tube delay, regulator lag, 2 kPa dead zone, bending
    # dynamics, a little seeded measurement noise (0.2 % of r, well inside the band).
    actuator = TABLE1.replace(dead_zone_pa=2000.0)
    plant = PlantSimulator(PlantParameters(actuator=actuator, damping_ratio=0.25,
                                           noise_std_rad=0.006, seed=5))
    command_pa = 12000.0
    reference = plant.static_angle_rad(command_pa)
    plant.set_command(command_pa)
    t = np.arange(0.0, 4.0 + period_s / 2, period_s)
    y = []
    for t_k in t:
        plant.advance(t_k - plant.time_s)
        y.append(plant.measure_angle_rad())
    y = np.array(y)
    ours, theirs, dead = compare(control, t, y, reference, period_s)
    assert ours.overshoot_fraction > 0.05 and ours.dead_time_s > 0.0  # a non-trivial case
    check_agreement(ours, theirs, dead, reference, period_s)


def test_settling_is_measured_against_the_reference_not_the_last_sample(control):
    # A response that ends 3 % short of the reference (a steady-state error).
    t, y = sampled_step(fine_step_response(control, first_order(control, 0.5)), 0.0,
                        0.97 * 3.0, 0.1)
    ours = step_metrics(t, y, 3.0)
    assert math.isinf(ours.settling_time_s)  # never within 2 % of r
    assert math.isnan(control.step_info(y, T=t, yfinal=3.0)['SettlingTime'])
    # Without final_output step_info measures against the last sample: "settled".
    against_last = control.step_info(y, T=t)
    assert against_last['SettlingTime'] == pytest.approx(0.5 * math.log(50.0), abs=0.1)
    assert against_last['SteadyStateValue'] == y[-1]
