# What the simulated demo (python3 -m azimut_force_guide demo) sets on top of azimut3.yaml. Read
# by the demo only; on the robot use azimut3.yaml. The sections are azimut3.yaml's: rclpy
# applies the sections of all files in the order they first appear, so a value overrides the
# shipped one only under the same section.
/**/force_guide:
  ros__parameters:
    auto_enable: true          # the simulated user has no enable button; at the goal it
                               # switches guidance off through /force_guide/enable
    # Virtual machines stall whole processes for 40-250 ms; the robot PC does not. With the
    # robot's values (0.05 s, 30 % over 50 samples) such a stall is a fault here. (A demo in
    # --lockstep runs on the simulated clock and needs none of this.)
    input_timeout_s: 0.3
    rate_tolerance: 0.5
    rate_window_samples: 100

# The simulated user walks at the paper's users' pace and lets go of the handle once on the
# way (3 s, then takes it again), so that the summary measures the stop and the drift.
/**/azimut3_sim:
  ros__parameters:
    user_cruise_speed_m_s: 0.18
    user_release_at_s: 12.0
    user_release_for_s: 3.0
