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

"""Grip force from the moment balance: contact of the bent actuator with an object (pure).

docs/grip.md derives everything here. In short (SI units, per bellow unit):

* The pressure moment is geometry only, eqs. (7), (9):
  M_p = G p_eff with G = (2/3) (r2^3 - (r1 + t)^3) [m^3] (the 'literal'
  integral; the model's normalisation ambiguity, docs/model.md section 4,
  is put into E, never into the force scale: a CHOICE, see docs/grip.md).
* The elastic moment at angle theta is calibrated by the free curve: it is
  the pressure moment that holds theta without an object,
  M_el(theta) = G p_free_eff(theta), with p_free_eff the inverse of eq. (10)
  ('bellows') or of the exact balance ('exact') minus the dead zone.
* Constant curvature (the paper's assumption) leaves theta as the only
  coordinate. By virtual work a contact force F on the body at arc length s*
  adds F . dx(s*)/dtheta to the generalised force, so the balance becomes

      G (p_eff - p_free_eff(theta)) = F h(theta),   h = -n . dx(s*, theta)/dtheta,

  n the unit normal of the contact (from the object to the body). h is the
  bending moment of F averaged over the body (each unit proximal to the
  contact carries the moment of F about its own joint; the units beyond
  carry none), the "lever arm" of the constant-curvature actuator: L/2 for
  a lateral tip force on the straight actuator, not L.
* The estimate F = G (p_eff - p_free_eff(theta)) / h(theta) and its
  derivatives with respect to E, the dead zone and theta.

Geometry: the actuator's frame has its base at the origin, `along` the
straight actuator and `lateral` towards the side it bends to at positive
pressure (the camera's a and b, plant_sim.camera). The arc drawn is the
inextensible flat side, which is the inner (gripping) side of the bend.
Objects are discs (a sphere or cylinder seen by the camera).
"""

import math
from dataclasses import dataclass
from typing import NamedTuple, Optional

import numpy as np

from .bellows import coefficients, critical_angle_rad, critical_pressure_pa
from .parameters import ActuatorParameters

#: Free laws the elastic moment can be calibrated on.
FREE_LAWS = ('bellows', 'exact')
#: Below this angle [rad] the arc is treated by its series (straight-line limit).
_SMALL_ANGLE_RAD = 1e-4


def pressure_moment_per_pa_m3(params: ActuatorParameters) -> float:
    """G = M_p / p_eff = (2/3) (r2^3 - (r1 + t)^3) [m^3 = N m / Pa], eqs. (7), (9)."""
    inner = params.small_inner_radius_m + params.thickness_m
    return 2.0 / 3.0 * (params.large_inner_radius_m**3 - inner**3)


def _check_law(law):
    if law not in FREE_LAWS:
        raise ValueError(f'law must be one of {", ".join(FREE_LAWS)}, got {law!r}')


def free_effective_pressure_pa(angle_rad, params: ActuatorParameters, law: str = 'bellows'):
    """p_free_eff(theta) [Pa]: effective pressure that holds theta [rad] with no object.

    'bellows': theta (n C2 - C1 theta) / (n^2 C3), the inverse of eq. (10),
    angles clipped to [0, theta_crit] (the parabola's far branch is not a
    state of the actuator). 'exact': the explicit inverse of the exact
    balance (normalisation 'paper'), angles clipped at 0.
    """
    _check_law(law)
    theta = np.asarray(angle_rad, dtype=float)
    if not np.all(np.isfinite(theta)):
        raise ValueError(f'angle must be finite, got {angle_rad!r} rad')
    if law == 'bellows':
        c1, c2, c3 = coefficients(params)
        n = params.n_bellows
        th = np.clip(theta, 0.0, critical_angle_rad(params))
        value = th * (n * c2 - c1 * th) / (n * n * c3)
    else:
        from .exact_balance import pressure_from_angle_exact
        value = np.asarray(pressure_from_angle_exact(
            np.maximum(theta, 0.0), params.replace(dead_zone_pa=0.0)))
    return float(value) if np.ndim(angle_rad) == 0 else value


def free_effective_pressure_slope_pa_per_rad(angle_rad, params: ActuatorParameters,
                                             law: str = 'bellows'):
    """Return the slope d p_free_eff / d theta [Pa/rad].

    'bellows': (n C2 - 2 C1 theta) / (n^2 C3), 0 beyond theta_crit (clipped);
    'exact': central difference of the explicit inverse (step 1e-5 rad).
    """
    _check_law(law)
    theta = np.asarray(angle_rad, dtype=float)
    if law == 'bellows':
        c1, c2, c3 = coefficients(params)
        n = params.n_bellows
        slope = (n * c2 - 2.0 * c1 * theta) / (n * n * c3)
        slope = np.where((theta >= 0.0) & (theta <= critical_angle_rad(params)), slope, 0.0)
    else:
        step = 1e-5
        high = np.asarray(free_effective_pressure_pa(theta + step, params, law))
        low = np.asarray(free_effective_pressure_pa(np.maximum(theta - step, 0.0), params, law))
        slope = (high - low) / (theta + step - np.maximum(theta - step, 0.0))
    return float(slope) if np.ndim(angle_rad) == 0 else slope


