# Default parameters of the azimut_force_guide nodes (ros2 run ... --ros-args --params-file).
# Names and defaults: force-guide-pipeline.md. Units are in the names.
force_guide:
  ros__parameters:
    rate_hz: 100.0                          # control rate = robot sample rate (read-only)
    torque_deadband_nm: 0.1                 # stage 1
    filter_order: 4                         # stage 2, Chebyshev type I
    filter_ripple_db: 0.5
    filter_cutoff_hz: 5.0
    translational_mass_kg: 10.0             # admittance (paper: 10 kg, 9 kg/s, 5 kg m^2, 30)
    translational_damping_n_s_per_m: 9.0
    rotational_inertia_kg_m2: 5.0
    rotational_damping_n_m_s_per_rad: 30.0
    min_icr_distance_m: 0.5                 # Mode 1: nearest ICR on the y axis
    max_wheel_speed_m_s: 0.5                # fastest steering axis at velocity ratio 1
    # AZIMUT-3 geometry (IntRoLab IRL-1 URDF), wheels front_left, rear_left, rear_right,
    # front_right; read-only.
    wheel_x_m: [0.18195, -0.18195, -0.18195, 0.18195]
    wheel_y_m: [0.18195, 0.18195, -0.18195, -0.18195]
    wheel_contact_offset_m: [0.0875, 0.0875, -0.0875, -0.0875]
    # The robot configuration recommended by issue 12 (config/demo.yaml runs it on the
    # simulated robot): uncomment it on AZIMUT-3 once compensation_lag_s is set from the
    # DEAs' measured step response and compensation_mass_*_kg from the robot's weight.
    # --- Issue 12: the robot configuration (bench/control_quality.py measures it) ----------
    # The paper's pipeline closes the loop through the robot's own inertia (the DEAs sense
    # F_user - M a) with the Chebyshev's 86-107 ms delay: with plain per-wheel velocity loops it
    # oscillates at 3-4 Hz. These stages take the inertia out and the delay down; each is off
    # (the paper's pipeline) unless set here.
    # torque_deadband_nm: 0.01                # the tare removes the offsets; the band only hides noise
    # torque_tare_samples: 20                 # 0.2 s at enable, hands off (input held at zero)
    # torque_tare_limit_nm: 0.15              # friction-sized: a hand at enable is not tared away
    # filter_type: butterworth                # 2nd order at 12 Hz: about 20 ms of delay
    # filter_order: 2
    # filter_cutoff_hz: 12.0
    # translational_mass_kg: 30.0             # stable with 0-34 kg of payload left in the loop
    # translational_damping_n_s_per_m: 30.0   # 4.5 N at 0.15 m/s, the paper users' effort
    # rotational_inertia_kg_m2: 2.0
    # compensation_mass_min_kg: 35.0          # the empty robot: the admittance input gets + 35 a
    # compensation_mass_max_kg: 69.0          # with the 34 kg payload (hands-off detection band)
    # compensation_inertia_min_kg_m2: 1.2
    # compensation_inertia_max_kg_m2: 2.4
    # compensation_lag_s: 0.02                # DEA elastic lag less half a sample: measure it
    # hands_off_force_n: 1.5                  # hands off: below 1.5 N and 0.6 N m for 0.3 s ...
    # hands_off_torque_nm: 0.6
    # hands_off_time_s: 0.3
    # hands_on_force_n: 2.5                   # ... hands on: above 2.5 N or 0.9 N m for 0.25 s
    # hands_on_torque_nm: 0.9
    # hands_on_time_s: 0.25
    # hands_off_explained_rate: 0.5           # quiet only thanks to the band: takes 0.6 s
    # hands_off_lag_max_s: 0.1                # the detection tolerates any DEA lag in 0.02-0.1 s
    # hands_off_yaw_reading_nm_s_per_rad: 30.0
    # hands_off_damping_n_s_per_m: 300.0      # hands off: zero input, stop at <= 0.3 m/s^2
    # hands_off_rotational_damping_n_m_s_per_rad: 90.0
    # hands_off_deceleration_m_s2: 0.3

can_bridge:
  ros__parameters:
    can_interface: can0                     # SocketCAN interface (read-only)
    can_bus_type: socketcan                 # python-can interface type (virtual in-process)
    dbc_file: ''                            # '' = the installed config/azimut3.dbc
    receive_buffer_bytes: 33554432          # 32 MiB: a Python receiver needs it at bus load
    command_timeout_s: 0.1                  # no command for this long -> stop commands
    command_rate_hz: 100.0                  # rate of the bridge's own stop commands
    rate_hz: 100.0                          # robot sample rate
    wheel_radius_m: 0.0762
    encoder_counts_per_rev: 60000
    estop_release_s: 0.5
    diagnostics_period_s: 1.0
