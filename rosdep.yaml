# rosdep rules for the keys of package.xml that ros/rosdistro's rosdep/python.yaml lacked in
# the versions checked (2026-12): rosdep reads this file once it is listed as a source, see
# README "Build, test, run". Where the default source defines a key too, it resolves there
# first, to the same pip package.
python3-rosbags-pip:
  debian:
    pip:
      packages: [rosbags]
  ubuntu:
    pip:
      packages: [rosbags]