# --- arc geometry --------------------------------------------------------------------

def arc_point_m(arc_length_m: float, angle_rad: float, length_m: float):
    """(along, lateral) [m] of the flat side at arc length s of a body bent to theta.

    x = (L/theta) sin(theta s / L), y = (L/theta)(1 - cos(theta s / L)); the
    series near theta = 0.
    """
    s, th, L = float(arc_length_m), float(angle_rad), float(length_m)
    u = th * s / L
    if abs(th) < _SMALL_ANGLE_RAD:
        return s * (1.0 - u * u / 6.0), s * (u / 2.0 - u**3 / 24.0)
    radius = L / th
    half = math.sin(0.5 * u)
    return radius * math.sin(u), 2.0 * radius * half * half


def arc_point_dtheta_m(arc_length_m: float, angle_rad: float, length_m: float):
    """d(along, lateral)/d theta [m/rad] of the material point at arc length s.

    (L/theta^2) (u cos u - sin u, u sin u - 1 + cos u), u = theta s / L;
    (s^2/L) (-u/3 + u^3/30 - u^5/840, 1/2 - u^2/8 + u^4/144) for |u| < 0.01.
    """
    s, th, L = float(arc_length_m), float(angle_rad), float(length_m)
    u = th * s / L
    if abs(u) < 1e-2:
        k = s * s / L  # (L / theta^2) u^2
        u2 = u * u
        return k * u * (-1.0 / 3.0 + u2 / 30.0 - u2 * u2 / 840.0), \
            k * (0.5 - u2 / 8.0 + u2 * u2 / 144.0)
    scale = L / (th * th)
    half = math.sin(0.5 * u)
    # 1 - cos u as 2 sin^2(u/2): no rounding of 1 - cos u near u = 0
    return scale * (u * math.cos(u) - math.sin(u)), scale * (u * math.sin(u) - 2.0 * half * half)


def tip_motion_m_per_rad(angle_rad: float, length_m: float) -> float:
    """|d x_tip / d theta| [m/rad]: the lever arm of a head-on tip contact (L/2 at theta = 0)."""
    dx, dy = arc_point_dtheta_m(length_m, angle_rad, length_m)
    return math.hypot(dx, dy)


def tip_motion_slope_m_per_rad2(angle_rad: float, length_m: float) -> float:
    """d/d theta |d x_tip / d theta| [m/rad^2], analytic: T' . T'' / |T'|.

    T'' = (L/theta^3) (-theta^2 sin - 2 theta cos + 2 sin,
                       theta^2 cos - 2 theta sin + 2 - 2 cos); series near 0.
    """
    th, L = float(angle_rad), float(length_m)
    dx, dy = arc_point_dtheta_m(L, th, L)
    if abs(th) < 1e-2:
        # -th^2 sin - 2 th cos + 2 sin = -th^3/3 + th^5/30 ...; second: -th^4/12 + th^6/180
        ddx = L * (-1.0 / 3.0 + th * th / 10.0)
        ddy = L * (-th / 4.0 + th**3 / 36.0)
    else:
        s, c = math.sin(th), math.cos(th)
        k = L / th**3
        ddx = k * (-th * th * s - 2.0 * th * c + 2.0 * s)
        ddy = k * (th * th * c - 2.0 * th * s + 2.0 - 2.0 * c)
    return (dx * ddx + dy * ddy) / math.hypot(dx, dy)


@dataclass(frozen=True)
class DiscObject:
    """A disc-shaped object [m] in the actuator's frame (docstring of the module).

    stiffness_n_per_m: contact stiffness; math.inf is a rigid object.
    """

    centre_along_m: float
    centre_lateral_m: float
    radius_m: float
    stiffness_n_per_m: float = math.inf

    def __post_init__(self):
        for name in ('centre_along_m', 'centre_lateral_m', 'radius_m'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                                 np.integer)) \
                    or not math.isfinite(value):
                raise ValueError(f'{name} must be a finite number, got {value!r}')
        if not self.radius_m > 0.0:
            raise ValueError(f'radius_m must be > 0, got {self.radius_m!r}')
        k = self.stiffness_n_per_m
        if isinstance(k, bool) or not isinstance(k, (int, float, np.floating, np.integer)) \
                or math.isnan(k) or not k > 0.0:
            raise ValueError(f'stiffness_n_per_m must be > 0 (inf: rigid), got {k!r}')

    @property
    def rigid(self) -> bool:
        return math.isinf(self.stiffness_n_per_m)


