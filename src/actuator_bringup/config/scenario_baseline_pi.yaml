# Baseline: a plain PI from angle error to pressure, clamped, anti-windup (what a ROS
# user would wire with control_toolbox's Pid), same true plant and reference.
scenario:
  name: baseline_pi
  description: Baseline PI on the angle error, 3.0 rad step
  duration_s: 6.0
  reference_rad: 3.0
  plant:                       # TRUE plant (plant_sim node parameters over plant_sim/config/plant.yaml)
    youngs_modulus_pa: 960000.0
    dead_zone_pa: 2000.0
    regulator_time_constant_s: 0.05
    tube_delay_s: 0.02
    safety_cap_pa: 60000.0
    camera_rate_hz: 10.0
    drop_probability: 0.0
    seed: 0
  estimator: {}                # angle_estimator defaults match plant_sim's camera
  controller:
    config: baseline_pi.yaml      # a file of operator_controller/config/
    parameters:
      mode: pi
  record:
    images: true
    image_decimation: 1
