# The paper's Fig. 6 sampled literally (PaperLoopController, mode 'paper_loop'): the
# inner loop u = B^-1(N^-1(v) - A(y)) closed through the MEASURED angle, K scheduled
# on the reference (K = 0: K = k_ratio / D'(N^-1(r)), k_ratio 0.6), C of eq. (21)
# with kp 0.05, ki 2.8 1/s: the controller this package once shipped as its default.
# 3.0 rad step: settling 1.1-1.4 s, overshoot <= 3.6 % for E +-20 % (9 ms latency);
# the staircase overshoots 100 % and more on 4 -> 4.43 rad at E x0.8: no gains of
# this structure meet the staircase (docs/controller.md, section 4). For comparison.
/**:  # any node name and namespace: the file is for whichever node it is given to
  ros__parameters:
    mode: 'paper_loop'
    K: 0.0
    k_ratio: 0.6
    kp: 0.05
    ki: 2.8
    reference: 0.0
    sample_period_s: 0.1
    p_min_pa: 0.0
    # p_max_pa: the pressure limit, read-only; default the nominal rated limit (15.90 kPa)
    pressure_margin: 0.05
    watchdog_timeout_s: 0.5
    youngs_modulus_pa: 960000.0
    dead_zone_pa: 2000.0
