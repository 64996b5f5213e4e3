# scenario paper: estimator overrides
/**:
  ros__parameters: {}
