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

`SimulatedRobot` speaks CAN frames both ways; `run_closed_loop` closes the loop through the
ROS-free force guide in simulated time (fast, for tests); the demo closes it through the real
bridge and force-guide nodes over a CAN bus in real time (see azimut_force_guide.demo).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

from azimut_force_guide.analysis.summary import summarise as analysis_summary
from azimut_force_guide.analysis.summary import TrialSummary
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.guide.controller import ForceGuide
from azimut_force_guide.guide.supervisor import SafetyLimits
from azimut_force_guide.protocol.messages import IcrCommand, SteerState
from azimut_force_guide.sim.firmware import Firmware
from azimut_force_guide.sim.physics import PhysicsParams, RobotPhysics
from azimut_force_guide.sim.user import Course, SimulatedUser, UserParams
import numpy as np

__all__ = ['SimulatedRobot', 'TrialLog', 'run_closed_loop', 'summarise']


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

    def receive(self, frame_id: int, data: bytes) -> None:
        """Take a frame from the bus."""
        self.firmware.on_frame(frame_id, data, self.time_s)

    def step(self) -> list[tuple[int, bytes]]:
        """One sample period: watchdog, user, physics at 1 kHz; return the sample's frames."""
        self.firmware.tick(self.time_s)
        if self.time_s < self.user_start_s:
            force, torque = np.zeros(2), 0.0
        else:
            force, torque = self.user.wrench(self.physics.pose, self.physics.velocity)
        self.applied = (force, torque)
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


def summarise(log: TrialLog, course: Course) -> TrialSummary:
    """Summary numbers of a simulated trial (ground-truth path and push)."""
    data = log.arrays()
    if not log.t_s:
        return analysis_summary(np.zeros(0), np.zeros((0, 2)), np.zeros(0), course.waypoints)
    return analysis_summary(
        data['t_s'],
        data['pose'][:, :2],
        np.linalg.norm(data['applied'][:, :2], axis=1),
        course.waypoints,
    )


def run_closed_loop(
    course: Course,
    params: PipelineParams | None = None,
    max_time_s: float = 60.0,
    user: UserParams | None = None,
    physics: PhysicsParams | None = None,
    command_hook=None,
    seed: int = 0,
    pusher=None,
) -> tuple[TrialLog, TrialSummary, SimulatedRobot]:
    """
    Robot + user + the ROS-free force guide, in simulated time, through real CAN frames.

    Args:
        course: The course.
        params: Pipeline parameters (defaults: the spec's).
        max_time_s: Simulated time limit.
        user: The user's behaviour.
        physics: The robot's physics.
        command_hook: Optional f(t_s, frame) -> frame or None, to drop or alter commands.
        seed: Noise seed.
        pusher: Optional stand-in for the simulated user (``wrench(pose, velocity)`` and
            ``done``), e.g. a constant push.

    """
    from azimut_force_guide.protocol.codec import AzimutCodec  # real frames, through the DBC

    params = params or PipelineParams()
    codec = AzimutCodec()
    robot = SimulatedRobot(
        codec, course, physics, user, params.rate_hz, params.max_wheel_speed_m_s, seed
    )
    if pusher is not None:
        robot.user = pusher
    guide = ForceGuide(params, SafetyLimits(rate_hz=params.rate_hz), auto_enable=True)
    log = TrialLog()
    for _ in range(int(math.ceil(max_time_s * params.rate_hz))):
        frames = robot.step()
        steer = {}
        for frame_id, data in frames:
            record = codec.decode(frame_id, data)
            if isinstance(record, SteerState):
                steer[record.wheel] = record
        torque = np.array([steer[i].torque_nm for i in range(4)])
        angle = np.array([steer[i].steer_angle_rad for i in range(4)])
        output = guide.on_sample(robot.time_s, torque, angle)
        result = output.result
        command = IcrCommand(
            output.command.icr_x,
            output.command.icr_z,
            output.command.velocity_ratio,
            1,
            output.command.velocity_ratio != 0.0,
            steer[0].counter,
        )
        frame = codec.encode(command)
        if command_hook is not None:
            frame = command_hook(robot.time_s, frame)
        if frame is not None:
            robot.receive(*frame)
        force, torque_z = robot.applied
        wrench = result.wrench if result is not None else None
        log.add(
            robot.time_s,
            robot.physics.pose,
            robot.physics.velocity,
            (force[0], force[1], torque_z),
            (wrench.force_x_n, wrench.force_y_n, wrench.torque_z_nm) if wrench else (0, 0, 0),
            (result.velocity_m_s, result.yaw_rate_rad_s) if result else (0, 0),
        )
        if robot.user.done:
            # The trial's end: the person lets go and switches force guidance off.
            guide.enable(False)
            if np.linalg.norm(robot.physics.velocity[:2]) < 0.01:
                break
    return log, summarise(log, course), robot
