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

"""The Z-domain model bank: it finds a plant of its class from the loop's record."""

import math

import numpy as np
import pytest

from operator_controller.model_bank import BankModel, ModelBank


def _record(period_s, commands, kappa, dead_zone_pa, lag_s, omega, zeta, delay_s, step_s=1e-4):
    """Z(y) received at each sample for the commands, by Euler integration on step_s.

    Independent of the bank's exact discretisation: the plant's pressure lags the
    command by lag_s, the dead zone clips it, a unit-gain second-order bending follows;
    the sample k receives kappa times the bending's output delay_s before t_k.
    """
    per = int(round(period_s / step_s))
    lag_steps = int(round(delay_s / step_s))
    p = x = v = 0.0
    trace = []
    for u in commands:
        for _ in range(per):
            trace.append(x)
            p += step_s * (u - p) / lag_s
            e = max(p - dead_zone_pa, 0.0)
            v += step_s * (omega * omega * (e - x) - 2.0 * zeta * omega * v)
            x += step_s * v
    received = []
    for k in range(len(commands)):
        i = k * per - lag_steps
        received.append(kappa * trace[i] if i >= 0 else 0.0)
    return received


@pytest.mark.parametrize('period_s', [0.1, 1.0 / 30.0])
def test_the_bank_finds_a_plant_of_its_class(period_s):
    # A staircase of commands: rest below the dead zone, then two levels above it.
    n = int(round(2.0 / period_s))
    commands = [1000.0] * n + [5000.0] * n + [8000.0] * n
    truth = dict(kappa=0.8, dead_zone_pa=1500.0, lag_s=0.06, omega=45.0, zeta=1.0, delay_s=0.2)
    z = _record(period_s, commands, **truth)
    rng = np.random.default_rng(3)
    bank = ModelBank(period_s)
    for u, zk in zip(commands, z):
        bank.add(u, zk + rng.normal(0.0, 25.0))
    fit = bank.best()
    assert fit.dead_zone_pa == pytest.approx(1500.0, abs=100.0)
    assert fit.kappa == pytest.approx(0.8, rel=0.01)
    assert fit.delay_s == pytest.approx(0.2, abs=0.03)
    # The static line it gives: s = alpha Z + dead zone at the top level.
    z_top = 0.8 * (8000.0 - 1500.0)
    assert fit.slope * z_top + fit.dead_zone_pa == pytest.approx(8000.0, rel=0.01)
    # The chosen model, run on the same commands, expects what was received.
    model = BankModel(bank, fit)
    worst = 0.0
    for k, u in enumerate(commands):
        if k > 0:
            model.advance()
            worst = max(worst, abs(model.expected_pa() - z[k]))
        model.send(u)
    assert worst < 0.03 * max(z)


def test_a_delay_window_restricts_the_fit():
    period_s = 0.1
    commands = [0.0] * 10 + [5000.0] * 30
    z = _record(period_s, commands, 1.0, 1000.0, 0.035, 100.0, 1.0, 0.3)
    bank = ModelBank(period_s)
    for u, zk in zip(commands, z):
        bank.add(u, zk)
    assert bank.best().delay_s == pytest.approx(0.3, abs=0.03)
    # A window that excludes the true delay fits worse and inside it.
    narrow = bank.best(0.0, 0.1)
    assert narrow.delay_s <= 0.1 + 1e-9 and narrow.residual_pa2 > bank.best().residual_pa2


def test_no_fit_before_two_samples_and_bad_period():
    bank = ModelBank(0.1)
    assert bank.best() is None
    bank.add(3000.0, 0.0)
    assert bank.best() is None
    with pytest.raises(ValueError):
        ModelBank(0.0)
    with pytest.raises(ValueError):
        ModelBank(math.nan)


def _irregular_record(times_s, commands, kappa, dead_zone_pa, lag_s, delay_s, step_s=1e-4):
    """Z(y) at each arrival time for commands applied at those times (no bending)."""
    p = 0.0
    trace = [(0.0, 0.0)]
    t = 0.0
    for k, u in enumerate(commands):
        end = times_s[k + 1] if k + 1 < len(times_s) else times_s[k] + 0.1
        while t < end:
            p += step_s * (u - p) / lag_s
            t += step_s
            trace.append((t, kappa * max(p - dead_zone_pa, 0.0)))
    ts = np.array([a for a, _ in trace])
    zs = np.array([b for _, b in trace])
    return [float(np.interp(tk - delay_s, ts, zs, left=0.0)) for tk in times_s]


def test_a_stall_and_a_burst_advance_the_models_and_are_not_fitted():
    """Samples off the period (0.6 s stalls at the steps, 4 queued angles at once) keep the fit."""
    period_s = 0.1
    times, t = [], 0.0
    for k in range(80):
        times.append(t)
        t += 0.6 if k in (10, 50) else (0.001 if 11 <= k < 15 else period_s)
    commands = [1000.0] * 10 + [6000.0] * 40 + [9000.0] * 30
    truth = dict(kappa=0.9, dead_zone_pa=2000.0, lag_s=0.06, delay_s=0.2)
    z = _irregular_record(times, commands, **truth)
    timed, untimed = ModelBank(period_s), ModelBank(period_s)
    for k, (u, zk) in enumerate(zip(commands, z)):
        timed.add(u, zk, None if k == 0 else times[k] - times[k - 1])
        untimed.add(u, zk)
    assert not timed.regular(0.6) and not timed.regular(0.001) and timed.regular(0.12)
    fit, bad = timed.best(), untimed.best()
    assert fit.kappa == pytest.approx(0.9, rel=0.01)
    assert fit.dead_zone_pa == pytest.approx(2000.0, abs=100.0)
    # The same record taken as regular misfits.
    assert fit.residual_pa2 < 0.1 * bad.residual_pa2
