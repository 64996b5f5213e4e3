# scenario paper: controller overrides
/**:
  ros__parameters:
    sample_period_s: 0.1
    mode: operator
