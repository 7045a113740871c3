# An S bend: turn left, then right, 6 m.
name: s_bend
start_yaw_rad: 1.5707963267948966
waypoints:
  - [0.0, 0.0]
  - [0.0, 1.0]
  - [-0.8, 2.2]
  - [-0.8, 3.2]
  - [0.0, 4.4]
  - [0.0, 5.5]
