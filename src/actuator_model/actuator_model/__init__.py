"""Neo-Hookean bellows model of the miniature pneumatic bending rubber actuator.

Sudani, Deng, Wakimoto, "Modelling and Operator-Based Nonlinear Control for a
Miniature Pneumatic Bending Rubber Actuator Considering Bellows", Actuators
2018, 7(2), 26. Pure Python and numpy; SI units throughout (Pa, rad, m).
"""

from .bellows import (BellowsCoefficients, OutOfRangeError, Saturated, angle_from_pressure,
                      angle_from_pressure_saturated, angle_slope_rad_per_pa, coefficients,
                      critical_angle_rad, critical_pressure_pa, effective_pressure_pa,
                      max_command_pressure_pa, pressure_from_angle,
                      pressure_from_angle_saturated)
from .parameters import TABLE1, ActuatorParameters, validate
from .rubber import hooke_stress_pa, neo_hookean_stress_pa

__all__ = [
    'ActuatorParameters', 'BellowsCoefficients', 'OutOfRangeError', 'Saturated', 'TABLE1',
    'angle_from_pressure', 'angle_from_pressure_saturated', 'angle_slope_rad_per_pa',
    'coefficients', 'critical_angle_rad', 'critical_pressure_pa', 'effective_pressure_pa',
    'hooke_stress_pa', 'max_command_pressure_pa', 'neo_hookean_stress_pa',
    'pressure_from_angle', 'pressure_from_angle_saturated', 'validate',
]
