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
What each node is configured with: the ROS-free configs, and the node-level parameters.

Each node's parameters are the declared fields of one of these classes (nested configs
included): :data:`BridgeNodeConfig` for can_bridge, :data:`GuideNodeConfig` for force_guide,
:data:`SimulatorNodeConfig` for the simulated robot. A node declares
``parameter_fields.specs_of(its class)`` and builds its config with ``parameter_fields.build``.
ROS-free: the parameters file, the README's table and the offline tools read them too.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from azimut_force_guide.bridge.bridge import BridgeConfig
from azimut_force_guide.bridge.bus import echoes_own_frames
from azimut_force_guide.core.geometry import NUM_WHEELS, WHEEL_NAMES, WHEEL_ORDER, WheelEncoders
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.guide.supervisor import SafetyLimits
from azimut_force_guide.parameter_fields import check_fields, parameter, same_as
from azimut_force_guide.sim.user import UserParams

__all__ = [
    'BridgeNodeConfig',
    'CanLinkConfig',
    'GuideNodeConfig',
    'RosNames',
    'SimulatorNodeConfig',
]


class _Checked:
    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class CanLinkConfig(_Checked):
    """The CAN bus a node opens."""

    can_interface: str = parameter(
        'can0',
        'CAN channel: SocketCAN interface name (can0, vcan0) or virtual bus name',
        read_only=True,
    )
    can_bus_type: str = parameter(
        'socketcan',
        "python-can interface type: 'socketcan' on the robot, 'virtual' in-process",
        read_only=True,
    )
    dbc_file: str = parameter(
        '', "DBC describing the protocol; '' for the installed config/azimut3.dbc", read_only=True
    )
    receive_buffer_bytes: int = parameter(
        32 * 1024 * 1024,
        'Socket receive buffer, bytes (SO_RCVBUFFORCE; small buffers lose frames under load)',
        0,
        1 << 30,
        read_only=True,
    )


@dataclass(frozen=True)
class RosNames(_Checked):
    """Joint and frame names, and the diagnostics period, of the robot's nodes."""

    steer_joint_names: tuple[str, ...] = parameter(
        tuple(f'{w}_steer_joint' for w in WHEEL_NAMES),
        f'JointState names of the steering joints ({WHEEL_ORDER})',
        read_only=True,
        length=NUM_WHEELS,
    )
    wheel_joint_names: tuple[str, ...] = parameter(
        tuple(f'{w}_wheel_joint' for w in WHEEL_NAMES),
        f'JointState names of the wheel joints ({WHEEL_ORDER})',
        read_only=True,
        length=NUM_WHEELS,
    )
    odom_frame_id: str = parameter(
        'odom', 'Frame of the integrated odometry pose', read_only=True
    )
    base_frame_id: str = parameter('base_link', 'Robot body frame (REP-103)', read_only=True)
    diagnostics_period_s: float = parameter(
        1.0, 'Period of /diagnostics, s', 0.05, 60.0, read_only=True
    )


@dataclass(frozen=True)
class BridgeNodeConfig(_Checked):
    """The CAN bridge node: its bus, its names, and the bridge's own config."""

    link: CanLinkConfig = field(default_factory=CanLinkConfig)
    bridge: BridgeConfig = field(default_factory=BridgeConfig)
    names: RosNames = field(default_factory=RosNames)
    autostart: bool = parameter(
        True,
        'Configure and activate the (lifecycle) node at start; false: wait for a lifecycle '
        'manager or `ros2 lifecycle set`',
        read_only=True,
    )

    def __post_init__(self) -> None:
        """Check each value; tell the bridge whether its bus type gives our frames back."""
        super().__post_init__()
        echoed = echoes_own_frames(self.link.can_bus_type)
        object.__setattr__(self, 'bridge', replace(self.bridge, own_frames_echoed=echoed))


@dataclass(frozen=True)
class GuideNodeConfig(_Checked):
    """The force guide node: the pipeline, the supervisor, and how samples reach it."""

    pipeline: PipelineParams = field(default_factory=PipelineParams)
    safety: SafetyLimits = field(default_factory=SafetyLimits)
    auto_enable: bool = parameter(
        False,
        'Start enabled (true) or disabled until ~/enable (false, the safe default)',
        read_only=True,
    )
    use_handle_contact: bool = parameter(
        False,
        'The robot has a handle switch: take handle_contact (std_msgs/Bool) as the hands-off '
        'detection (it then decides alone); a reading older than handle_contact_timeout_s is '
        'hands off',
        read_only=True,
    )
    handle_contact_timeout_s: float = parameter(
        0.1,
        'A handle_contact reading older than this counts as hands off (the robot brakes), s',
        0.01,
        5.0,
        read_only=True,
    )
    diagnostics_period_s: float = same_as(RosNames, 'diagnostics_period_s')
    steer_joint_names: tuple[str, ...] = same_as(RosNames, 'steer_joint_names')
    wheel_joint_names: tuple[str, ...] = same_as(RosNames, 'wheel_joint_names')
    wheel_radius_m: float = same_as(WheelEncoders, 'wheel_radius_m')
    base_frame_id: str = same_as(RosNames, 'base_frame_id')


@dataclass(frozen=True)
class SimulatorNodeConfig(_Checked):
    """The simulated robot and its user: everything fixed when it starts."""

    can_interface: str = same_as(CanLinkConfig, 'can_interface')
    can_bus_type: str = same_as(CanLinkConfig, 'can_bus_type')
    course: str = parameter(
        'paper_fig12',
        'Course the simulated user follows: a name under config/courses/ or a YAML path',
        read_only=True,
    )
    seed: int = parameter(0, 'Seed of the sensor and user noise', 0, 2**31 - 1, read_only=True)
    rate_hz: float = same_as(PipelineParams, 'rate_hz')
    max_wheel_speed_m_s: float = same_as(PipelineParams, 'max_wheel_speed_m_s')
    watchdog_s: float = parameter(
        0.1,
        "Firmware's command watchdog: no ICR_COMMAND for this long -> brake and fault, s",
        0.01,
        10.0,
        read_only=True,
    )
    user_start_s: float = parameter(
        1.0,
        'The simulated user starts pushing this long after the robot starts, s',
        0.0,
        60.0,
        read_only=True,
    )
    user_cruise_speed_m_s: float = parameter(
        UserParams().cruise_speed_m_s,
        "The simulated user's walking pace on straight stretches, m/s (0.18: the paper's "
        'users, 0.15 m/s on their course)',
        0.05,
        1.0,
        read_only=True,
    )
    user_release_at_s: float = parameter(
        0.0,
        'The simulated user lets go of the handle this long after starting to push, s (0: '
        'only at the goal)',
        0.0,
        3600.0,
        read_only=True,
    )
    user_release_for_s: float = parameter(
        3.0, '... and takes it again after this long, s', 0.1, 3600.0, read_only=True
    )
    max_time_s: float = parameter(
        180.0,
        'The trial ends after this much simulated time if the goal is not reached, s',
        0.1,
        3600.0,
        read_only=True,
    )
    exit_when_done: bool = parameter(
        True,
        'Stop the process when the trial is over (goal reached and at rest, or time limit)',
        read_only=True,
    )
    guide_enable_service: str = parameter(
        '/force_guide/enable',
        'At the goal the simulated user lets go and switches guidance off through this '
        "std_srvs/SetBool service ('' = never)",
        read_only=True,
    )
    world_frame_id: str = parameter(
        'world', 'Frame of the ground-truth pose and of the course', read_only=True
    )