class ContactGeometry(NamedTuple):
    """Closest point of the body to the object's centre and what it implies (SI)."""

    arc_length_m: float    # s* [m] of the closest point of the flat side
    gap_m: float           # distance to the disc's surface [m]; < 0: penetration
    normal: tuple          # unit vector from the disc centre to the body point
    lever_arm_m: float     # h = -n . dx(s*)/dtheta [m]


def closest_arc_length_m(angle_rad: float, length_m: float, obj: DiscObject) -> float:
    """s* [m] of the point of the flat-side arc nearest the disc centre (closed form).

    The arc lies on a circle of radius L/theta about (0, L/theta); the nearest
    point of that circle lies on the ray to the centre; if its angle is
    outside [0, theta] an end (base or tip) is nearest.
    """
    th, L = float(angle_rad), float(length_m)
    ox, oy = obj.centre_along_m, obj.centre_lateral_m
    if abs(th) < _SMALL_ANGLE_RAD:
        candidates = (min(max(ox, 0.0), L), 0.0, L)
    else:
        radius = L / th
        # Position on the circle: (R sin u, R - R cos u) = C + R (sin u, -cos u), C = (0, R).
        u = math.atan2(ox * math.copysign(1.0, radius), (radius - oy) * math.copysign(1.0, radius))
        lo, hi = (0.0, th) if th > 0 else (th, 0.0)
        candidates = [0.0, L]
        for turn in (-2.0 * math.pi, 0.0, 2.0 * math.pi):
            if lo <= u + turn <= hi:
                candidates.append((u + turn) / th * L)
    best, best_d = 0.0, math.inf
    for s in candidates:
        x, y = arc_point_m(s, th, L)
        d = math.hypot(x - ox, y - oy)
        if d < best_d:
            best, best_d = s, d
    return best


def contact_geometry(angle_rad: float, length_m: float, obj: DiscObject) -> ContactGeometry:
    """Gap, normal and lever arm of the body bent to theta [rad] against the disc."""
    s = closest_arc_length_m(angle_rad, length_m, obj)
    x, y = arc_point_m(s, angle_rad, length_m)
    ex, ey = x - obj.centre_along_m, y - obj.centre_lateral_m
    distance = math.hypot(ex, ey)
    if distance > 0.0:
        normal = (ex / distance, ey / distance)
    else:  # the centre on the body: push along the body's own normal
        normal = (0.0, -1.0)
    dx, dy = arc_point_dtheta_m(s, angle_rad, length_m)
    lever = -(normal[0] * dx + normal[1] * dy)
    return ContactGeometry(s, distance - obj.radius_m, normal, lever)


def contact_angle_rad(length_m: float, obj: DiscObject, max_angle_rad: float,
                      resolution_rad: float = 1e-3) -> Optional[float]:
    """Smallest theta in (0, max_angle_rad] where the body touches the disc, or None.

    Scans at resolution_rad then bisects the first sign change of the gap to 1e-12 rad.
    ValueError if the disc already overlaps the straight actuator (theta = 0).
    """
    if contact_geometry(0.0, length_m, obj).gap_m <= 0.0:
        raise ValueError('the object overlaps the straight actuator (theta = 0): it must start '
                         'outside the body')
    count = max(int(math.ceil(max_angle_rad / resolution_rad)), 1)
    previous = 0.0
    for k in range(1, count + 1):
        th = min(k * resolution_rad, max_angle_rad)
        if contact_geometry(th, length_m, obj).gap_m <= 0.0:
            low, high = previous, th
            for _ in range(100):
                mid = 0.5 * (low + high)
                if contact_geometry(mid, length_m, obj).gap_m <= 0.0:
                    high = mid
                else:
                    low = mid
                if high - low < 1e-12:
                    break
            return high
        previous = th
    return None


def head_on_disc(contact_angle: float, radius_m: float, length_m: float,
                 stiffness_n_per_m: float = math.inf) -> DiscObject:
    """Place a disc the tip meets head-on at theta = contact_angle [rad].

    Its centre = tip + radius * (unit direction of the tip's motion). A placement helper
    for tests and scenarios.
    """
    x, y = arc_point_m(length_m, contact_angle, length_m)
    dx, dy = arc_point_dtheta_m(length_m, contact_angle, length_m)
    norm = math.hypot(dx, dy)
    return DiscObject(x + radius_m * dx / norm, y + radius_m * dy / norm, radius_m,
                      stiffness_n_per_m)


