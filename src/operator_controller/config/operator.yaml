# Shipped operator-based controller (docs/controller.md, sections 5-9): Fig. 6 of the
# paper with the inner loop of Fig. 7 solved on the model. Every camera sample:
# u = p_dead + (Z(r) - b) / g, Z = D(N^-1(.)) - p_dead of eq. (10); (g, b) estimated
# online from the measured angle against a predictor of the known lag (regulator
# 0.05 s, tube 0.02 s, bending 30 rad/s zeta 0.7, assumed frame -> command latency
# 15 ms). No gains to tune for the camera rate: the same file works at 10, 30 and
# 100 Hz (sample_period_s is only the period assumed until the node has measured it
# from the angle samples; section 15).
# Headless staircase 0.5-1-2-3-4-4.43-2.5-0.5 rad, E x0.8/1.0/1.2, 9 ms latency:
# worst step 0.59 s / 1.2 % at 10 Hz, 0.46 s at 30 Hz, 0.40 s at 100 Hz (section 10).
# Over DDS, 3.0 rad step, true angle at the camera rate: 0.63 / 0.47 / 0.43 s, no
# overshoot at 10 / 30 / 100 Hz (tests/test_controller_camera_rates.py).
# The plant's dynamics below are what the predictor assumes: on a bench, identify them
# (a regulator step, an angle step). The estimator's settings (initial_stiffness_ratio,
# stiffness_prior_std, angle_noise_std_rad, timing_uncertainty_s, ...) are parameters
# too, at ControllerParameters' defaults (`controller --help` lists them).
/**:  # any node name and namespace: the file is for whichever node it is given to
  ros__parameters:
    mode: 'operator'
    design_model: 'bellows'
    regulator_time_constant_s: 0.05
    tube_delay_s: 0.02
    natural_frequency_rad_s: 30.0
    damping_ratio: 0.7
    assumed_latency_s: 0.015
    reference: 0.0
    sample_period_s: 0.1
    p_min_pa: 0.0
    # p_max_pa: the pressure limit, read-only; default the nominal rated limit (15.90 kPa)
    pressure_margin: 0.05
    watchdog_timeout_s: 0.5
    youngs_modulus_pa: 960000.0
    dead_zone_pa: 2000.0
