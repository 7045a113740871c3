# The parameters of the azimut_force_guide nodes on AZIMUT-3, every one with its unit and range:
#     ros2 launch azimut_force_guide force_guide.launch.py params_file:=THIS_FILE
# Parameters several nodes declare are set once, under /**; each node's own under /**/<node>
# (any namespace). To change a value in another file given after this one, set it under the
# same section: rclpy applies the sections in the order they first appear. Written from the
# declarations by `python3 -m azimut_force_guide params-file` (copy it and edit the copy).
/**:
  ros__parameters:
    # CAN channel: SocketCAN interface name (can0, vcan0) or virtual bus name. Read-only.
    can_interface: 'can0'
    # python-can interface type: 'socketcan' on the robot, 'virtual' in-process. Read-only.
    can_bus_type: 'socketcan'
    # Control rate = robot sample rate, Hz; dt = 1 / rate_hz. Range [1, 1000]. Read-only.
    rate_hz: 100.0
    # Wheel radius, m: wheel speed (m/s on CAN) -> wheel joint velocity (rad/s). Range [0.01, 1].
    # Read-only.
    wheel_radius_m: 0.0762
    # Samples over which lost samples are counted (the bridge: counter gaps on the bus; the guide:
    # gaps in the stamps it gets). Range [10, 10000]. Read-only.
    sample_loss_window: 100
    # More samples lost than this fraction of the window holds the robot (a fault). Range [0,
    # 0.5]. Read-only.
    max_sample_loss_fraction: 0.05
    # x of the steering axes in base_link, m (front_left, rear_left, rear_right, front_right).
    # Range [-5, 5]. Read-only.
    wheel_x_m: [0.18195, -0.18195, -0.18195, 0.18195]
    # y of the steering axes in base_link, m (front_left, rear_left, rear_right, front_right).
    # Range [-5, 5]. Read-only.
    wheel_y_m: [0.18195, 0.18195, -0.18195, -0.18195]
    # Signed offset d_i of each wheel contact along n_i from its steering axis, m; non-zero (the
    # DEA torque is the ground force times this lever arm). Range [-1, 1]. Read-only.
    wheel_contact_offset_m: [0.0875, 0.0875, -0.0875, -0.0875]
    # JointState names of the steering joints (front_left, rear_left, rear_right, front_right).
    # Read-only.
    steer_joint_names: ['front_left_steer_joint', 'rear_left_steer_joint', 'rear_right_steer_joint', 'front_right_steer_joint']
    # JointState names of the wheel joints (front_left, rear_left, rear_right, front_right).
    # Read-only.
    wheel_joint_names: ['front_left_wheel_joint', 'rear_left_wheel_joint', 'rear_right_wheel_joint', 'front_right_wheel_joint']
    # Robot body frame (REP-103). Read-only.
    base_frame_id: 'base_link'
    # Period of /diagnostics, s. Range [0.05, 60]. Read-only.
    diagnostics_period_s: 1.0
    # Speed of the fastest steering axis at velocity ratio 1, m/s: the scale of p in ICR_COMMAND,
    # which the firmware keeps its own copy of (wheels reach 1.47). Range [0.001, 1.47].
    # Read-only.
    max_wheel_speed_m_s: 0.5
/**/can_bridge:
  ros__parameters:
    # DBC describing the protocol; '' for the installed config/azimut3.dbc. Read-only.
    dbc_file: ''
    # Socket receive buffer, bytes (SO_RCVBUFFORCE; small buffers lose frames under load). Range
    # [0, 1073741824]. Read-only.
    receive_buffer_bytes: 33554432
    # A command answers a sample taken less than this ago (its age when the bridge read it, from
    # its first frame's receive stamp, and the time since); no command for this long -> stop
    # commands. Under 10 sample periods (the firmware's 100 ms watchdog at 100 Hz), so that the
    # bridge stops the robot first, s. Range [0.005, 1]. Read-only.
    command_timeout_s: 0.05
    # Rate of the stop commands the bridge sends on its own (timeout, e-stop), Hz. Range [1,
    # 1000]. Read-only.
    command_rate_hz: 100.0
    # Wheel encoder counts per wheel revolution. Range [1, 1073741824]. Read-only.
    encoder_counts_per_rev: 60000
    # Our source id in ESTOP frames. Range [0, 255]. Read-only.
    node_id: 16
    # A latched e-stop can be reset only when no latched ESTOP frame came for this long, s. Range
    # [0.05, 60]. Read-only.
    estop_release_s: 0.5
    # An ICR_COMMAND from another node (a second master), a second publisher of icr_command or a
    # second moving answer to one sample (a second commander), or a frame of the robot that
    # contradicts another of its wheel and sample or comes for a sample older than the newest (a
    # second sender), holds the robot this long, s. Range [0.1, 60]. Read-only.
    foreign_command_hold_s: 1.0
    # A wheel whose reported speed differs from its encoder's advance by more than this, on the
    # mean of wheel_speed_window_samples wheel sets, holds the robot (a speed sensor fault), m/s.
    # Range [0.005, 2]. Read-only.
    wheel_speed_tolerance_m_s: 0.05
    # Wheel sets (one a period; fewer when frames are lost) over which a wheel speed is compared
    # with its encoder. Range [1, 1000]. Read-only.
    wheel_speed_window_samples: 10
    # No ROBOT_STATUS frame (10 Hz) for this long (from the first sample while none has come)
    # holds the robot: its fault and e-stop states are unknown, s. Range [0.15, 60]. Read-only.
    robot_status_timeout_s: 0.35
    # Frame of the integrated odometry pose. Read-only.
    odom_frame_id: 'odom'
    # Configure and activate the (lifecycle) node at start; false: wait for a lifecycle manager or
    # `ros2 lifecycle set`. Read-only.
    autostart: true
