# What the simulated demo (python3 -m azimut_force_guide demo) sets on top of azimut3.yaml, for
# every node. Read by the demo only; on the robot use azimut3.yaml.
/**:
  ros__parameters:
    auto_enable: true          # the simulated user has no enable button; at the goal it
                               # switches guidance off through /force_guide/enable
    input_timeout_s: 0.2       # VMs stall whole processes for 40-50 ms; the robot PC: 0.05
