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
