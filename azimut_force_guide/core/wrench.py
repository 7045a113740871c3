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

"""Stage 3: the wrench the user applies, reconstructed from steering torques (quasi-static)."""

from __future__ import annotations

import math
from typing import NamedTuple

from azimut_force_guide.core.geometry import RobotGeometry
import numpy as np

__all__ = ['AppliedWrench', 'applied_wrench', 'applied_wrench_arrays']


class AppliedWrench(NamedTuple):
    """
    Planar wrench applied BY the user ON the robot, in base_link.

    Attributes:
        force_x_n: Force along x, N.
        force_y_n: Force along y, N.
        torque_z_nm: Torque about z through the base_link origin, N m.

    """

    force_x_n: float
    force_y_n: float
    torque_z_nm: float


def applied_wrench(
    torque_nm: np.ndarray, steer_angle_rad: np.ndarray, geometry: RobotGeometry
) -> AppliedWrench:
    """
    Reconstruct the applied wrench from the filtered DEA torques.

    Wheel i is in equilibrium about its steering axis, so the ground's rolling-direction force on
    it is ``tau_i / d_i``; the chassis is in equilibrium, so the user's force balances the sum of
    those, ``f_i = -tau_i / d_i`` along u_i, and the user's torque balances the actuators'
    reaction torques plus the moments of f_i about the origin. Lateral ground forces are ignored
    (the paper's second assumption): a force along a wheel's axle is invisible to its DEA.

    Args:
        torque_nm: Filtered DEA torques tau_f, shape (4,).
        steer_angle_rad: Measured steer angles beta of the same cycle, shape (4,).
        geometry: Wheel positions and contact offsets.

    Returns:
        The applied wrench.

    """
    # Plain floats for one sample (numpy's per-call cost is larger than four wheels' work),
    # summed in the order applied_wrench_arrays sums.
    force_x_n = force_y_n = torque_sum_nm = moment_nm = 0.0
    if not isinstance(torque_nm, list):
        torque_nm = np.asarray(torque_nm, dtype=float).tolist()
    if not isinstance(steer_angle_rad, list):
        steer_angle_rad = np.asarray(steer_angle_rad, dtype=float).tolist()
    for tau, beta, x, y, d in zip(
        torque_nm,
        steer_angle_rad,
        geometry.wheel_x_m,
        geometry.wheel_y_m,
        geometry.wheel_contact_offset_m,
        strict=True,
    ):
        rolling_force_n = -tau / d
        cos_beta, sin_beta = math.cos(beta), math.sin(beta)
        force_x_n += rolling_force_n * cos_beta
        force_y_n += rolling_force_n * sin_beta
        torque_sum_nm += tau
        moment_nm += rolling_force_n * (x * sin_beta - y * cos_beta)
    return AppliedWrench(force_x_n, force_y_n, torque_sum_nm + moment_nm)


def applied_wrench_arrays(
    torque_nm: np.ndarray, steer_angle_rad: np.ndarray, geometry: RobotGeometry
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Do :func:`applied_wrench` on any number of samples at once.

    Args:
        torque_nm: Filtered DEA torques, shape (..., 4).
        steer_angle_rad: Steer angles of the same samples, shape (..., 4).
        geometry: Wheel positions and contact offsets.

    Returns:
        Force x (N), force y (N) and torque z (N m), each of shape (...).

    """
    rolling_force_n = -np.asarray(torque_nm) / geometry.d
    cos_beta = np.cos(steer_angle_rad)
    sin_beta = np.sin(steer_angle_rad)
    force_x_n = np.sum(rolling_force_n * cos_beta, axis=-1)
    force_y_n = np.sum(rolling_force_n * sin_beta, axis=-1)
    moment_arm_m = geometry.x * sin_beta - geometry.y * cos_beta
    torque_z_nm = np.sum(torque_nm, axis=-1) + np.sum(rolling_force_n * moment_arm_m, axis=-1)
    return force_x_n, force_y_n, torque_z_nm
