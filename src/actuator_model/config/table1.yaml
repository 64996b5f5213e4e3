# Table 1 of Sudani, Deng, Wakimoto, Actuators 2018, 7, 26, in SI units.
# Load with actuator_model.ActuatorParameters.from_yaml(path); keys not given keep Table 1.
# Write numbers with a decimal point (0.66e-3, 960000.0): both forms are accepted.
actuator:
  unit_length_m: 0.66e-3          # l, length of ONE bellow unit (the actuator is n*l = 7.26 mm)
  thickness_m: 0.15e-3            # t, rubber thickness
  small_inner_radius_m: 0.25e-3   # r1, internal radius of the small chambers
  small_radius_m: 0.325e-3        # R1, representative radius of the small chambers
  large_inner_radius_m: 0.85e-3   # r2, internal radius of the large chambers
  large_radius_m: 0.925e-3        # R2, representative radius of the large chambers
  n_bellows: 11                   # n, number of bellows
  youngs_modulus_pa: 960000.0     # E, Young's modulus of the rubber (KE1603A/B)
  dead_zone_pa: 0.0               # p_dead, not in Table 1 (Figs. 5, 12 show one); 0 = none
