# Fig. 14 with real model error: the default loop (design model eq. 10, Table 1, p_dead
# 2 kPa) on a true plant that differs from it: E x1.2 and the exact moment balance of
# eqs. (5)-(9) as the truth (static_model: exact), so dN != 0. This plant holds only
# 2.57 rad at the controller's 15.9 kPa clamp (the runner refuses 3 rad), so the ramp goes
# to 2.5 rad. A slow ramp keeps pressure and angle near the static map. The report gives
# eq. (15) for the operators that ran: A = 0 here, so A(N + dN) - A N is identically 0 and
# says nothing about this loop (docs/controller.md; the model-based figure for both loops:
# benchmarks/figures/robust_stability.py).
scenario:
  name: robust_exact
  description: Fig. 14, true plant exact moment balance with E x1.2, ramp to 2.5 rad
  duration_s: 7.0
  ramp_s: 6.0
  reference_rad: 2.5
  plant:                       # TRUE plant (plant_sim node parameters over plant_sim/config/plant.yaml)
    youngs_modulus_pa: 1152000.0
    static_model: exact
    dead_zone_pa: 2000.0
    regulator_time_constant_s: 0.05
    tube_delay_s: 0.02
    safety_cap_pa: 60000.0
    camera_rate_hz: 10.0
    drop_probability: 0.0
    seed: 0
  estimator: {}
  controller:
    config: operator.yaml
    parameters:
      mode: operator           # the default loop (Figs. 6-7, A = 0, B = D^-1, 2-DOF C)
  record:
    images: true
    image_decimation: 10       # the frame stamps time the loop (its headless twin)
