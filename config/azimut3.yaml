# The parameters of the azimut_force_guide nodes on AZIMUT-3, every one with its unit and range:
#     ros2 launch azimut_force_guide force_guide.launch.py params_file:=THIS_FILE
# Parameters several nodes declare are set once, under /**; each node's own under /**/<node>
# (any namespace). To change a value in another file given after this one, set it under the
# same section: rclpy applies the sections in the order they first appear. Written from the
# declarations by `python3 -m azimut_force_guide params-file` (copy it and edit the copy).
/**:
  ros__parameters:
    # Control rate = robot sample rate, Hz; dt = 1 / rate_hz. Range [1, 1000]. Read-only.
    rate_hz: 100.0
    # Wheel radius, m: wheel speed (m/s on CAN) -> wheel joint velocity (rad/s). Range [0.01, 1].
    # Read-only.
    wheel_radius_m: 0.0762
    # Wheel encoder counts per wheel revolution. Range [1, 1073741824]. Read-only.
    encoder_counts_per_rev: 60000
    # JointState names of the steering joints (front_left, rear_left, rear_right, front_right).
    # Read-only.
    steer_joint_names: ['front_left_steer_joint', 'rear_left_steer_joint', 'rear_right_steer_joint', 'front_right_steer_joint']
    # JointState names of the wheel joints (front_left, rear_left, rear_right, front_right).
    # Read-only.
    wheel_joint_names: ['front_left_wheel_joint', 'rear_left_wheel_joint', 'rear_right_wheel_joint', 'front_right_wheel_joint']
    # Frame of the integrated odometry pose. Read-only.
    odom_frame_id: 'odom'
    # Robot body frame (REP-103). Read-only.
    base_frame_id: 'base_link'
    # Period of /diagnostics, s. Range [0.05, 60]. Read-only.
    diagnostics_period_s: 1.0
    # x of the steering axes in base_link, m (front_left, rear_left, rear_right, front_right).
    # Range [-5, 5]. Read-only.
    wheel_x_m: [0.18195, -0.18195, -0.18195, 0.18195]
    # y of the steering axes in base_link, m (front_left, rear_left, rear_right, front_right).
    # Range [-5, 5]. Read-only.
    wheel_y_m: [0.18195, 0.18195, -0.18195, -0.18195]
    # Signed offset of each wheel contact along n_i from its steering axis, m; non-zero. Range
    # [-1, 1]. Read-only.
    wheel_contact_offset_m: [0.0875, 0.0875, -0.0875, -0.0875]
    # Speed of the fastest steering axis at velocity ratio 1, m/s: the scale of p in ICR_COMMAND,
    # which the firmware keeps its own copy of (wheels reach 1.47). Range [0.001, 1.47].
    # Read-only.
    max_wheel_speed_m_s: 0.5
/**/can_bridge:
  ros__parameters:
    # CAN channel: SocketCAN interface name (can0, vcan0) or virtual bus name. Read-only.
    can_interface: 'can0'
    # python-can interface type: 'socketcan' on the robot, 'virtual' in-process. Read-only.
    can_bus_type: 'socketcan'
    # DBC describing the protocol; '' for the installed config/azimut3.dbc. Read-only.
    dbc_file: ''
    # Socket receive buffer, bytes (SO_RCVBUFFORCE; small buffers lose frames under load). Range
    # [0, 1073741824]. Read-only.
    receive_buffer_bytes: 33554432
    # A command answers a sample read less than this ago; no command for this long -> stop
    # commands. Under 10 sample periods (the firmware's 100 ms watchdog at 100 Hz), so that the
    # bridge stops the robot first, s. Range [0.005, 1]. Read-only.
    command_timeout_s: 0.05
    # Rate of the stop commands the bridge sends on its own (timeout, e-stop), Hz. Range [1,
    # 1000]. Read-only.
    command_rate_hz: 100.0
    # Our source id in ESTOP frames. Range [0, 255]. Read-only.
    node_id: 16
    # A latched e-stop can be reset only when no latched ESTOP frame came for this long, s. Range
    # [0.05, 60]. Read-only.
    estop_release_s: 0.5
    # Samples over which samples lost on the bus (counter gaps) are counted. Range [10, 10000].
    # Read-only.
    sample_loss_window: 100
    # More samples lost than this fraction of the window holds the robot (a fault). Range [0,
    # 0.5]. Read-only.
    max_sample_loss_fraction: 0.05
    # An ICR_COMMAND from another node (a second master) holds the robot this long, s. Range [0.1,
    # 60]. Read-only.
    foreign_command_hold_s: 1.0
    # Configure and activate the (lifecycle) node at start; false: wait for a lifecycle manager or
    # `ros2 lifecycle set`. Read-only.
    autostart: true
/**/force_guide:
  ros__parameters:
    # Dead-zone half width on the DEA torques, N m (stage 1). Range [0, 10].
    torque_deadband_nm: 0.1
    # Order of the Chebyshev type I torque low-pass (stage 2). Range [1, 10].
    filter_order: 4
    # Pass-band ripple of the torque low-pass, dB (stage 2). Range [0.01, 10].
    filter_ripple_db: 0.5
    # Pass-band edge of the torque low-pass, Hz; below rate_hz / 2 (stage 2). Range [0.01, 500].
    filter_cutoff_hz: 5.0
    # Virtual mass M_t of the admittance, kg. Range [0.1, 1000].
    translational_mass_kg: 10.0
    # Virtual translational damping D_t, N s/m. Range [0.01, 1000].
    translational_damping_n_s_per_m: 9.0
    # Virtual yaw inertia J, kg m^2. Range [0.01, 1000].
    rotational_inertia_kg_m2: 5.0
    # Virtual yaw damping D_r, N m s/rad. Range [0.01, 1000].
    rotational_damping_n_m_s_per_rad: 30.0
    # Nearest allowed ICR on the y axis (Mode 1), m; AZIMUT-3 cannot go below about 0.364. Range
    # [0.01, 1000].
    min_icr_distance_m: 0.5
    # Start enabled (true) or disabled until ~/enable (false, the safe default). Read-only.
    auto_enable: false
    # No complete sample for this long is a fault (stale input), s. Range [0.001, 5].
    input_timeout_s: 0.05
    # Relative deviation of the measured sample rate from rate_hz that is a fault. Range [0.01,
    # 10].
    rate_tolerance: 0.3
    # Samples over which the sample rate is measured. Range [2, 10000].
    rate_window_samples: 50
