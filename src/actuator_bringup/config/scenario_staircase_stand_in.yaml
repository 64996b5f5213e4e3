# Fig. 12/13 analog: the operator design of scenario_staircase.yaml on the
# previous-model stand-in (design_model hooke_fit: the same moment balance with Hooke's law,
# slope fitted to eq. 10 up to the clamp; docs/controller.md section 12): the default loop
# with Z of the Hooke model instead of eq. 10's operators, the same gains. Its model reaches only 3.65 rad at the
# clamp, so the controller refuses 4 rad and above: the runner leaves those levels out.
scenario:
  name: staircase_stand_in
  description: Operator design on the previous-model stand-in (Hooke), staircase
  staircase:
    levels: [0.5, 1.0, 2.0, 3.0, 4.0, max, 2.5, 0.5]
    dwell_s: 3.0                # the default loop needs up to 2.5 s on the rig (docs/controller.md section 0)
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
    config: operator.yaml
    parameters:
      mode: operator           # the default loop (Figs. 6-7, A = 0, B = D^-1, 2-DOF C)
      design_model: hooke_fit
  record:
    images: true
    image_decimation: 10
