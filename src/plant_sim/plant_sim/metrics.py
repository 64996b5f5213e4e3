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

"""Step-response metrics of a sampled angle response (SI units).

Definitions (t = 0 is the time of the step; samples before t = 0 are ignored;
r is the step's reference, the last value if a reference array is given; the
response is taken along sign(r) so a negative step works the same way;
samples with a non-finite time, angle or reference, e.g. frames where an
estimator found no marker, are left out):

- dead_time_s: first time the angle exceeds 2 % of r (the paper's Fig. 12
  dead time from the dead zone). Linear interpolation between samples.
- rise_time_s: t(90 % of r) - t(10 % of r), each the first crossing,
  interpolated. NaN if 90 % is never reached.
- settling_time_s: the first time after which |angle - r| stays within
  band_fraction * |r| (default 2 %) until the end of the record; the entry
  into the band is interpolated between the last sample outside and the
  first inside. inf if the last sample is outside the band; 0 if never outside.
- overshoot_fraction: max(0, (max angle - r) / r).
- steady_state_error_rad: mean |r - angle| over the last 10 % of the record's
  duration (at least the last sample).
- iae_rad_s: integral of |r(t) - angle| dt, trapezoid rule (with a reference
  array, r(t) is that array).
- peak_pressure_pa: max of pressure_pa if given, else NaN.

With r = 0 the step metrics (dead, rise, settling time, overshoot) are NaN;
the error integrals are still computed.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import trapezoid


@dataclass(frozen=True)
class StepMetrics:
    """Step-response figures; see the module docstring for the definitions."""

    dead_time_s: float
    rise_time_s: float
    settling_time_s: float
    overshoot_fraction: float
    steady_state_error_rad: float
    iae_rad_s: float
    peak_pressure_pa: float


def _first_crossing(t, y, level):
    """First time y >= level, interpolated linearly; NaN if never."""
    above = np.nonzero(y >= level)[0]
    if above.size == 0:
        return math.nan
    i = int(above[0])
    if i == 0 or y[i] == y[i - 1]:
        return float(t[i])
    return float(t[i - 1] + (level - y[i - 1]) * (t[i] - t[i - 1]) / (y[i] - y[i - 1]))


def step_metrics(time_s, angle_rad, reference_rad, pressure_pa=None,
                 band_fraction: float = 0.02) -> StepMetrics:
    """Metrics of a step response sampled at time_s [s] (t = 0 is the step).

    angle_rad [rad] has one value per time; reference_rad [rad] is a number
    or an array like angle_rad; pressure_pa [Pa] optional, same length.
    Raises ValueError for mismatched lengths, an empty record after t = 0,
    non-increasing times or a band_fraction outside (0, 1).
    """
    t = np.asarray(time_s, dtype=float).ravel()
    y = np.asarray(angle_rad, dtype=float).ravel()
    r_all = np.broadcast_to(np.asarray(reference_rad, dtype=float), t.shape).ravel() \
        if np.ndim(reference_rad) == 0 else np.asarray(reference_rad, dtype=float).ravel()
    if not (y.shape == t.shape == r_all.shape):
        raise ValueError(f'time_s, angle_rad and reference_rad must have the same length, '
                         f'got {t.size}, {y.size}, {r_all.size}')
    if not 0.0 < band_fraction < 1.0:
        raise ValueError(f'band_fraction must be in (0, 1), got {band_fraction!r}')
    p = None
    if pressure_pa is not None:
        p = np.asarray(pressure_pa, dtype=float).ravel()
        if p.shape != t.shape:
            raise ValueError(f'pressure_pa must have the length of time_s ({t.size}), '
                             f'got {p.size}')
    keep = (t >= 0.0) & np.isfinite(t) & np.isfinite(y) & np.isfinite(r_all)
    t, y, r_all = t[keep], y[keep], r_all[keep]
    if t.size == 0:
        raise ValueError('no finite samples at t >= 0 (t = 0 is the step)')
    if np.any(np.diff(t) <= 0):
        raise ValueError('time_s must be strictly increasing')
    if p is not None:
        p = p[keep]
    error = np.abs(r_all - y)
    iae = float(trapezoid(error, t)) if t.size > 1 else 0.0
    t_end = t[-1]
    tail = t >= t_end - 0.1 * (t_end - t[0])
    sse = float(np.mean(error[tail]))
    peak = float(np.max(p)) if p is not None and p.size else math.nan

    r = float(r_all[-1])
    if r == 0.0 or not math.isfinite(r):
        return StepMetrics(math.nan, math.nan, math.nan, math.nan, sse, iae, peak)
    sign, size = math.copysign(1.0, r), abs(r)
    along = sign * y
    dead = _first_crossing(t, along, 0.02 * size)
    t10 = _first_crossing(t, along, 0.1 * size)
    t90 = _first_crossing(t, along, 0.9 * size)
    rise = t90 - t10 if math.isfinite(t90) else math.nan
    overshoot = max(0.0, (float(np.max(along)) - size) / size)
    band = band_fraction * size
    deviation = np.abs(along - size)
    outside = np.nonzero(deviation > band)[0]
    if outside.size == 0:
        settling = float(t[0])
    elif outside[-1] == t.size - 1:
        settling = math.inf
    else:
        i = int(outside[-1])
        d0, d1 = deviation[i], deviation[i + 1]
        frac = (d0 - band) / (d0 - d1) if d0 != d1 else 1.0
        settling = float(t[i] + frac * (t[i + 1] - t[i]))
    return StepMetrics(dead, rise, settling, overshoot, sse, iae, peak)


_COLUMNS = (
    ('dead_time_s', 'dead time [s]', '{:.3f}'),
    ('rise_time_s', 'rise 10-90 % [s]', '{:.3f}'),
    ('settling_time_s', 'settling 2 % [s]', '{:.3f}'),
    ('overshoot_fraction', 'overshoot [%]', None),
    ('steady_state_error_rad', 'steady-state error [rad]', '{:.4f}'),
    ('iae_rad_s', 'IAE [rad s]', '{:.4f}'),
    ('peak_pressure_pa', 'peak pressure [kPa]', None),
)


def _cell(name, fmt, value):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return '-'
    if math.isinf(value):
        return 'never'
    if name == 'overshoot_fraction':
        return f'{100.0 * value:.1f}'
    if name == 'peak_pressure_pa':
        return f'{value / 1e3:.2f}'
    return fmt.format(value)


def format_table(results: dict) -> str:
    """Markdown table, one row per {name: StepMetrics} entry, in the dict's order."""
    header = '| case | ' + ' | '.join(c[1] for c in _COLUMNS) + ' |'
    rule = '|---|' + '---:|' * len(_COLUMNS)
    lines = [header, rule]
    for name, metrics in results.items():
        cells = [_cell(key, fmt, getattr(metrics, key)) for key, _label, fmt in _COLUMNS]
        lines.append(f'| {name} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)
