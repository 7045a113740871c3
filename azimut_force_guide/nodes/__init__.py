"""ROS 2 nodes: thin wiring of the ROS-free core, protocol and bridge logic to topics."""
