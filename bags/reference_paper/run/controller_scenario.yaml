# scenario paper: controller overrides
/**:
  ros__parameters:
    mode: operator
