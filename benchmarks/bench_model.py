"""actuator_model: eq. (10) over 10^6 pressures, vectorised vs a Python loop."""

import numpy as np
from benchlib import median_time_s

from actuator_model import TABLE1, angle_from_pressure, critical_pressure_pa


def run(report):
    pressures = np.linspace(0.0, critical_pressure_pa(TABLE1), 1_000_000)
    vector_s = median_time_s(lambda: angle_from_pressure(pressures, TABLE1), repeat=7)
    few = pressures[:2000]
    loop_s = median_time_s(lambda: [angle_from_pressure(float(p), TABLE1) for p in few],
                           repeat=5) * (pressures.size / few.size)
    report.add('actuator_model', 'theta(p), 10^6 pressures, vectorised', vector_s * 1e3, 'ms',
               baseline='scalar calls in a Python loop (extrapolated from 2000)',
               baseline_value=loop_s * 1e3,
               note='theta(p) vectorised: ratio < 1 means the vectorised call is faster; '
                    f'{pressures.size / vector_s / 1e6:.1f} M pressures/s.')
