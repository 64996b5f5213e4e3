"""Operator-based nonlinear controller (robust right coprime factorization) and a baseline PI.

Pure modules (no rclpy): operators (eqs. 17-20), tracking (eq. 21 PI),
controller (OperatorController, BaselinePI), robust (eqs. 15-16).
"""

from .controller import (MODES, SAFETY_CAP_PA, BaselinePI, ControllerParameters,
                         OperatorController, check_reference, make_controller)
from .operators import Operators, deadbeat_k_m2_per_pa, stable_angle_range_rad
from .tracking import PITracker

__all__ = ['MODES', 'SAFETY_CAP_PA', 'BaselinePI', 'ControllerParameters', 'OperatorController',
           'Operators', 'PITracker', 'check_reference', 'deadbeat_k_m2_per_pa',
           'make_controller', 'stable_angle_range_rad']
