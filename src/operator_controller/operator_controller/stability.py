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

"""Linearised, sampled closed loops of the controllers with a lagging plant (no rclpy).

The static per-sample analysis of the paper loop's inner loop
(docs/controller.md, section 4) assumes the plant settles within one camera period.
The plant of plant_sim does not: the command passes a tube delay T_d, a
first-order regulator lag tau and second-order bending dynamics (omega_n,
zeta) before it shows in the angle. This module linearises everything
around an operating angle theta0 and builds the exact sampled loop:

* plant, per internal step h: delay line of N_d = round(T_d/h) samples,
  p+ = p + (u_d - p)(1 - exp(-h/tau)), theta_s = s_true p (s_true = d theta/dp
  of the TRUE actuator at theta0), bending state (theta, omega) advanced by
  the exact zero-order-hold discretisation; lifted to the camera period T
  with the command held constant over the period;
* controller, linearised at theta0 with the NOMINAL model
  (closed_loop_matrix: the paper loop and the angle PI; pi_loop_matrix: the
  operator loop's and the linearised PI's PI on the effective-pressure error).

`spectral_radius` < 1 means the loop is locally asymptotically stable at
theta0. It uses only numpy/scipy and the parameters it is given (the same
defaults as plant_sim.PlantParameters), not plant_sim's code.
"""

import math
from dataclasses import replace
import numpy as np
import scipy.linalg

from actuator_model import ActuatorParameters, angle_slope_rad_per_pa, pressure_from_angle

from .operators import Operators
from .parameters import ControllerParameters, LagModel

__all__ = ['LagModel', 'closed_loop_matrix', 'lifted_plant', 'pi_loop_matrix',
           'pi_loop_spectral_radius', 'spectral_radius']


def lifted_plant(lag: LagModel, slope_rad_per_pa: float, period_s: float):
    """(Phi, Gamma, C) of x_{k+1} = Phi x_k + Gamma u_k, y_k = C x_k, sampled every period_s.

    u [Pa] held over the period; y [rad]; linear around an operating point
    where the static gain d theta / d p is slope_rad_per_pa.
    """
    h = lag.internal_step_s
    nd = int(round(lag.tube_delay_s / h))
    size = nd + 3  # delay line, p, theta, omega
    a = np.zeros((size, size))
    b = np.zeros(size)
    # Delay line: element 0 is the oldest; u enters at the end.
    for i in range(nd - 1):
        a[i, i + 1] = 1.0
    if nd:
        b[nd - 1] = 1.0
    ip, it, iw = nd, nd + 1, nd + 2
    lag_gain = -math.expm1(-h / lag.regulator_time_constant_s)
    wn, zeta = lag.natural_frequency_rad_s, lag.damping_ratio
    big = np.zeros((3, 3))
    big[:2, :2] = np.array([[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]]) * h
    big[1, 2] = wn * wn * h
    phi = scipy.linalg.expm(big)
    # Bending advanced with theta_s of the pressure BEFORE its update (as plant_sim does).
    a[it, it], a[it, iw], a[iw, it], a[iw, iw] = phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1]
    a[it, ip], a[iw, ip] = phi[0, 2] * slope_rad_per_pa, phi[1, 2] * slope_rad_per_pa
    a[ip, ip] = 1.0 - lag_gain
    if nd:
        a[ip, 0] = lag_gain
    else:
        b[ip] = lag_gain
    steps = int(round(period_s / h))
    big_phi = np.linalg.matrix_power(a, steps)
    gamma = np.zeros(size)
    power = np.eye(size)
    for _ in range(steps):
        gamma += power @ b
        power = a @ power
    c = np.zeros(size)
    c[it] = 1.0
    return big_phi, gamma, c


def _with_latency(lag: LagModel, latency_s: float) -> LagModel:
    """Return the lag with latency_s [s] added to the tube delay (a pure delay adds up)."""
    return replace(lag, tube_delay_s=lag.tube_delay_s + float(latency_s))


