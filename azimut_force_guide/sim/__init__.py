"""A simulated AZIMUT-3 on the CAN bus and a simulated pushing user (numpy, no ROS)."""
