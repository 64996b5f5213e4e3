# The main job: the default loop, mode operator (the paper's Figs. 6-7 with A = 0,
# B = D^-1 and a 2-DOF tracking controller C on the bellows model, eq. 10) over the whole range, up and down:
# 0.5, 1, 2, 3, 4, the reachable maximum, 2.5, 0.5 rad, 3 s per level. Run after it
# (compare_with): the same design on the previous-model stand-in, and the baseline PI,
# same true plant, same staircase; then (followed_by) Fig. 14 with real model error.
# "max" is the reachable maximum under the limits in force (actuator_bringup.reference_plan:
# the controller's clamp, the plant's cap, the true plant's static law); a level above it is
# never published. Run: ros2 run actuator_bringup experiment
scenario:
  name: staircase
  description: Operator-based controller (bellows model), staircase over the range
  staircase:
    levels: [0.5, 1.0, 2.0, 3.0, 4.0, max, 2.5, 0.5]
    dwell_s: 3.0                # the default loop needs up to 2.5 s on the rig (docs/controller.md section 0)
  compare_with: [staircase_stand_in, staircase_pi]
  followed_by: [robust_exact]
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
      mode: operator           # the default loop (Figs. 6-7, A = 0, B = D^-1, 2-DOF C)
  record:
    images: true
    image_decimation: 10       # one frame a second: enough to look at, and the frame stamps
