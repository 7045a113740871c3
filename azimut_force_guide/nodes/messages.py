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

"""The ROS messages of the nodes, made from the ROS-free records (one function per message)."""

from __future__ import annotations

from collections.abc import Sequence
import math

from azimut_force_guide.bridge.bridge import JointSample
from azimut_force_guide.bridge.odometry import OdometryUpdate
from azimut_force_guide.diagnostics import Status
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from sensor_msgs.msg import JointState

__all__ = [
    'JointStateReader',
    'command_message',
    'diagnostic_array',
    'diagnostic_status',
    'joint_state',
    'odometry',
    'stamp_ns_from_msg',
    'time_msg',
    'twist',
    'wrench',
]

_LEVELS = {
    0: DiagnosticStatus.OK,
    1: DiagnosticStatus.WARN,
    2: DiagnosticStatus.ERROR,
    3: DiagnosticStatus.STALE,
}


def time_msg(stamp_ns: int) -> Time:
    """Make a builtin_interfaces/Time from integer nanoseconds (exact)."""
    seconds, nanoseconds = divmod(int(stamp_ns), 1_000_000_000)
    return Time(sec=seconds, nanosec=nanoseconds)


def stamp_ns_from_msg(stamp: Time) -> int:
    """Read a builtin_interfaces/Time as integer nanoseconds (exact)."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def joint_state(sample: JointSample, names: Sequence[str], frame_id: str) -> JointState:
    """Make the JointState of a sample: the steering joints, then the wheel joints."""
    message = JointState()
    message.header.stamp = time_msg(sample.stamp_ns)
    message.header.frame_id = frame_id
    message.name = list(names)
    steer = sample.steer
    message.position = [s.steer_angle_rad for s in steer] + list(sample.wheel_position_rad)
    message.velocity = [s.steer_rate_rad_s for s in steer] + list(sample.wheel_velocity_rad_s)
    message.effort = [s.torque_nm for s in steer] + [0.0] * len(steer)
    return message


def odometry(update: OdometryUpdate, odom_frame_id: str, base_frame_id: str) -> Odometry:
    """Make the Odometry of a fit: pose integrated, twist with the fit's covariance."""
    message = Odometry()
    message.header.stamp = time_msg(round(update.stamp_s * 1e9))
    message.header.frame_id = odom_frame_id
    message.child_frame_id = base_frame_id
    pose = update.pose
    message.pose.pose.position.x = pose.x_m
    message.pose.pose.position.y = pose.y_m
    message.pose.pose.orientation.z = math.sin(pose.yaw_rad / 2.0)
    message.pose.pose.orientation.w = math.cos(pose.yaw_rad / 2.0)
    # Dead reckoning: the pose's uncertainty grows without bound; planar only.
    message.pose.covariance = np.diag([1e-2, 1e-2, 1e6, 1e6, 1e6, 1e-2]).flatten().tolist()
    v_x, v_y, w = update.fit.twist
    message.twist.twist.linear.x = float(v_x)
    message.twist.twist.linear.y = float(v_y)
    message.twist.twist.angular.z = float(w)
    covariance = np.diag([0.0, 0.0, 1e6, 1e6, 1e6, 0.0])
    planar = [0, 1, 5]
    covariance[np.ix_(planar, planar)] = update.fit.covariance
    message.twist.covariance = covariance.flatten().tolist()
    return message


def _stamped(kind, stamp_ns: int, frame_id: str):
    message = kind()
    message.header.stamp = time_msg(stamp_ns)
    message.header.frame_id = frame_id
    return message


def wrench(
    stamp_ns: int, frame_id: str, force_x_n: float, force_y_n: float, torque_z_nm: float
) -> WrenchStamped:
    """Make a planar WrenchStamped."""
    message = _stamped(WrenchStamped, stamp_ns, frame_id)
    message.wrench.force.x = float(force_x_n)
    message.wrench.force.y = float(force_y_n)
    message.wrench.torque.z = float(torque_z_nm)
    return message


