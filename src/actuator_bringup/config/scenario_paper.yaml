# The main job: the paper's closed loop (Figs. 6-7: operator-based controller, robust right
# coprime factorization, A = 0, B = D^-1 and a 2-DOF tracking controller C) on the
# simulated actuator, 3.0 rad step, with the gains the operator_controller package ships
# (see docs/controller.md). Run after it (compare_with): the baseline PI, same plant.
# The true plant is Table 1 plus what the experiment adds (dead zone, regulator lag,
# tube delay, 0.1 s camera).  Run: ros2 run actuator_bringup experiment
scenario:
  name: paper
  description: Operator-based controller (shipped gains), 3.0 rad step
  duration_s: 6.0
  reference_rad: 3.0
  compare_with: baseline_pi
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
    config: operator.yaml      # a file of operator_controller/config/
    parameters:
      mode: operator
  record:
    images: true
    image_decimation: 1
