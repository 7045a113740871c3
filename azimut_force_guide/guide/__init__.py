"""The force-guide node's decisions, free of ROS: supervision and command output."""
