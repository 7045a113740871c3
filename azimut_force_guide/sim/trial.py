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
A simulated trial: robot (physics + firmware), pushing user, and the record of what happened.

`SimulatedRobot` speaks CAN frames both ways. azimut_force_guide.closed_loop closes the loop
through the ROS-free force guide in simulated time (fast, for tests and benchmarks); the demo
closes it through the real bridge and force-guide nodes over a CAN bus in real time (see
azimut_force_guide.demo). This module holds only the simulated robot and user.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, field

from azimut_force_guide.sim.firmware import Firmware
from azimut_force_guide.sim.physics import PhysicsParams, RobotPhysics
from azimut_force_guide.sim.user import Course, SimulatedUser, UserParams
import numpy as np

__all__ = ['SimulatedRobot', 'TrialLog']


class SimulatedRobot:
    """AZIMUT-3 as the bus sees it: frames in (commands), frames out (states), 100 Hz."""

    def __init__(
        self,
        codec,
        course: Course,
        physics: PhysicsParams | None = None,
        user: UserParams | None = None,
        rate_hz: float = 100.0,
        max_wheel_speed_m_s: float = 0.5,
        seed: int = 0,
        user_start_s: float = 0.0,
        watchdog_s: float = 0.1,
    ) -> None:
        """Robot at the course's start, at rest; the user's hands off until user_start_s."""
        self.physics = RobotPhysics(physics or PhysicsParams(), seed=seed)
        self.physics.pose[:2] = course.waypoints[0]
        self.physics.pose[2] = course.start_yaw_rad
        self.firmware = Firmware(codec, self.physics, max_wheel_speed_m_s, watchdog_s)
        self.course = course
        self.user_start_s = user_start_s
        self.user = SimulatedUser(course, user or UserParams(), 1.0 / rate_hz, seed=seed + 1)
        self.rate_hz = rate_hz
        self.substeps = max(int(round(1.0 / rate_hz / self.physics.params.step_s)), 1)
        self.time_s = 0.0
        self.applied = (np.zeros(2), 0.0)
        self.hands_on = False
        self._latency_s = self.physics.params.command_latency_samples / rate_hz
        self._in_transit: collections.deque = collections.deque()

    def receive(self, frame_id: int, data: bytes) -> None:
        """Take a frame from the bus (acted on after the plant's command latency)."""
        if self._latency_s <= 0.0:
            self.firmware.on_frame(frame_id, data, self.time_s)
        else:
            self._in_transit.append((self.time_s + self._latency_s, frame_id, data))

    def step(self) -> list[tuple[int, bytes]]:
        """One sample period: watchdog, user, physics at 1 kHz; return the sample's frames."""
        # Half a period of margin: the due times are sums of float periods.
        while self._in_transit and self._in_transit[0][0] <= self.time_s + 0.5 / self.rate_hz:
            _, frame_id, data = self._in_transit.popleft()
            self.firmware.on_frame(frame_id, data, self.time_s)
        self.firmware.tick(self.time_s)
        started = self.time_s >= self.user_start_s
        if started:
            force, torque = self.user.wrench(self.physics.pose, self.physics.velocity)
        else:
            force, torque = np.zeros(2), 0.0
        self.applied = (force, torque)
        # What a handle-contact switch reads in this sample: no hands before the user starts.
        self.hands_on = started and bool(getattr(self.user, 'hands_on', True))
        for _ in range(self.substeps):
            self.physics.step(force, torque)
        self.time_s += 1.0 / self.rate_hz
        return self.firmware.frames(force, torque)


@dataclass
class TrialLog:
    """Per-sample record of a trial (what the paper's figures plot)."""

    t_s: list = field(default_factory=list)
    pose: list = field(default_factory=list)
    velocity: list = field(default_factory=list)
    applied: list = field(default_factory=list)  # (F_x, F_y, T_z) ground truth
    estimated: list = field(default_factory=list)  # (F_x, F_y, T_z) from the DEA torques
    command_twist: list = field(default_factory=list)  # (v, w) after limits
    hands_on: list = field(default_factory=list)  # the user's hands on the handle (truth)
    hands_off_detected: list = field(default_factory=list)  # the guide's hands-off flag
    lateral: list = field(default_factory=list)  # (F_x, T_z) of the tyres' lateral forces (truth)

    def add(self, t_s, pose, velocity, applied, estimated, command_twist) -> None:
        """Append one sample."""
        self.t_s.append(t_s)
        self.pose.append(np.array(pose, dtype=float))
        self.velocity.append(np.array(velocity, dtype=float))
        self.applied.append(np.array(applied, dtype=float))
        self.estimated.append(np.array(estimated, dtype=float))
        self.command_twist.append(np.array(command_twist, dtype=float))

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything as numpy arrays."""
        return {k: np.array(v) for k, v in self.__dict__.items()}
