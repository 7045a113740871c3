"""Trial analysis: read a trial (rosbag2 or CAN log), summarise it, plot it like the paper."""