/**/force_guide:
  ros__parameters:
    # Dead-zone half width on the DEA torques, N m (stage 1). Range [0, 10]. (Robot: the tare
    # removes the offsets; declared default 0.1.)
    torque_deadband_nm: 0.01
    # Order of the torque low-pass (stage 2). Range [1, 10]. (Robot: with filter_type butterworth;
    # declared default 4.)
    filter_order: 2
    # Pass-band ripple of the Chebyshev torque low-pass, dB (stage 2). Range [0.01, 10].
    filter_ripple_db: 0.5
    # Pass-band edge of the torque low-pass, Hz; below rate_hz / 2, and high enough for the filter
    # to settle within 1.5 s of a release (stage 2). Range [0.01, 500]. (Robot: with filter_type
    # butterworth; declared default 5.0.)
    filter_cutoff_hz: 12.0
    # Virtual mass M_t of the admittance, kg. Range [0.1, 1000]. (Robot: gain margin >= 1.25 on 11
    # of 12 plants with 0-34 kg of payload left in the loop; declared default 10.0.)
    translational_mass_kg: 30.0
    # Virtual translational damping D_t, N s/m (at least translational_mass_kg / 2 s). Range
    # [0.01, 1000]. (Robot: 4.5 N at 0.15 m/s, the paper users' effort; declared default 9.0.)
    translational_damping_n_s_per_m: 30.0
    # Virtual yaw inertia J, kg m^2. Range [0.01, 1000]. (Robot: with the yaw inertia
    # compensation; declared default 5.0.)
    rotational_inertia_kg_m2: 2.0
    # Virtual yaw damping D_r, N m s/rad (at least rotational_inertia_kg_m2 / 2 s). Range [0.01,
    # 1000].
    rotational_damping_n_m_s_per_rad: 30.0
    # Nearest allowed ICR on the y axis (Mode 1), m; beyond every steering axis's |y| (the wheels
    # reach their stops there); AZIMUT-3 cannot go below about 0.364. Range [0.01, 1000].
    min_icr_distance_m: 0.5
    # Live cap on the speed of the fastest steering axis, m/s (0: max_wheel_speed_m_s alone; above
    # it: no effect). Lowered while moving, the next sample brings the admittance state down to
    # it; p keeps its scale. Range [0, 1.47].
    speed_limit_m_s: 0.0
    # Torque low-pass: 'chebyshev' (the paper's, type I) or 'butterworth' (filter_cutoff_hz is
    # then its -3 dB frequency; filter_ripple_db unused). (Robot: about 20 ms of delay at 12 Hz;
    # declared default 'chebyshev'.)
    filter_type: 'butterworth'
    # Samples averaged at enable as the DEA offsets, subtracted afterwards; the input is held at
    # zero meanwhile (0 = no tare). Range [0, 1000]. Read-only. (Robot: 0.2 s at enable, hands
    # off; declared default 0.)
    torque_tare_samples: 20
    # Largest tare per wheel, N m: the DEA zero offsets and standing friction (a few hundredths);
    # a larger standing torque is clipped to it (MEASURE IT on the robot). Range [0, 10].
    # Read-only.
    torque_tare_limit_nm: 0.05
    # A tare whose offsets add up to a force above this, N, is a hand on the handle: refused, and
    # measured again (the robot stays still). Range [0, 100]. Read-only.
    torque_tare_max_force_n: 1.0
    # The same for the torque about z the offsets add up to, N m. Range [0, 50]. Read-only.
    torque_tare_max_torque_nm: 0.4
    # A tare in which a DEA torque moved by more than this, N m (mean of the first half against
    # the second), is a hand or a robot still settling: refused, measured again. Range [0, 10].
    # Read-only.
    torque_tare_steadiness_nm: 0.02
    # Inertia compensation: lightest plausible robot mass as the DEAs see it (the empty robot,
    # less the steering modules' own inertia), kg; the admittance input gets + M_min a (0 with
    # compensation_mass_max_kg 0 = off). Never above the seen mass: the rest of the inertia would
    # push the robot by itself (MEASURE IT on the robot). Range [0, 1000]. Read-only. (Robot: the
    # empty robot's weight, which the DEAs see in full only if the steering modules' own mass is
    # negligible (2 kg each over the contact: 27 kg seen); measure it; declared default 0.0.)
    compensation_mass_min_kg: 35.0
    # Heaviest plausible robot mass (with payload), kg: hands-off detection explains away the
    # inertia of any mass in [min, max]. Range [0, 1000]. Read-only. (Robot: with the paper's 34
    # kg payload; declared default 0.0.)
    compensation_mass_max_kg: 69.0
    # Inertia compensation: lightest plausible yaw inertia, kg m^2. Range [0, 1000]. Read-only.
    # (Robot: the empty robot; declared default 0.0.)
    compensation_inertia_min_kg_m2: 1.2
    # Heaviest plausible yaw inertia, kg m^2 (0 with min 0 = no yaw compensation). Range [0,
    # 1000]. Read-only. (Robot: with the payload on the deck; declared default 0.0.)
    compensation_inertia_max_kg_m2: 2.4
    # First-order lag on the odometry accelerations, s: the DEA elastic lag less half a sample
    # (measure it from the DEAs' step response). Range [0, 1]. Read-only.
    compensation_lag_s: 0.02
    # Hands-off detection: compensated force below this ... N (0 = no detection). Range [0, 100].
    # (Robot: hands off: below 1.5 N and 0.6 N m for 0.3 s; declared default 0.0.)
    hands_off_force_n: 1.5
    # ... and torque below this, N m . Range [0, 100].
    hands_off_torque_nm: 0.6
    # ... for this long, s: zero input and the hands-off dampings. Range [0, 10].
    hands_off_time_s: 0.3
    # A force above this, N (not below hands_off_force_n) . Range [1e-06, 100]. (Robot: hands on:
    # above 2.5 N or 0.9 N m for 0.25 s; declared default 3.0.)
    hands_on_force_n: 2.5
    # ... or a torque above this, N m . Range [1e-06, 100]. (Robot: see hands_on_force_n; declared
    # default 1.2.)
    hands_on_torque_nm: 0.9
    # ... for this long, s, is a hand again. Range [0, 10]. (Robot: see hands_on_force_n; declared
    # default 0.0.)
    hands_on_time_s: 0.25
    # Rate of the hands-off time while only the inertia band makes the wrench quiet (1 = as fast;
    # a light push while slowing looks like a payload). Range [0, 1]. (Robot: quiet only thanks to
    # the mass band: the timer runs at half rate; declared default 1.0.)
    hands_off_explained_rate: 0.5
    # Hands-off detection also explains away inertia delayed by this DEA lag, s (0 = only
    # compensation_lag_s). Range [0, 1]. (Robot: tolerates any DEA lag in 0.02-0.1 s; declared
    # default 0.0.)
    hands_off_lag_max_s: 0.1
    # Hands-off detection explains away a torque reading of up to this times the yaw rate, in its
    # direction (the tyres of a yawing robot), N m s/rad (0 = not). Range [0, 1000]. (Robot: the
    # twist a yawing robot's tyres read; declared default 0.0.)
    hands_off_yaw_reading_nm_s_per_rad: 30.0
    # Translational damping while the handle is free, N s/m (at least translational_mass_kg / 0.5
    # s). Range [0.01, 10000]. (Robot: hands off: zero input, brake; declared default 90.0.)
    hands_off_damping_n_s_per_m: 300.0
    # Yaw damping while the handle is free, N m s/rad (at least rotational_inertia_kg_m2 / 0.5 s).
    # Range [0.01, 10000].
    hands_off_rotational_damping_n_m_s_per_rad: 90.0
    # Largest deceleration while the handle is free, m/s^2 (0 = as the damping gives; else at
    # least max_wheel_speed_m_s / 2 s). Range [0, 10]. (Robot: a braking a person walks along
    # with; declared default 0.0.)
    hands_off_deceleration_m_s2: 0.3
    # No complete sample for this long is a fault (stale input), s. Range [0.001, 5]. Read-only.
    input_timeout_s: 0.05
    # Relative deviation of the measured sample rate from rate_hz that is a fault. Range [0.01,
    # 0.5]. Read-only.
    rate_tolerance: 0.3
    # Samples over which the sample rate is measured; a re-enable after a fault needs this many
    # good samples since it, since the last sample that showed a problem and since the last
    # silence. Range [2, 10000]. Read-only.
    rate_window_samples: 50
    # Largest |DEA torque| a wheel can put on its steering axis; beyond is a broken reading (a
    # fault). Default: the tyre friction limit of the heaviest robot (0.8 x 69 kg x g / 4 at the
    # 0.0875 m contact offset: 11.8 N m) plus the patch scrub torque (1.2 N m), with margin; the
    # wire carries up to 32.767, N m. Range [0.1, 32.767]. Read-only.
    max_dea_torque_nm: 15.0
    # Mechanical steering range about forward (+-), rad. Range [0.1, 3.14159]. Read-only.
    steer_limit_rad: 1.5707963267948966
    # A steer angle beyond steer_limit_rad by more than this is a broken reading, rad. Range [0,
    # 0.5]. Read-only.
    steer_margin_rad: 0.05
    # Fastest change of a DEA torque (5 N m per 10 ms sample: a third of the range; the elastic
    # element cannot change faster); faster is a broken reading, N m/s. Range [1, 100000].
    # Read-only.
    max_torque_rate_nm_s: 500.0
    # Fastest change of a steer angle (several times the steering servo rate limit); faster is a
    # broken reading, rad/s. Range [0.1, 1000]. Read-only.
    max_steer_rate_rad_s: 10.0
    # A steer rate reading that differs from the steer angle's advance by more than this, on the
    # mean over steer_rate_window_s, is a broken reading (a fault). Recorded and synthetic logs:
    # at most 0.11 rad/s; the simulated robot: 0.22, rad/s. Range [0.05, 10]. Read-only.
    steer_rate_tolerance_rad_s: 1.0
    # Time over which a steer rate reading is compared with the steer angle (a lag of the reading
    # shows as its change times the lag over this), s. Range [0.01, 10]. Read-only.
    steer_rate_window_s: 0.1
    # Fastest change of the speed along its rolling direction of a steering axis, the wheel speed
    # reading plus its contact offset times its steer rate (steering an offset contact rolls the
    # wheel): the chassis's acceleration (the tyres' friction: 0.8 g at the centre, about as much
    # again from yaw at an axis) and the turn of the rolling direction (speed x steer rate: 1.5
    # m/s x 10 rad/s), 31 m/s^2, with margin. Faster is a broken reading, which the inertia
    # compensation would take for a push, m/s^2. Range [1, 10000]. Read-only.
    max_wheel_accel_m_s2: 40.0
    # A DEA torque reading bit-for-bit unchanged this many samples in a row is a stuck sensor (a
    # live load cell moves by an LSB far more often); 0: no check. Range [0, 100000]. Read-only.
    stuck_samples: 100
    # Start enabled (true) or disabled until ~/enable (false, the safe default). Read-only.
    auto_enable: false
    # The robot has a handle switch: take handle_contact (std_msgs/Bool) as the hands-off
    # detection (it then decides alone); a reading older than handle_contact_timeout_s is hands
    # off. Read-only.
    use_handle_contact: false
    # A handle_contact reading older than this counts as hands off (the robot brakes), s. Range
    # [0.01, 5]. Read-only.
    handle_contact_timeout_s: 0.1