def twist(stamp_ns: int, frame_id: str, velocity_m_s: float, yaw_rate_rad_s: float):
    """Make a planar TwistStamped (forward velocity and yaw rate)."""
    message = _stamped(TwistStamped, stamp_ns, frame_id)
    message.twist.linear.x = float(velocity_m_s)
    message.twist.angular.z = float(yaw_rate_rad_s)
    return message


def command_message(
    stamp_ns: int, frame_id: str, icr_x: float, icr_z: float, velocity_ratio: float
) -> PointStamped:
    """Make the ICR command message: point.x = X, point.z = Z, point.y = p (README)."""
    message = _stamped(PointStamped, stamp_ns, frame_id)
    message.point.x = float(icr_x)
    message.point.y = float(velocity_ratio)
    message.point.z = float(icr_z)
    return message


def diagnostic_status(status: Status) -> DiagnosticStatus:
    """Make a DiagnosticStatus from a ROS-free Status."""
    return DiagnosticStatus(
        level=_LEVELS[status.level],
        name=status.name,
        message=status.message,
        hardware_id=status.hardware_id,
        values=[KeyValue(key=k, value=v) for k, v in status.values],
    )


def diagnostic_array(stamp, statuses: Sequence[Status]) -> DiagnosticArray:
    """Make a DiagnosticArray of ROS-free statuses, stamped with a ROS time message."""
    array = DiagnosticArray()
    array.header.stamp = stamp
    array.status = [diagnostic_status(s) for s in statuses]
    return array


class JointStateReader:
    """
    Reads the bridge's sensor_msgs/JointState into the arrays the force guide takes.

    The joints are found by name (the index is cached per name list). A message that lacks a
    steering joint, or whose effort or position arrays are short, reads as NaN: a sample the
    guide cannot read is a fault, never a guess. Steer rates and wheel speeds (velocity of
    the wheel joints times the wheel radius) are None when the message does not carry them.

    Args:
        steer_names: The steering joints, wheels 0..3.
        wheel_names: The wheel joints, wheels 0..3.
        wheel_radius_m: Wheel radius (rad/s -> m/s).

    """

    def __init__(
        self, steer_names: Sequence[str], wheel_names: Sequence[str], wheel_radius_m: float
    ) -> None:
        self._steer_names = list(steer_names)
        self._wheel_names = list(wheel_names)
        self._wheel_radius_m = wheel_radius_m
        self._key: tuple[str, ...] | None = None
        self._steer: np.ndarray | None = None
        self._wheel: np.ndarray | None = None

    def _index(self, names: Sequence[str]) -> None:
        key = tuple(names)
        if key == self._key:
            return
        self._key = key
        lookup = {name: k for k, name in enumerate(key)}
        steer = [lookup.get(n) for n in self._steer_names]
        wheel = [lookup.get(n) for n in self._wheel_names]
        self._steer = None if None in steer else np.array(steer)
        self._wheel = None if None in wheel else np.array(wheel)

    def read(self, message: JointState) -> tuple[int, np.ndarray, np.ndarray, object, object]:
        """
        Read one message.

        Returns:
            (stamp ns, torque N m, steer angle rad, steer rate rad/s or None, wheel speed m/s
            or None).

        """
        self._index(message.name)
        count = len(message.name)
        stamp = stamp_ns_from_msg(message.header.stamp)
        steer = self._steer
        if steer is None or len(message.effort) < count or len(message.position) < count:
            nan = np.full(len(self._steer_names), np.nan)
            return stamp, nan, nan, None, None
        torque = np.asarray(message.effort)[steer]
        angle = np.asarray(message.position)[steer]
        if len(message.velocity) < count:
            return stamp, torque, angle, None, None
        velocity = np.asarray(message.velocity)
        wheel_speed = (
            velocity[self._wheel] * self._wheel_radius_m if self._wheel is not None else None
        )
        return stamp, torque, angle, velocity[steer], wheel_speed
