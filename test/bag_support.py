# Copyright 2026 The azimut_force_guide authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Hand-made rosbag2 files for the tests, written with rosbags alone (no ROS needed).

Every message is built here from the values a test states, so what a reader must find is known.
"""

from __future__ import annotations

import math

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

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


def diagnostics(ns, faults):
    values = [
        T['diagnostic_msgs/msg/KeyValue'](key='state', value='enabled'),
        T['diagnostic_msgs/msg/KeyValue'](key='faults', value=str(faults)),
    ]
    status = T['diagnostic_msgs/msg/DiagnosticStatus'](
        level=0, name='force_guide', message='', hardware_id='', values=values
    )
    return T['diagnostic_msgs/msg/DiagnosticArray'](header=header(ns), status=[status])


def twist(ns, v, w):
    inner = T['geometry_msgs/msg/Twist'](linear=vector(v), angular=vector(z=w))
    return T['geometry_msgs/msg/TwistStamped'](header=header(ns), twist=inner)
