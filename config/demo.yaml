# What the simulated demo (python3 -m azimut_force_guide demo) sets on top of azimut3.yaml, for
# every node. Read by the demo only; on the robot use azimut3.yaml.
/**:
  ros__parameters:
    auto_enable: true          # the simulated user has no enable button; at the goal it
                               # switches guidance off through /force_guide/enable
    # Virtual machines stall whole processes for 40-250 ms; the robot PC does not. With the
    # robot's values (0.05 s, 30 % over 50 samples) such a stall is a fault here.
    input_timeout_s: 0.3
    rate_tolerance: 0.5
    rate_window_samples: 100

# The simulated robot has plausible per-wheel propulsion loops: the force guide runs the
# robot configuration (the commented section of azimut3.yaml), not the paper's pipeline.
force_guide:
  ros__parameters:
    # --- Issue 12: the robot configuration (bench/control_quality.py measures it) ----------
    # The paper's pipeline closes the loop through the robot's own inertia (the DEAs sense
    # F_user - M a) with the Chebyshev's 86-107 ms delay: with plain per-wheel velocity loops it
    # oscillates at 3-4 Hz. These stages take the inertia out and the delay down; each is off
    # (the paper's pipeline) unless set here.
    torque_deadband_nm: 0.01                # the tare removes the offsets; the band only hides noise
    torque_tare_samples: 20                 # 0.2 s at enable, hands off (input held at zero)
    torque_tare_limit_nm: 0.15              # friction-sized: a hand at enable is not tared away
    filter_type: butterworth                # 2nd order at 12 Hz: about 20 ms of delay
    filter_order: 2
    filter_cutoff_hz: 12.0
    translational_mass_kg: 30.0             # stable with 0-34 kg of payload left in the loop
    translational_damping_n_s_per_m: 30.0   # 4.5 N at 0.15 m/s, the paper users' effort
    rotational_inertia_kg_m2: 2.0
    compensation_mass_min_kg: 35.0          # the empty robot: the admittance input gets + 35 a
    compensation_mass_max_kg: 69.0          # with the 34 kg payload (hands-off detection band)
    compensation_inertia_min_kg_m2: 1.2
    compensation_inertia_max_kg_m2: 2.4
    compensation_lag_s: 0.02                # DEA elastic lag less half a sample: measure it
    hands_off_force_n: 1.5                  # hands off: below 1.5 N and 0.6 N m for 0.3 s ...
    hands_off_torque_nm: 0.6
    hands_off_time_s: 0.3
    hands_on_force_n: 2.5                   # ... hands on: above 2.5 N or 0.9 N m for 0.25 s
    hands_on_torque_nm: 0.9
    hands_on_time_s: 0.25
    hands_off_explained_rate: 0.5           # quiet only thanks to the band: takes 0.6 s
    hands_off_lag_max_s: 0.1                # the detection tolerates any DEA lag in 0.02-0.1 s
    hands_off_yaw_reading_nm_s_per_rad: 30.0
    hands_off_damping_n_s_per_m: 300.0      # hands off: zero input, stop at <= 0.3 m/s^2
    hands_off_rotational_damping_n_m_s_per_rad: 90.0
    hands_off_deceleration_m_s2: 0.3
