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
Closed loop without ROS: the simulated robot and user, the force guide, real CAN frames.

The harness glue between the simulator (azimut_force_guide.sim: robot and user only) and the
ROS-free force guide (azimut_force_guide.guide), in simulated time: fast enough for tests and
the control-quality benchmark. Every frame goes through the DBC both ways, as on the robot.
"""

from __future__ import annotations

import math

from azimut_force_guide.analysis.summary import summarise as analysis_summary
from azimut_force_guide.analysis.summary import TrialSummary
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.guide.controller import ForceGuide
from azimut_force_guide.guide.supervisor import SafetyLimits
from azimut_force_guide.protocol.messages import IcrCommand, SteerState, WheelState
from azimut_force_guide.sim.physics import PhysicsParams
from azimut_force_guide.sim.trial import SimulatedRobot, TrialLog
from azimut_force_guide.sim.user import Course, UserParams
import numpy as np

__all__ = ['run_closed_loop', 'summarise']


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
    handle_switch: bool = False,
    stop_at_goal: bool = True,
    user_start_s: float = 0.0,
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
        handle_switch: The robot has a handle-contact switch: the user's ``hands_on`` (True
            when the pusher has none; False before ``user_start_s``) goes to the guide as its
            handle_contact input.
        stop_at_goal: End the trial once the user is done and the robot has stopped.
        user_start_s: The user's hands stay off the handle until then (the guide is enabled,
            and tares, at t = 0).

    """
    from azimut_force_guide.protocol.codec import AzimutCodec  # real frames, through the DBC

    params = params or PipelineParams()
    codec = AzimutCodec()
    robot = SimulatedRobot(
        codec,
        course,
        physics,
        user,
        params.rate_hz,
        params.max_wheel_speed_m_s,
        seed,
        user_start_s=user_start_s,
    )
    if pusher is not None:
        robot.user = pusher
    # The simulated robot's time is the guide's clock: a trial computed slower or faster
    # than real time is the same trial.
    guide = ForceGuide(
        params,
        SafetyLimits(rate_hz=params.rate_hz),
        auto_enable=True,
        clock=lambda: robot.time_s,
    )
    log = TrialLog()
    torque, angle = np.zeros(4), np.zeros(4)
    steer_rate, wheel_speed = np.zeros(4), np.zeros(4)
    for _ in range(int(math.ceil(max_time_s * params.rate_hz))):
        frames = robot.step()
        counter = 0
        for frame_id, data in frames:
            record = codec.decode(frame_id, data)
            if isinstance(record, SteerState):
                torque[record.wheel] = record.torque_nm
                angle[record.wheel] = record.steer_angle_rad
                steer_rate[record.wheel] = record.steer_rate_rad_s
                counter = record.counter
            elif isinstance(record, WheelState):
                wheel_speed[record.wheel] = record.wheel_speed_m_s
        contact = robot.hands_on if handle_switch else None
        output = guide.on_sample(
            robot.time_s,
            torque.copy(),
            angle.copy(),
            wheel_speed_m_s=wheel_speed.copy(),
            steer_rate_rad_s=steer_rate.copy(),
            handle_contact=contact,
            counter=counter,
        )
        result = output.result
        command = IcrCommand(
            output.command.icr_x,
            output.command.icr_z,
            output.command.velocity_ratio,
            1,
            output.command.velocity_ratio != 0.0,
            counter,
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
        log.hands_on.append(robot.hands_on)
        log.hands_off_detected.append(bool(result.hands_off) if result is not None else False)
        log.lateral.append(robot.physics.lateral_wrench)
        if robot.user.done:
            # The trial's end: the person lets go and switches force guidance off.
            guide.enable(False)
            if stop_at_goal and np.linalg.norm(robot.physics.velocity[:2]) < 0.01:
                break
    return log, summarise(log, course), robot
