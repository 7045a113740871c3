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
A trial from a candump log, as the robot's nodes would have seen it.

The pipeline's estimate and command as the replay computes them, the handle sensor's
HANDLE_WRENCH frames, and the wheel odometry as the bridge computes it.
"""

from __future__ import annotations

import os

from azimut_force_guide.analysis.trial_data import Series, TrialData
from azimut_force_guide.bridge.bridge import Bridge, BridgeConfig, OdometryUpdate, WrenchUpdate
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.protocol.candump import as_can_message, read_candump
from azimut_force_guide.replay import replay_log
import numpy as np

__all__ = ['read_trial_log']


def _series(rows: list[tuple], t0_s: float, width: int) -> Series:
    if not rows:
        return Series.empty(width)
    data = np.array(rows, dtype=float)
    return Series(data[:, 0] - t0_s, data[:, 1:])


def read_trial_log(
    path: str | os.PathLike, params: PipelineParams | None = None, codec=None
) -> TrialData:
    """
    Read the trial recorded in a candump log (times from the log's first frame).

    Raises:
        CanLogError: Not a candump log (names the line).

    """
    from azimut_force_guide.protocol.codec import AzimutCodec

    params = params or PipelineParams()
    codec = codec or AzimutCodec()
    estimated, command = [], []
    for row in replay_log(path, params, codec):
        t_s, result = row.sample.stamp_s, row.result
        w = result.wrench
        estimated.append((t_s, w.force_x_n, w.force_y_n, w.torque_z_nm))
        command.append((t_s, result.velocity_m_s, result.yaw_rate_rad_s))
    bridge = Bridge(codec, BridgeConfig(rate_hz=params.rate_hz, geometry=params.geometry))
    measured, pose, twist = [], [], []
    t0_s = None
    for frame in read_candump(path):
        t0_s = frame.timestamp_s if t0_s is None else t0_s
        message = as_can_message(frame)
        for event in bridge.on_frame(message):
            if isinstance(event, WrenchUpdate):
                h = event.wrench
                measured.append((event.stamp_s, h.force_x_n, h.force_y_n, h.torque_z_nm))
            elif isinstance(event, OdometryUpdate):
                p, fit = event.pose, event.fit
                pose.append((event.stamp_s, p.x_m, p.y_m, p.yaw_rad))
                twist.append((event.stamp_s, fit.twist[0], fit.twist[2]))
    t0_s = t0_s or 0.0
    return TrialData(
        estimated_wrench=_series(estimated, t0_s, 3),
        measured_wrench=_series(measured, t0_s, 3),
        command_twist=_series(command, t0_s, 2),
        odom_pose=_series(pose, t0_s, 3),
        odom_twist=_series(twist, t0_s, 2),
        source=os.fspath(path),
    )
