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
