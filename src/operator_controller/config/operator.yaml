# Default controller (docs/controller.md, section 0): mode operator, the paper's loop of
# Figs. 6-7 with the Bezout pair A = 0, B = D^-1 and a 2-DOF tracking controller C (eq. 21)
# on the error in the model's effective pressure Z = D(N^-1(.)) - p_dead of eq. (10):
# u = p_dead + F(r) + kp e + ki int e, e = M(Z(r)) - Z(y), F calibrated at rest levels.
# Its gains are ControllerParameters' defaults, tuned by one rule on the tuning plants of
# the declared uncertainty set (benchmarks/tune_robust.py); `controller --help` lists them.
# The plant dynamics below (regulator lag, tube delay, bending) set the settling time the
# node's applied-pressure monitor allows a command.
# sample_period_s is only the period assumed until the node has measured it.
/**:  # any node name and namespace: the file is for whichever node it is given to
  ros__parameters:
    mode: 'operator'
    design_model: 'bellows'
    regulator_time_constant_s: 0.05
    tube_delay_s: 0.02
    natural_frequency_rad_s: 30.0
    damping_ratio: 0.7
    reference: 0.0
    sample_period_s: 0.1
    p_min_pa: 0.0
    # p_max_pa: the pressure limit, read-only; default the nominal rated limit (15.90 kPa)
    pressure_margin: 0.05
    watchdog_timeout_s: 0.5
    youngs_modulus_pa: 960000.0
    dead_zone_pa: 2000.0
