# Fig. 14 with real model error: the shipped operator controller (design model
# eq. 10, Table 1, p_dead 2 kPa) on a true plant that differs from it: E x1.2 and the exact
# moment balance of eqs. (5)-(9) as the truth (static_model: exact), so dN != 0. This plant
# holds only 2.57 rad at the controller's 15.9 kPa clamp (the runner refuses 3 rad), so the
# ramp goes to 2.5 rad. A slow ramp keeps pressure and angle near the static map, so the
# running estimate of eq. (15) (the paper loop's operators, K scheduled at 2.5 rad, k_ratio
# 0.6) measures dN rather than the lag (docs/controller.md section 8; the shipped loop has
# A = 0, its own counterpart of eq. 15 is the slope spread of section 7c).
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