# --- the balance ----------------------------------------------------------------------

def contact_moment_n_m(pressure_pa, angle_rad, params: ActuatorParameters,
                       law: str = 'bellows'):
    """M_c = G (p_eff - p_free_eff(theta)) [N m] per bellow unit: what the object holds back.

    p_eff = p - p_dead may be negative (pressure below the dead zone): then
    so is M_c, the balance says the body rests on something else.
    """
    p = np.asarray(pressure_pa, dtype=float)
    value = pressure_moment_per_pa_m3(params) * (
        p - params.dead_zone_pa - np.asarray(free_effective_pressure_pa(angle_rad, params, law)))
    return float(value) if np.ndim(value) == 0 else value


def force_from_moment_n(moment_n_m: float, lever_arm_m: float) -> float:
    """F = M_c / h [N]; ValueError for h <= 0 (a contact that bending does not press)."""
    if not (math.isfinite(lever_arm_m) and lever_arm_m > 0.0):
        raise ValueError(f'lever arm must be finite and > 0, got {lever_arm_m!r} m')
    return float(moment_n_m) / lever_arm_m


def tip_force_estimate_n(pressure_pa: float, angle_rad: float, params: ActuatorParameters,
                         law: str = 'bellows') -> float:
    """F [N] of a head-on tip contact: G (p_eff - p_free_eff(theta)) / |dx_tip/dtheta|.

    The lever arm assumes the force opposes the tip's motion; for an oblique
    contact at angle alpha to it the true force is this / cos(alpha).
    """
    return force_from_moment_n(contact_moment_n_m(pressure_pa, angle_rad, params, law),
                               tip_motion_m_per_rad(angle_rad, params.length_m))


def pressure_for_tip_force_pa(force_n: float, angle_rad: float, params: ActuatorParameters,
                              law: str = 'bellows') -> float:
    """Pressure [Pa] that presses with force_n [N] at the tip held at angle_rad.

    The inverse of tip_force_estimate_n.
    """
    h = tip_motion_m_per_rad(angle_rad, params.length_m)
    return (params.dead_zone_pa + free_effective_pressure_pa(angle_rad, params, law)
            + force_n * h / pressure_moment_per_pa_m3(params))


class TipForceSensitivity(NamedTuple):
    """Partial derivatives of the tip force estimate (SI)."""

    force_n: float
    per_youngs_modulus_n_per_pa: float  # dF/dE
    per_dead_zone_n_per_pa: float       # dF/dp_dead
    per_angle_n_per_rad: float          # dF/dtheta
    per_pressure_n_per_pa: float        # dF/dp


def tip_force_sensitivity(pressure_pa: float, angle_rad: float, params: ActuatorParameters,
                          law: str = 'bellows') -> TipForceSensitivity:
    """Analytic derivatives of F = G (p - p_dead - p_free_eff(theta; E)) / h(theta).

    dF/dE = -G p_free_eff / (E h)   (p_free_eff is proportional to E in both laws)
    dF/dp_dead = -G / h,  dF/dp = G / h
    dF/dtheta = -G p_free_eff'(theta) / h - F h'(theta) / h
    """
    g = pressure_moment_per_pa_m3(params)
    L = params.length_m
    h = tip_motion_m_per_rad(angle_rad, L)
    h_slope = tip_motion_slope_m_per_rad2(angle_rad, L)
    p_free = free_effective_pressure_pa(angle_rad, params, law)
    force = g * (pressure_pa - params.dead_zone_pa - p_free) / h
    slope = free_effective_pressure_slope_pa_per_rad(angle_rad, params, law)
    return TipForceSensitivity(
        force, -g * p_free / (params.youngs_modulus_pa * h), -g / h,
        -g * slope / h - force * h_slope / h, g / h)


def tip_force_range_n(angle_rad: float, params: ActuatorParameters, max_pressure_pa=None,
                      law: str = 'bellows') -> float:
    """Largest head-on tip force [N] at contact angle theta [rad].

    Default pressure bound: p_dead + p_crit of eq. (10) ('bellows': beyond
    it the model has no free state, so forces there rest on an
    extrapolation); pass max_pressure_pa (e.g. the 60 kPa cap) for another
    bound. 0 where the bound is below the free pressure of theta.
    """
    if max_pressure_pa is None:
        max_pressure_pa = params.dead_zone_pa + critical_pressure_pa(params)
    force = tip_force_estimate_n(max_pressure_pa, angle_rad, params, law)
    return max(force, 0.0)
