# Defaults of `ros2 run actuator_drivers regulator --ros-args --params-file regulator.yaml`:
# the paper's SMC ITV0010 (set pressure range 0.001-0.1 MPa) driven with 0-5 V by a 12-bit
# DAC, behind the 60 kPa safety regulator. docs/bench.md: sources, wiring, the serial
# protocol and how to replace this data-sheet line with a measured one.
/**:
  ros__parameters:
    backend: 'dry_run'         # serial (microcontroller with a DAC) or dry_run
    port: '/dev/ttyACM0'
    baud_rate: 115200
    ack_timeout_s: 0.1
    firmware_watchdog_ms: 500  # the firmware writes 0 counts by itself after this silence
    command_timeout_s: 0.5     # no actuator/pressure_cmd for this long -> 0 Pa
    resend_period_s: 0.1
    retry_initial_s: 0.5
    retry_max_s: 10.0
    # pressure -> signal: signal = signal_offset + signal_gain_per_pa * p   (0-5 V over 0-100 kPa)
    rated_max_pa: 100000.0
    # The pressure limit, read-only, at most 60 kPa; here the nominal actuator's rated limit
    # p_dead + 0.95 p_crit (docs/safety.md): commands are clamped to [0, min(it, rated_max_pa)]
    safety_cap_pa: 15902.561110357656
    signal_unit: 'V'
    signal_offset: 0.0
    signal_gain_per_pa: 5.0e-05
    signal_min: 0.0
    signal_max: 5.0
    # signal -> DAC counts: signal = at_zero + counts / (2^bits - 1) * (at_full_scale - at_zero)
    dac_bits: 12
    dac_signal_at_zero: 0.0
    dac_signal_at_full_scale: 5.0
    # monitor output -> measured pressure: p = monitor_offset_pa + gain * ADC counts
    # (assumed: 0-5 V monitor over 0-100 kPa read by a 10-bit ADC; measure yours)
    monitor_offset_pa: 0.0
    monitor_gain_pa_per_count: 97.75171065493646
