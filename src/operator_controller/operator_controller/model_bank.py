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

"""A bank of plant models in the Z domain, fitted to the loop's own record (no rclpy).

The plant C sees (docs/controller.md section 0.1) is, for a true plant of the
declared family,

    Z(y)(t) = kappa * Bend( max(Lag(u)(t - T) - p_dz, 0) ),     kappa = 1 / alpha,

u the absolute pressure command [Pa], Lag a first-order lag (the regulator),
p_dz the dead zone [Pa], Bend a unit-gain second-order lag (the bending), T the
whole delay from a command to the angle the loop receives (latency, tube,
camera, extra late samples) [s]. The bank holds every model of a grid over
(p_dz, lag, bending) with the delay on a fine grid, simulates each on the
commands actually sent, and fits kappa per model by least squares against the
received Z(y); the model with the smallest residual is the fit. The grid
covers the declared uncertainty set with margin; it is a model class, not the
simulator's constants (none of which it reads).

Semantics of `add(command_pa, z_pa, elapsed_s)`: the command of the previous
sample was held for elapsed_s (one period when None), z_pa is Z of the angle
received at this sample, command_pa the command sent at it. The fit uses
every sample since the bank was made. A bank starts with every model at rest
under `rest_pa` (0 Pa for a loop from its reset; the applied pressure for a loop
that starts from a held command, OperatorLoopController.track).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

#: Grid of the bank (module doc). Lags and bendings span the declared set
#: (plant_sim.uncertainty: 20-150 ms, 15-300 rad/s, damping 0.4-1.0): its corners and
#: one bending between (a grid of 5 x 3 bendings and every 10 ms of delay passed the same
#: 65 of tuning plants 25-96 at 4.6 times the cost; docs/controller.md section 0.9).
LAGS_S = (0.02, 0.035, 0.06, 0.1, 0.15)
BENDING_RAD_S = (15.0, 45.0, 300.0)
DAMPINGS = (0.4, 1.0)
DEAD_ZONES_PA = tuple(float(p) for p in range(0, 4401, 100))
MAX_DELAY_S = 0.45
#: The delays of the bank are every this many internal steps.
DELAY_STRIDE = 2
#: The bank's internal step is the period divided into steps of about this [s].
FINE_STEP_S = 0.01
#: The fitted slope alpha is used within these bounds (the set's E x0.6-1.4 with margin).
SLOPE_BOUNDS = (0.55, 1.5)
#: A rest at reference 0 over which Z(y) moved by at least this [Pa] (about 0.16 rad
#: nominal: the plant bent and was wound back) identifies it before the first step: the fit
#: takes over at that step.
BENT_AT_REST_PA = 800.0
#: A model of the grid forgets its input within this time [s] (lag <= 0.15 s, bending
#: >= 15 rad/s with damping >= 0.4: e^-6t; delay <= 0.45 s), so a BankModel made from the
#: last MEMORY_S of commands, at rest under the first of them, is the one run from the start.
MEMORY_S = 3.0


@dataclass(frozen=True)
class BankFit:
    """The best model: gain kappa = 1/alpha, dead zone [Pa], lag [s], bending, delay [s]."""

    index: tuple
    kappa: float
    dead_zone_pa: float
    lag_s: float
    bending: tuple
    delay_s: float
    residual_pa2: float

    @property
    def slope(self) -> float:
        """Return alpha = 1 / kappa: the static line s = alpha Z + (dead zone - p_dead)."""
        return 1.0 / self.kappa


def _step(pressure, x0, x1, u, a_lag, dead_zone_pa, m, n):
    """One internal step of the model class: lag, dead zone, bending (arrays or scalars).

    Returns the new (pressure, bending output, its rate); m = (m00, m01, m10, m11) and
    n = (n0, n1) the bending's exact step (_bending_matrices).
    """
    pressure = a_lag * pressure + (1.0 - a_lag) * u
    effective = np.maximum(pressure - dead_zone_pa, 0.0)
    return (pressure, m[0] * x0 + m[1] * x1 + n[0] * effective,
            m[2] * x0 + m[3] * x1 + n[1] * effective)


def _bending_matrices(dt_s: float):
    a_list, b_list, labels = [], [], []
    for w in BENDING_RAD_S:
        for zeta in DAMPINGS:
            m = np.zeros((3, 3))
            m[:2, :2] = [[0.0, 1.0], [-w * w, -2.0 * zeta * w]]
            m[:2, 2] = [0.0, w * w]
            e = expm(m * dt_s)
            a_list.append(e[:2, :2])
            b_list.append(e[:2, 2])
            labels.append((w, zeta))
    return np.stack(a_list), np.stack(b_list), labels


class ModelBank:
    """Every model of the grid simulated on the sent commands, kappa fitted per model."""

    def __init__(self, period_s: float, rest_pa: float = 0.0):
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ValueError(f'period_s must be > 0, got {period_s!r} s')
        if not math.isfinite(rest_pa):
            raise ValueError(f'rest_pa must be finite, got {rest_pa!r} Pa')
        self.period_s = float(period_s)
        self.rest_pa = float(rest_pa)
        self.fine = max(1, int(round(period_s / FINE_STEP_S)))
        self.dt_s = period_s / self.fine
        self.lags_s = np.array(LAGS_S)
        self.dead_zones_pa = np.array(DEAD_ZONES_PA)
        self._a_lag = np.exp(-self.dt_s / self.lags_s)
        self._ab, self._bb, self.bendings = _bending_matrices(self.dt_s)
        self.stride = DELAY_STRIDE
        self.delay_step_s = self.dt_s * self.stride
        self.delays = int(round(MAX_DELAY_S / self.delay_step_s)) + 1
        shape = (len(DEAD_ZONES_PA), len(LAGS_S), len(self.bendings))
        # Grid axes: dead zone x lag x bending; the lag's pressure is shared by dead zones
        # and bendings, every array broadcasts to `shape`.
        self._pressure = np.full((1, len(LAGS_S), 1), self.rest_pa)
        self._a_grid = self._a_lag[None, :, None]
        self._dz_grid = self.dead_zones_pa[:, None, None]
        rest = np.maximum(self.rest_pa - self._dz_grid, 0.0)
        self._x0 = np.broadcast_to(rest, shape).copy()   # bending output (unit kappa) [Pa]
        self._x1 = np.zeros(shape)   # its rate [Pa/s]
        # The bending's 2x2 step, one entry per model's bending (broadcast over the grid).
        self._m = [self._ab[:, i, j][None, None, :] for i in (0, 1) for j in (0, 1)]
        self._n = [self._bb[:, i][None, None, :] for i in (0, 1)]
        # Ring of the outputs, written twice (at pos and pos + size) so that the newest
        # `delays` entries, at `stride`, are always one contiguous slice.
        self._size = (self.delays - 1) * self.stride + 1
        self._ring = np.repeat(self._x0[..., None], 2 * self._size, axis=-1)
        self._pos = 0
        self._shh = np.zeros(shape + (self.delays,))
        self._shz = np.zeros_like(self._shh)
        self._szz = 0.0
        self._pending_pa = self.rest_pa
        self._max_steps = int(math.ceil(MEMORY_S / self.dt_s))
        self.samples = 0

    def responses(self) -> np.ndarray:
        """Return h of every model at delays 0, stride, ... internal steps before now [Pa]."""
        end = self._pos + self._size
        return self._ring[..., self._pos:end][..., ::-1][..., ::self.stride]

    def steps(self, elapsed_s: float = None) -> int:
        """Return the internal steps in elapsed_s [s] (None: one period), MEMORY_S at most."""
        if elapsed_s is None:
            return self.fine
        elapsed = float(elapsed_s)
        if not math.isfinite(elapsed) or elapsed <= 0.0:
            return 0
        return min(int(round(elapsed / self.dt_s)), self._max_steps)

    def regular(self, elapsed_s: float = None) -> bool:
        """Tell whether a sample came one period (within half of one) after the previous."""
        return elapsed_s is None or (
            math.isfinite(elapsed_s) and abs(elapsed_s - self.period_s) <= 0.5 * self.period_s)

    def add(self, command_pa: float, z_pa: float, elapsed_s: float = None) -> None:
        """Add one sample: the previous command held for elapsed_s, this Z(y), command_pa.

        elapsed_s [s] (None: one period); this sample's received Z(y) is fitted, then
        command_pa is sent (module doc).

        A sample that came irregularly (a stall, or a burst of queued angles handled back
        to back: elapsed_s off the period by more than half of it) advances the models by
        the time that passed and is not fitted: the age of its angle is not known.
        """
        z = float(z_pa)
        if self.samples > 0:
            self._simulate(self._pending_pa, self.steps(elapsed_s))
            if self.regular(elapsed_s):
                h = self.responses()
                self._shh += h * h
                self._shz += h * z
                self._szz += z * z
        self._pending_pa = float(command_pa)
        self.samples += 1

    def _simulate(self, u: float, steps: int) -> None:
        for _ in range(steps):
            self._pressure, self._x0, self._x1 = _step(
                self._pressure, self._x0, self._x1, u, self._a_grid, self._dz_grid, self._m,
                self._n)
            self._ring[..., self._pos] = self._x0
            self._ring[..., self._pos + self._size] = self._x0
            self._pos = (self._pos + 1) % self._size

    def best(self, min_delay_s: float = 0.0, max_delay_s: float = None) -> BankFit:
        """Return the model of smallest residual, delay in [min, max] [s] (None: no fit)."""
        if self.samples < 2:
            return None
        kappa = self._shz / np.maximum(self._shh, 1e-9)
        residual = np.where(kappa > 0.0, self._szz - kappa * self._shz, np.inf)
        lo = max(0, int(round(min_delay_s / self.delay_step_s)))
        hi = self.delays if max_delay_s is None else min(
            self.delays, int(round(max_delay_s / self.delay_step_s)) + 1)
        if hi <= lo:
            return None
        window = residual[..., lo:hi]
        i = np.unravel_index(int(np.argmin(window)), window.shape)
        if not math.isfinite(float(window[i])):
            return None
        index = (int(i[0]), int(i[1]), int(i[2]), int(i[3]) + lo)
        return BankFit(index, float(kappa[index]), float(self.dead_zones_pa[index[0]]),
                       float(self.lags_s[index[1]]), self.bendings[index[2]],
                       index[3] * self.delay_step_s, float(window[i]))


class BankModel:
    """One model of a bank, simulated on its own command history (the expected Z(y)).

    It starts at rest under rest_pa (the bank's own rest when None).
    """

    def __init__(self, bank: ModelBank, fit: BankFit, rest_pa: float = None):
        k, lag, bend, delay = fit.index
        self.kappa = fit.kappa
        self._dead_zone = float(bank.dead_zones_pa[k])
        self._a = float(bank._a_lag[lag])
        self._m = [float(bank._ab[bend, i, j]) for i in (0, 1) for j in (0, 1)]
        self._n = [float(bank._bb[bend, i]) for i in (0, 1)]
        self._steps = bank.steps
        rest_pa = bank.rest_pa if rest_pa is None else float(rest_pa)
        self._pending_pa = self._pressure = rest_pa
        self._x0, self._x1 = max(rest_pa - self._dead_zone, 0.0), 0.0
        # The bending's output over the fit's delay: the oldest is what the loop receives.
        self._hist = deque([self._x0] * (delay * bank.stride + 1), maxlen=delay * bank.stride + 1)

    def advance(self, elapsed_s: float = None) -> None:
        """Hold the command sent last for elapsed_s [s] (None: one period)."""
        for _ in range(self._steps(elapsed_s)):
            self._pressure, self._x0, self._x1 = _step(
                self._pressure, self._x0, self._x1, self._pending_pa, self._a,
                self._dead_zone, self._m, self._n)
            self._hist.append(float(self._x0))

    def send(self, command_pa: float) -> None:
        """Send the command of this sample, held from now on [Pa]."""
        self._pending_pa = float(command_pa)

    def expected_pa(self) -> float:
        """Return kappa h at this sample [Pa]: the Z(y) the model expects now."""
        return self.kappa * self._hist[0]
