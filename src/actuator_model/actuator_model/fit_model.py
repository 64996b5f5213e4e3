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

"""Identify E and the dead zone p_dead of eq. (10) from measured (pressure, angle) pairs.

Least squares (scipy.optimize.least_squares) on the angle residual
theta_meas - theta(p; E, p_dead), the geometry kept from a base parameter set
(Table 1 by default). Standard errors come from the Jacobian at the solution:
cov = s^2 (J^T J)^-1 with s^2 = sum(residual^2) / (N - k).

The Jacobian is analytic (from d theta / d p_eff of eq. 10), not a finite
difference: a relative difference step vanishes with the parameter, so at the
bound p_dead = 0 (where about half of all noisy fits of a true dead zone of 0
end) the dead-zone column would be exactly zero and the fit refused as
"singular".

The model used while fitting is the saturating eq. (10): a measured pressure
above p_dead + p_crit is predicted as theta_crit (the count of such points is
reported; many of them mean the closed form does not describe the data).

Command line: `fit_model data.csv --out fitted.yaml` (see --help).
"""

import argparse
import csv
import math
import sys
from dataclasses import dataclass

import numpy as np

from .bellows import (angle_from_pressure_saturated, coefficients, critical_pressure_pa,
                      max_command_pressure_pa)
from .parameters import TABLE1, ActuatorParameters

PRESSURE_COLUMN = 'pressure_pa'
ANGLE_COLUMN = 'angle_rad'

# The optimiser works in MPa and kPa so that both unknowns are of order 1.
_E_UNIT_PA = 1e6
_DEAD_UNIT_PA = 1e3


@dataclass(frozen=True)
class FitResult:
    """Fitted parameters, their standard errors [Pa] and the fit quality."""

    params: ActuatorParameters
    youngs_modulus_pa: float
    dead_zone_pa: float
    youngs_modulus_std_pa: float
    dead_zone_std_pa: float
    correlation: float
    residual_rms_rad: float
    n_points: int
    n_beyond_range: int
    fitted_dead_zone: bool
    message: str

    def summary(self) -> str:
        lines = [
            f'points: {self.n_points} (beyond the model range p_dead + p_crit: '
            f'{self.n_beyond_range})',
            f'youngs_modulus_pa = {self.youngs_modulus_pa:.6g} +/- '
            f'{self.youngs_modulus_std_pa:.3g} Pa (1 sigma)',
        ]
        if self.fitted_dead_zone:
            lines.append(f'dead_zone_pa      = {self.dead_zone_pa:.6g} +/- '
                         f'{self.dead_zone_std_pa:.3g} Pa (1 sigma)')
            lines.append(f'correlation(E, p_dead) = {self.correlation:+.3f}')
        else:
            lines.append(f'dead_zone_pa      = {self.dead_zone_pa:.6g} Pa (held fixed)')
        lines.append(f'residual RMS = {self.residual_rms_rad:.4g} rad')
        lines.append(f'p_crit = {critical_pressure_pa(self.params):.6g} Pa above the dead zone, '
                     f'valid commands up to {max_command_pressure_pa(self.params):.6g} Pa')
        return '\n'.join(lines)

    def to_dict(self) -> dict:
        """Fit statistics as plain numbers (the 'fit' section of the YAML output)."""
        return {
            'youngs_modulus_pa': self.youngs_modulus_pa,
            'youngs_modulus_std_pa': self.youngs_modulus_std_pa,
            'dead_zone_pa': self.dead_zone_pa,
            'dead_zone_std_pa': self.dead_zone_std_pa,
            'dead_zone_fitted': self.fitted_dead_zone,
            'correlation': None if math.isnan(self.correlation) else self.correlation,
            'residual_rms_rad': self.residual_rms_rad,
            'n_points': self.n_points,
            'n_beyond_range': self.n_beyond_range,
        }


def _check_data(pressure_pa, angle_rad):
    p = np.asarray(pressure_pa, dtype=float).ravel()
    theta = np.asarray(angle_rad, dtype=float).ravel()
    if p.shape != theta.shape:
        raise ValueError(f'pressure and angle need the same length, got {p.size} and {theta.size}')
    for name, values, unit in ((PRESSURE_COLUMN, p, 'Pa'), (ANGLE_COLUMN, theta, 'rad')):
        bad = ~np.isfinite(values)
        if np.any(bad):
            index = int(np.flatnonzero(bad)[0])
            raise ValueError(f'{name}[{index}] is not finite: {values[index]!r} {unit}')
    if np.any(p < 0.0):
        index = int(np.flatnonzero(p < 0.0)[0])
        raise ValueError(f'{PRESSURE_COLUMN}[{index}] = {p[index]!r} Pa is negative; '
                         'the model covers positive pressure only')
    return p, theta