def closed_loop_matrix(params: ControllerParameters, angle_rad: float,
                       true_actuator: ActuatorParameters, lag: LagModel = LagModel(),
                       latency_s: float = 0.0):
    """State matrix of the linearised sampled loop at the operating angle [rad].

    lag: the TRUE plant's dynamics; latency_s [s]: the TRUE frame -> command
    latency (added to the tube delay).

    State [plant at t_k; integral x_{k-1}]:
        paper_loop  du = (p'(theta0) + 2 C1/K) dy - (2 C1/K) dv,
        otherwise   du = dv (the angle PI's gains pi_kp, pi_ki);
        v = kp e + x, x_k = x_{k-1} + ki T e_k, e = -dy.
    The operator loop's PI on the effective-pressure error: pi_loop_matrix.
    """
    period = params.sample_period_s
    pressure_true = float(pressure_from_angle(angle_rad, true_actuator))
    slope_true = float(angle_slope_rad_per_pa(pressure_true, true_actuator))
    phi, gamma, c = lifted_plant(_with_latency(lag, latency_s), slope_true, period)
    if params.mode == 'paper_loop':
        k = params.K
        if k == 0.0:  # scheduled on the reference, which is the operating point here
            ops = Operators(params.actuator, -1.0)
            k = params.k_ratio / ops.d_prime(ops.n_inv(angle_rad))
        ops = Operators(params.actuator, k)
        g = 2.0 * ops.c1_m2 / k
        p_slope = 1.0 / float(angle_slope_rad_per_pa(
            pressure_from_angle(angle_rad, params.actuator), params.actuator))
        kp, ki_t = params.kp, params.ki * period
        du_dy, du_dv = p_slope + g, -g
    else:
        kp, ki_t = params.pi_kp, params.pi_ki * period
        du_dy, du_dv = 0.0, 1.0
    # u_k = du_dy y_k + du_dv (-(kp + ki T) y_k + x_{k-1})
    c1 = du_dy - du_dv * (kp + ki_t)
    n = phi.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = phi + np.outer(gamma, c) * c1
    m[:n, n] = gamma * du_dv
    m[n, :n] = -ki_t * c
    m[n, n] = 1.0
    return m


def spectral_radius(params: ControllerParameters, angle_rad: float,
                    true_actuator: ActuatorParameters, lag: LagModel = LagModel(),
                    latency_s: float = 0.0) -> float:
    """Largest |eigenvalue| of closed_loop_matrix: < 1 means locally stable at angle_rad."""
    return float(np.max(np.abs(np.linalg.eigvals(
        closed_loop_matrix(params, angle_rad, true_actuator, lag, latency_s)))))


def pi_loop_matrix(kp: float, ki_per_s: float, period_s: float, loop_gain: float,
                   lag: LagModel = LagModel(), latency_s: float = 0.0,
                   late_samples: int = 0):
    """State matrix of the operator loop's PI on the effective-pressure error, linearised.

    With A = 0, B = D^-1 the plant seen by C is, in the Z domain, the static
    gain loop_gain = dZ(y)/ds of the true plant (E_nominal / E_true for an E
    error; 1 for the nominal rig) times the plant's lag, tube delay and
    bending (lifted_plant with that gain), plus latency_s [s] and
    late_samples extra camera periods on the measurement. The feed-forward
    F(r) and the reference model M(Z(r)) enter as exogenous signals, so the
    loop's stability is that of:
        e_k = -Z_{k - late},  x_k = x_{k-1} + ki T e_k,  s_k = kp e_k + x_k.
    State: [plant at t_k; Z_{k-1} .. Z_{k-late}; x_{k-1}].
    """
    late = int(late_samples)
    if late < 0:
        raise ValueError(f'late_samples must be >= 0, got {late_samples!r}')
    phi, gamma, c = lifted_plant(_with_latency(lag, latency_s), float(loop_gain), period_s)
    n = phi.shape[0]
    size = n + late + 1
    ki_t = ki_per_s * period_s
    meas = np.zeros(size)       # the measurement the controller gets at t_k
    if late:
        meas[n + late - 1] = 1.0
    else:
        meas[:n] = c
    m = np.zeros((size, size))
    ix = size - 1
    # s_k = -(kp + ki T) meas + x_{k-1}
    s_row = -(kp + ki_t) * meas
    s_row[ix] += 1.0
    m[:n, :n] = phi
    m[:n, :] += np.outer(gamma, s_row)
    if late:
        m[n, :n] = c                      # newest stored value: Z_k
        for i in range(1, late):
            m[n + i, n + i - 1] = 1.0
    m[ix, :] = -ki_t * meas
    m[ix, ix] += 1.0
    return m


def pi_loop_spectral_radius(*args, **kwargs) -> float:
    """Largest |eigenvalue| of pi_loop_matrix (same arguments): < 1 means stable."""
    return float(np.max(np.abs(np.linalg.eigvals(pi_loop_matrix(*args, **kwargs)))))


def fastest_onset_samples(lag: LagModel, period_s: float, latency_s: float,
                          late_samples: int, fraction: float, limit: int = 50) -> int:
    """Return the earliest sample at which the dead-time meter can see a step's response.

    The linearised plant of pi_loop_matrix (loop gain 1) driven by a unit step
    of s from sample 0 on: n = late_samples + min{k >= 1: Z_k >= fraction}, the
    first sample whose (late) angle has covered `fraction` of the step. A real
    step is never seen earlier (its feed-forward is prefiltered, a dead zone
    only delays it), so a plant of these dynamics is scheduled with n or more.
    """
    phi, gamma, c = lifted_plant(_with_latency(lag, latency_s), 1.0, period_s)
    x = np.zeros(phi.shape[0])
    for k in range(1, limit + 1):
        x = phi @ x + gamma
        if float(c @ x) >= fraction:
            return k + int(late_samples)
    return limit + int(late_samples)
