# The course of the paper's trials (Fig. 12): from (0, 0) to (0, 5) m, around an obstacle and
# through a tight turn. World frame x right, y ahead (the figure's frame); the robot starts at
# (0, 0) facing +y. Waypoints read off the figure, m.
name: paper_fig12
start_yaw_rad: 1.5707963267948966
waypoints:
  - [0.0, 0.0]
  - [0.0, 1.0]
  - [0.45, 1.7]       # around the obstacle at (0, 2.0)
  - [0.45, 2.4]
  - [0.0, 3.0]
  - [-0.5, 3.6]       # the tight turn
  - [-0.5, 4.2]
  - [0.0, 5.0]
obstacle: [0.0, 2.0, 0.25]   # centre x, y and radius, m (for the plot)