def _model_jacobian(p, params: ActuatorParameters):
    """Slopes d theta / d E [rad/Pa] and d theta / d p_dead [rad/Pa] of the saturating eq. (10).

    theta depends on E only through C3 p_eff (C3 ~ 1/E, eq. 13), so
    d theta / d E = -(p_eff / E) d theta / d p_eff, and
    d theta / d p_dead = -d theta / d p_eff, with
    d theta / d p_eff = n C3 / sqrt(C2^2 - 4 C1 C3 p_eff) (eq. 10 differentiated).
    Both are 0 inside the dead zone (p <= p_dead) and in the saturated part
    (p_eff >= p_crit, where theta = theta_crit does not depend on E or p_dead).
    """
    c1, c2, c3 = coefficients(params)
    p_eff = p - params.dead_zone_pa
    inside = (p_eff > 0.0) & (p_eff < critical_pressure_pa(params))
    slope = np.zeros_like(p)
    slope[inside] = params.n_bellows * c3 / np.sqrt(c2**2 - 4.0 * c1 * c3 * p_eff[inside])
    d_e = np.where(inside, -p_eff / params.youngs_modulus_pa * slope, 0.0)
    return d_e, -slope


def fit_parameters(pressure_pa, angle_rad, base: ActuatorParameters = TABLE1,
                   fit_dead_zone: bool = True) -> FitResult:
    """Least-squares E [Pa] and p_dead [Pa] of eq. (10) for measured pressure [Pa] -> angle [rad].

    With fit_dead_zone=False, p_dead stays at base.dead_zone_pa and only E is
    fitted. Raises ValueError for bad data (non-finite, negative pressure, too
    few points) or when the data cannot determine the parameters.
    """
    from scipy.optimize import least_squares  # loaded on first use, not on package import
    p, theta = _check_data(pressure_pa, angle_rad)
    k = 2 if fit_dead_zone else 1
    if p.size < k + 2:
        raise ValueError(f'need at least {k + 2} points to fit {k} parameter(s), got {p.size}')
    if np.ptp(p) <= 0.0:
        raise ValueError('all pressures are equal; the fit needs a range of pressures')

    def params_of(x):
        dead = x[1] * _DEAD_UNIT_PA if fit_dead_zone else base.dead_zone_pa
        return base.replace(youngs_modulus_pa=x[0] * _E_UNIT_PA, dead_zone_pa=dead)

    def residual(x):
        return angle_from_pressure_saturated(p, params_of(x)).value - theta

    def jacobian(x):
        d_e, d_dead = _model_jacobian(p, params_of(x))
        columns = [d_e * _E_UNIT_PA] + ([d_dead * _DEAD_UNIT_PA] if fit_dead_zone else [])
        return np.column_stack(columns)

    p_max = float(np.max(p))
    lower = [1e-6] + ([0.0] if fit_dead_zone else [])
    upper = [np.inf] + ([p_max / _DEAD_UNIT_PA] if fit_dead_zone else [])
    # The dead zone makes the cost piecewise smooth: start from a few dead zones
    # and keep the best local solution.
    starts_dead = np.linspace(0.0, 0.6, 4) * p_max / _DEAD_UNIT_PA if fit_dead_zone else [None]
    best = None
    for dead0 in starts_dead:
        x0 = [base.youngs_modulus_pa / _E_UNIT_PA] + ([dead0] if fit_dead_zone else [])
        solution = least_squares(residual, x0, jac=jacobian, bounds=(lower, upper),
                                 method='trf', x_scale='jac', xtol=1e-12, ftol=1e-12,
                                 gtol=1e-12, max_nfev=2000)
        if best is None or solution.cost < best.cost:
            best = solution
    result_params = params_of(best.x)
    res = best.fun
    dof = p.size - k
    s2 = float(res @ res) / dof
    jac = np.atleast_2d(best.jac)
    jtj = jac.T @ jac
    if np.linalg.matrix_rank(jtj) < k:
        raise ValueError('the data do not determine the parameters (singular Jacobian): '
                         'are all points inside the dead zone or beyond the model range?')
    cov = s2 * np.linalg.inv(jtj)
    scale = np.array([_E_UNIT_PA, _DEAD_UNIT_PA][:k])
    cov_si = cov * np.outer(scale, scale)
    std = np.sqrt(np.diag(cov_si))
    correlation = float(cov_si[0, 1] / (std[0] * std[1])) if k == 2 and std.all() else math.nan
    beyond = int(np.count_nonzero(p > max_command_pressure_pa(result_params)))
    return FitResult(
        params=result_params,
        youngs_modulus_pa=result_params.youngs_modulus_pa,
        dead_zone_pa=result_params.dead_zone_pa,
        youngs_modulus_std_pa=float(std[0]),
        dead_zone_std_pa=float(std[1]) if k == 2 else 0.0,
        correlation=correlation,
        residual_rms_rad=float(np.sqrt(np.mean(res**2))),
        n_points=int(p.size),
        n_beyond_range=beyond,
        fitted_dead_zone=fit_dead_zone,
        message=str(best.message),
    )


