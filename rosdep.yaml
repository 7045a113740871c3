# rosdep rules for the keys of package.xml that ros/rosdistro does not define (checked in its
# rosdep/python.yaml): rosdep reads this file once it is listed as a source, see README
# "Build, test, run". A key ros/rosdistro defines as well resolves through the default source
# first, to the same pip package.
python3-rosbags-pip:
  debian:
    pip:
      packages: [rosbags]
  ubuntu:
    pip:
      packages: [rosbags]
