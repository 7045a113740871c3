# A straight 4 m corridor: the simplest trial (steady push, no turn).
name: straight_4m
start_yaw_rad: 1.5707963267948966
waypoints:
  - [0.0, 0.0]
  - [0.0, 4.0]
