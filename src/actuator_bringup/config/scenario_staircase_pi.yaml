# The baseline PI (baseline_pi.yaml: kp 250 Pa/rad, ki 6000 Pa/(rad s), tuned by
# the same procedure) on the staircase of scenario_staircase.yaml, same true plant.
scenario:
  name: staircase_pi
  description: Baseline PI on the angle error, staircase
  staircase:
    levels: [0.5, 1.0, 2.0, 3.0, 4.0, max, 2.5, 0.5]
    dwell_s: 3.0                # the same staircase as scenario_staircase.yaml
  plant:                       # TRUE plant (plant_sim node parameters over plant_sim/config/plant.yaml)
    youngs_modulus_pa: 960000.0
    dead_zone_pa: 2000.0
    regulator_time_constant_s: 0.05
    tube_delay_s: 0.02
    safety_cap_pa: 60000.0
    camera_rate_hz: 10.0
    drop_probability: 0.0
    seed: 0
  estimator: {}
  controller:
    config: baseline_pi.yaml
    parameters:
      mode: pi
  record:
    images: true
    image_decimation: 10
