# Baseline: plain PI from angle error [rad] to pressure [Pa], clamped, anti-windup
# (what a ROS user would wire with control_toolbox's Pid). Tuned by the one procedure
# applied to every controller (docs/controller.md, section 9: headless staircase,
# E x0.8/1.0/1.2, latency 5-20 ms): kp 250 Pa/rad, ki 6000 Pa/(rad s); no gains
# meet the staircase specification (worst step 3.6 s / 17 %).
/**:  # any node name and namespace: the file is for whichever node it is given to
  ros__parameters:
    mode: 'pi'
    pi_kp: 250.0
    pi_ki: 6000.0
    sample_period_s: 0.1
    p_min_pa: 0.0
    # p_max_pa: the pressure limit, read-only; default the nominal rated limit (15.90 kPa)
    watchdog_timeout_s: 0.5
    youngs_modulus_pa: 960000.0
    dead_zone_pa: 2000.0
