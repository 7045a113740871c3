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

"""Wheel odometry: the chassis twist that best explains the eight wheel measurements."""

from __future__ import annotations

from dataclasses import dataclass
import math

from azimut_force_guide.core.geometry import RobotGeometry
import numpy as np

__all__ = ['Pose2D', 'TwistFit', 'fit_chassis_twist', 'integrate_pose']

# Variance floor (per axis) so that a perfect fit still reports finite, honest uncertainty:
# the wheel speeds are quantised to 0.001 m/s on CAN.
_MEASUREMENT_VARIANCE_FLOOR = (0.001 / math.sqrt(12.0)) ** 2
# det(N) / trace(N)**3 of the normal matrix N below this: as good as singular (the product of
# its eigenvalues against the cube of their sum; 1/27 for a perfectly round one).
_WELL_POSED = 1e-10


@dataclass(frozen=True)
class TwistFit:
    """
    A least-squares rigid-body fit of the chassis twist in base_link.

    Attributes:
        twist: (v_x m/s, v_y m/s, w rad/s).
        covariance: 3x3 covariance of the twist, from the fit's residual.
        rms_residual_m_s: RMS of the eight residuals: how well the rigid-body model held
            (large when a wheel slips, is lifted or its sensor lies).

    """

    twist: np.ndarray
    covariance: np.ndarray
    rms_residual_m_s: float


@dataclass(frozen=True)
class Pose2D:
    """Planar pose of base_link in the odometry frame."""

    x_m: float = 0.0
    y_m: float = 0.0
    yaw_rad: float = 0.0


def fit_chassis_twist(
    steer_angle_rad: np.ndarray,
    steer_rate_rad_s: np.ndarray,
    wheel_speed_m_s: np.ndarray,
    geometry: RobotGeometry,
) -> TwistFit:
    """
    Fit (v_x, v_y, w) to four rolling speeds and four no-side-slip constraints.

    Wheel i's centre sits above its contact B_i = p_i + d_i n_i, which moves with the chassis
    and, while the wheel steers, by -d_i beta_dot_i u_i relative to it. The wheel speed measures
    the centre's velocity along u_i; along n_i it does not slide. Eight equations, three
    unknowns, solved by least squares.

    Args:
        steer_angle_rad: beta_i, shape (4,).
        steer_rate_rad_s: d beta_i / dt, shape (4,).
        wheel_speed_m_s: Rolling speed along u_i, shape (4,).
        geometry: Wheel geometry.

    Returns:
        The fitted twist, its covariance and the residual.

    """
    cos_b, sin_b = np.cos(steer_angle_rad), np.sin(steer_angle_rad)
    contact_x = geometry.x - geometry.d * sin_b
    contact_y = geometry.y + geometry.d * cos_b
    # Chassis velocity at B_i is (v_x - w B_y, v_y + w B_x).
    count = len(cos_b)
    design = np.empty((2 * count, 3))
    design[:count, 0], design[:count, 1] = cos_b, sin_b  # rolling
    design[:count, 2] = contact_x * sin_b - contact_y * cos_b
    design[count:, 0], design[count:, 1] = -sin_b, cos_b  # lateral
    design[count:, 2] = contact_x * cos_b + contact_y * sin_b
    measured = np.zeros(2 * count)
    measured[:count] = wheel_speed_m_s + geometry.d * steer_rate_rad_s
    normal = design.T @ design
    # The normal equations where they are well conditioned (four distinct wheels: always, by
    # far); least squares (and an unobservable direction said so) where they are not.
    well_posed = np.linalg.det(normal) > _WELL_POSED * np.trace(normal) ** 3
    if well_posed:
        inverse = np.linalg.inv(normal)
        twist = inverse @ (design.T @ measured)
    else:
        twist = np.linalg.lstsq(design, measured, rcond=None)[0]
    residual = measured - design @ twist
    dof = max(design.shape[0] - 3, 1)
    variance = max(float(residual @ residual) / dof, _MEASUREMENT_VARIANCE_FLOOR)
    if not well_posed:
        covariance = np.eye(3) * 1e6  # unobservable direction: say so, do not invent
    else:
        covariance = variance * inverse
    rms = float(np.sqrt(np.mean(residual**2)))
    return TwistFit(twist, covariance, rms)


def integrate_pose(pose: Pose2D, twist: np.ndarray, dt_s: float) -> Pose2D:
    """Advance a pose by a body twist held over dt_s (exact on SE(2), not Euler)."""
    v_x, v_y, w = (float(c) for c in twist)
    theta = w * dt_s
    if abs(theta) < 1e-9:
        forward, left = v_x * dt_s, v_y * dt_s
    else:
        sin_t, cos_t = math.sin(theta), math.cos(theta)
        forward = (v_x * sin_t - v_y * (1.0 - cos_t)) / w
        left = (v_x * (1.0 - cos_t) + v_y * sin_t) / w
    cos_y, sin_y = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    yaw = math.atan2(math.sin(pose.yaw_rad + theta), math.cos(pose.yaw_rad + theta))
    return Pose2D(
        pose.x_m + cos_y * forward - sin_y * left,
        pose.y_m + sin_y * forward + cos_y * left,
        yaw,
    )
