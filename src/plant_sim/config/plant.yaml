# Defaults of `ros2 run plant_sim plant` (see docs/plant_sim.md for the reasoning).
# Load with: ros2 run plant_sim plant --ros-args --params-file config/plant.yaml
/**:  # any node name and namespace: the file is for whichever node it is given to
  ros__parameters:
    actuator_yaml: ''
    youngs_modulus_pa: 960000.0
    dead_zone_pa: 2000.0
    regulator_time_constant_s: 0.05
    tube_delay_s: 0.02
    regulator_min_pa: 0.0
    regulator_max_pa: 100000.0
    # The pressure limit, read-only, at most 60 kPa; here the nominal actuator's rated limit
    # p_dead + 0.95 p_crit (docs/safety.md)
    safety_cap_pa: 15902.561110357656
    static_model: 'bellows'
    natural_frequency_rad_s: 30.0
    damping_ratio: 0.7
    internal_step_s: 0.001
    camera_rate_hz: 10.0
    width_px: 640
    height_px: 480
    scale_px_per_m: 34435.26170798898
    base_x_fraction: 0.5
    base_y_fraction: 0.7708333333333334
    base_axis_rad: -1.5707963267948966
    body_width_px: 8.0
    marker_radius_px: 6.0
    image_noise_std: 0.0
    blur_sigma_px: 0.0
    illumination_gradient: 0.0
    drop_probability: 0.0
    encoding: 'rgb8'
    frame_id: 'camera_optical_frame'
    seed: 0
    command_timeout_s: 0.5
    publish_clock: false
    clock_rate_hz: 100.0
    real_time_factor: 1.0
    camera_latency_frames: 0
    compressed: false
    compressed_format: 'jpeg'
    jpeg_quality: 95
    png_level: 3
    object_enabled: false
    object_along_m: 0.00233
    object_lateral_m: 0.00537
    object_radius_m: 0.001
    object_rigid: true
    object_stiffness_n_per_m: 100.0
