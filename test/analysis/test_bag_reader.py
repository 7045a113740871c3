"""Reading a trial bag: hand-made bags (written here with rosbags, no ROS) with known values."""

import math

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from azimut_force_guide.analysis.bag_reader import read_trial_bag
from azimut_force_guide.errors import AzimutError

STORE = get_typestore(Stores.ROS2_JAZZY)
T = STORE.types
T0_NS = 1_700_000_000_000_000_000


def header(ns: int, frame: str = 'base_link'):
    stamp = T['builtin_interfaces/msg/Time'](sec=ns // 10**9, nanosec=ns % 10**9)
    return T['std_msgs/msg/Header'](stamp=stamp, frame_id=frame)


def vector(x=0.0, y=0.0, z=0.0):
    return T['geometry_msgs/msg/Vector3'](x=x, y=y, z=z)


def wrench(ns, fx, fy, tz):
    inner = T['geometry_msgs/msg/Wrench'](force=vector(fx, fy), torque=vector(z=tz))
    return T['geometry_msgs/msg/WrenchStamped'](header=header(ns), wrench=inner)


def odometry(ns, x, y, yaw, v, w):
    g = T
    pose = g['geometry_msgs/msg/Pose'](
        position=g['geometry_msgs/msg/Point'](x=x, y=y, z=0.0),
        orientation=g['geometry_msgs/msg/Quaternion'](
            x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
        ),
    )
    twist = g['geometry_msgs/msg/Twist'](linear=vector(v), angular=vector(z=w))
    return g['nav_msgs/msg/Odometry'](
        header=header(ns, 'odom'),
        child_frame_id='base_link',
        pose=g['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=np.zeros(36)),
        twist=g['geometry_msgs/msg/TwistWithCovariance'](twist=twist, covariance=np.zeros(36)),
    )


def write_bag(path, messages, storage=StoragePlugin.MCAP):
    """messages: (topic, msgtype, message), written in order, 10 ms apart."""
    with Writer(path, version=8, storage_plugin=storage) as writer:
        connections = {}
        for i, (topic, msgtype, message) in enumerate(messages):
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=STORE)
            data = STORE.serialize_cdr(message, msgtype)
            writer.write(connections[topic], T0_NS + i * 10_000_000, data)


@pytest.mark.parametrize('storage', [StoragePlugin.MCAP, StoragePlugin.SQLITE3])
def test_values_times_and_yaw_come_back(tmp_path, storage):
    messages = []
    for i in range(10):
        ns = T0_NS + i * 10_000_000
        messages += [
            ('/applied_wrench', 'geometry_msgs/msg/WrenchStamped', wrench(ns, i, -i, 0.1 * i)),
            ('/handle_wrench', 'geometry_msgs/msg/WrenchStamped', wrench(ns, 2 * i, 0.0, 0.0)),
            ('/odom', 'nav_msgs/msg/Odometry', odometry(ns, 0.01 * i, 0.0, 0.0, 0.2, 0.0)),
            (
                '/sim/ground_truth/odom',
                'nav_msgs/msg/Odometry',
                odometry(ns, 0, 0.01 * i, 2.5, 0, 0),
            ),
        ]
    path = tmp_path / 'bag'
    write_bag(path, messages, storage)
    data = read_trial_bag(path)
    np.testing.assert_allclose(data.estimated_wrench.t_s, np.arange(10) * 0.01, atol=1e-9)
    np.testing.assert_allclose(data.estimated_wrench.values[:, 0], np.arange(10))
    np.testing.assert_allclose(data.estimated_wrench.values[:, 1], -np.arange(10))
    np.testing.assert_allclose(data.estimated_wrench.values[:, 2], 0.1 * np.arange(10))
    np.testing.assert_allclose(data.measured_wrench.values[:, 0], 2 * np.arange(10))
    np.testing.assert_allclose(data.true_pose.values[:, 2], 2.5)  # yaw from the quaternion
    np.testing.assert_allclose(data.odom_twist.values[:, 0], 0.2)
    assert len(data.command_twist) == 0 and data.course is None and data.guide_faults is None
    assert data.path is data.true_pose  # ground truth wins over odometry
    np.testing.assert_allclose(data.push.values[:, 0], 2 * np.arange(10))  # the handle sensor


def test_a_robot_bag_uses_odometry_and_the_estimate(tmp_path):
    messages = [
        ('/applied_wrench', 'geometry_msgs/msg/WrenchStamped', wrench(T0_NS, 3.0, 4.0, 0.0)),
        ('/odom', 'nav_msgs/msg/Odometry', odometry(T0_NS, 1.0, 0.0, 0.0, 0.0, 0.0)),
    ]
    write_bag(tmp_path / 'bag', messages)
    data = read_trial_bag(tmp_path / 'bag')
    assert data.path is data.odom_pose
    assert data.push.values[0, 0] == pytest.approx(5.0)


def test_not_a_bag_and_a_bag_without_the_trial(tmp_path):
    with pytest.raises(AzimutError, match='cannot read the bag'):
        read_trial_bag(tmp_path / 'nothing')
    chatter = T['std_msgs/msg/String'](data='hello')
    write_bag(tmp_path / 'other', [('/chatter', 'std_msgs/msg/String', chatter)])
    with pytest.raises(AzimutError, match='none of the trial topics'):
        read_trial_bag(tmp_path / 'other')