def read_csv(path):
    """Read the columns pressure_pa [Pa] and angle_rad [rad] of a CSV file.

    A header row is required; other columns are ignored; lines starting with # are comments.
    """
    with open(path, encoding='utf-8', newline='') as stream:
        rows = [line for line in stream if line.strip() and not line.lstrip().startswith('#')]
    reader = csv.DictReader(rows)
    columns = [name.strip() for name in (reader.fieldnames or [])]
    missing = [c for c in (PRESSURE_COLUMN, ANGLE_COLUMN) if c not in columns]
    if missing:
        raise ValueError(f'{path}: missing column(s) {", ".join(missing)}; the CSV needs a '
                         f'header row with {PRESSURE_COLUMN} (Pa) and {ANGLE_COLUMN} (rad), '
                         f'found: {", ".join(columns) or "no header"}')
    reader.fieldnames = columns
    pressure, angle = [], []
    for line_no, row in enumerate(reader, start=2):
        try:
            pressure.append(float(row[PRESSURE_COLUMN]))
            angle.append(float(row[ANGLE_COLUMN]))
        except (TypeError, ValueError):
            raise ValueError(f'{path}: data row {line_no - 1} is not numeric: '
                             f'{PRESSURE_COLUMN}={row.get(PRESSURE_COLUMN)!r}, '
                             f'{ANGLE_COLUMN}={row.get(ANGLE_COLUMN)!r}') from None
    return np.array(pressure), np.array(angle)


def fit_csv(path, base: ActuatorParameters = TABLE1, fit_dead_zone: bool = True) -> FitResult:
    """fit_parameters on the columns pressure_pa, angle_rad of a CSV file."""
    pressure, angle = read_csv(path)
    return fit_parameters(pressure, angle, base=base, fit_dead_zone=fit_dead_zone)


def _parser():
    parser = argparse.ArgumentParser(
        prog='fit_model',
        description='Fit Young\'s modulus E and the dead zone p_dead of the bellows model,\n'
                    'eq. (10), to measured (pressure, angle) pairs by least squares; print\n'
                    'the values with their 1-sigma uncertainty and the residual RMS, and\n'
                    'write a parameter YAML loadable by ActuatorParameters.from_yaml.',
        epilog=f'The CSV needs a header row with the columns {PRESSURE_COLUMN} (pressure in\n'
               f'Pa, >= 0) and {ANGLE_COLUMN} (bending angle in rad); other columns are\n'
               'ignored, lines starting with # are comments. Example:\n'
               f'  {PRESSURE_COLUMN},{ANGLE_COLUMN}\n  0,0.0\n  5000,0.8\n  10000,2.1',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('csv', help=f'measurements: CSV with columns {PRESSURE_COLUMN}, '
                                    f'{ANGLE_COLUMN}')
    parser.add_argument('--out', '-o', metavar='YAML',
                        help='write the fitted parameters here (an "actuator" section, plus a '
                             '"fit" section with the statistics)')
    parser.add_argument('--base', metavar='YAML',
                        help='geometry to keep fixed (default: Table 1)')
    parser.add_argument('--fixed-dead-zone', type=float, metavar='PA',
                        help='hold p_dead at this value [Pa] and fit only E')
    return parser


def main(argv=None) -> int:
    args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        base = ActuatorParameters.from_yaml(args.base) if args.base else TABLE1
        fit_dead_zone = args.fixed_dead_zone is None
        if not fit_dead_zone:
            base = base.replace(dead_zone_pa=args.fixed_dead_zone)
        result = fit_csv(args.csv, base=base, fit_dead_zone=fit_dead_zone)
    except (OSError, ValueError) as exc:
        print(f'fit_model: error: {exc}', file=sys.stderr)
        return 1
    print(result.summary())
    if args.out:
        result.params.to_yaml(args.out, extra={'fit': result.to_dict()})
        print(f'wrote {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
