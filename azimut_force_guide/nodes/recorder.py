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
Record the trial's topics into a rosbag2 (MCAP), written with rosbags: no rosbag2 needed.

The messages are recorded as they arrive, serialized (raw subscriptions: no deserialisation on
the way), stamped with the receive time like ``ros2 bag record`` does. ``ros2 bag play`` and
``ros2 bag info`` on a robot PC read the result, and so does ``analyze``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
import os
import threading
import time

from azimut_force_guide.errors import AzimutError
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool

__all__ = ['TRIAL_TOPICS', 'BagRecorderNode', 'RecordedTopic']


@dataclass(frozen=True)
class RecordedTopic:
    """A topic to record: absolute name, message class, latched or not."""

    name: str
    message_type: type
    latched: bool = False

    @property
    def type_name(self) -> str:
        """'sensor_msgs/msg/JointState' for sensor_msgs.msg.JointState."""
        return f'{self.message_type.__module__.split(".")[0]}/msg/{self.message_type.__name__}'


# What the bridge, the force guide and the simulator publish (README: "The nodes").
TRIAL_TOPICS: tuple[RecordedTopic, ...] = (
    RecordedTopic('/joint_states', JointState),
    RecordedTopic('/odom', Odometry),
    RecordedTopic('/handle_wrench', WrenchStamped),
    RecordedTopic('/estop', Bool, latched=True),
    RecordedTopic('/robot_fault', DiagnosticStatus, latched=True),
    RecordedTopic('/diagnostics', DiagnosticArray),
    RecordedTopic('/icr_command', PointStamped),
    RecordedTopic('/applied_wrench', WrenchStamped),
    RecordedTopic('/cmd_twist', TwistStamped),
    RecordedTopic('/sim/ground_truth/odom', Odometry),
    RecordedTopic('/sim/course', Path, latched=True),
)

# Keep-last 1000, reliable: a recorder must not drop what a slow disk delays. The latched
# topics too: their publishers keep their last message for late joiners (depth 1), but a
# reader of depth 1 keeps only the newest of changes that came while the executor was busy
# (an e-stop latched and released: the release alone was recorded, measured).
_RECORD_QOS = QoSProfile(depth=1000)
_RECORD_LATCHED_QOS = QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL)
_UNSET = QosTime(0, 0)


def _offered_qos(latched: bool) -> list[Qos]:
    return [
        Qos(
            QosHistory.KEEP_LAST,
            10 if not latched else 1,
            QosReliability.RELIABLE,
            QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
            _UNSET,
            _UNSET,
            QosLiveliness.AUTOMATIC,
            _UNSET,
            False,
        )
    ]


class BagRecorderNode(Node):
    """
    Subscribes to topics and writes every message into a new rosbag2 folder (MCAP).

    Args:
        bag_path: The bag folder to create; it must not exist (a trial is never overwritten).
        topics: What to record (default: TRIAL_TOPICS).

    """

    def __init__(
        self,
        bag_path: str | os.PathLike,
        topics: Iterable[RecordedTopic] = TRIAL_TOPICS,
        node_name: str = 'trial_recorder',
        **node_kwargs,
    ) -> None:
        super().__init__(node_name, **node_kwargs)
        self.bag_path = os.fspath(bag_path)
        if os.path.exists(self.bag_path):
            raise AzimutError(f'{self.bag_path}: already exists; a bag is never overwritten')
        self._writer = Writer(self.bag_path, version=8, storage_plugin=StoragePlugin.MCAP)
        typestore = get_typestore(Stores.ROS2_JAZZY)
        try:
            self._writer.open()
        except (OSError, WriterError) as error:
            # WriterError: the folder appeared since the check above (or a dangling symlink).
            raise AzimutError(f'{self.bag_path}: cannot create the bag: {error}') from error
        self._lock = threading.Lock()
        self._closed = False
        self.error = ''  # why the recording stopped early ('' while it goes on)
        self.counts: dict[str, int] = {}
        self.latest: dict[str, bytes] = {}
        self.topics = tuple(topics)
        for topic in self.topics:
            connection = self._writer.add_connection(
                topic.name,
                topic.type_name,
                typestore=typestore,
                offered_qos_profiles=_offered_qos(topic.latched),
            )
            self.counts[topic.name] = 0
            self.create_subscription(
                topic.message_type,
                topic.name,
                self._writer_for(topic.name, connection),
                _RECORD_LATCHED_QOS if topic.latched else _RECORD_QOS,
                raw=True,
            )

    def _writer_for(self, name: str, connection):
        def record(serialized: bytes) -> None:
            with self._lock:
                if self._closed or self.error:
                    return
                try:
                    self._writer.write(connection, time.time_ns(), serialized)
                except (OSError, WriterError) as error:
                    # A full disk, an I/O error: raised out of here it would end the executor's
                    # spin, and every node on it (one process: the robot's too). Said once; the
                    # trial's owner (the demo) stops on it.
                    self.error = f'{self.bag_path}: recording stopped: {error}'
                    self.get_logger().error(self.error)
                    return
                self.counts[name] += 1
                self.latest[name] = serialized

        return record

    def publishers_ready(self, names: Iterable[str]) -> bool:
        """Tell whether each named topic has a publisher (discovery is done for them)."""
        return all(self.count_publishers(name) > 0 for name in names)

    def close(self) -> None:
        """Finish the bag (metadata.yaml, MCAP summary); idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                self._writer.close()
            except (OSError, WriterError) as error:
                first = f'{self.error}; ' if self.error else ''
                raise AzimutError(
                    f'{first}{self.bag_path}: cannot finish the bag: {error}'
                ) from error
            if self.error:
                raise AzimutError(self.error)
