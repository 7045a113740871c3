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

from collections.abc import Sequence
from dataclasses import dataclass
import math
import operator

from azimut_force_guide.core.geometry import RobotGeometry
import numpy as np

__all__ = ['Pose2D', 'TwistFit', 'fit_chassis_twist', 'integrate_pose', 'wheel_rows']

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


def _dot(u: Sequence[float], v: Sequence[float]) -> float:
    return sum(map(operator.mul, u, v))


def wheel_rows(
    steer_angle_rad: Sequence[float],
    steer_rate_rad_s: Sequence[float],
    wheel_speed_m_s: Sequence[float],
    geometry: RobotGeometry,
) -> list[tuple[float, float, float, float, float]]:
    """
    Per wheel, what its contact B_i = p_i + d_i n_i says of the chassis twist, in floats.

    The chassis velocity at B_i is (v_x - w B_y, v_y + w B_x). Along u_i = (cos, sin) it is
    ``v_x cos + v_y sin + w (B_x sin - B_y cos)``, which the wheel measures as its rolling
    speed plus d_i beta_dot_i (steering moves the offset contact); along n_i it is
    ``-v_x sin + v_y cos + w (B_x cos + B_y sin)``, zero without side slip.

    Returns:
        (cos beta_i, sin beta_i, rolling arm B_x sin - B_y cos, lateral arm B_x cos + B_y sin,
        rolling speed s_i + d_i beta_dot_i m/s) for each wheel.

    """
    rows = []
    wheels = zip(
        geometry.axes_m,
        geometry.wheel_contact_offset_m,
        steer_angle_rad,
        steer_rate_rad_s,
        wheel_speed_m_s,
        strict=True,
    )
    for (axis_x, axis_y), offset, angle, rate, speed in wheels:
        cos_b, sin_b = math.cos(angle), math.sin(angle)
        contact_x = axis_x - offset * sin_b
        contact_y = axis_y + offset * cos_b
        rows.append(
            (
                cos_b,
                sin_b,
                contact_x * sin_b - contact_y * cos_b,
                contact_x * cos_b + contact_y * sin_b,
                float(speed) + offset * float(rate),
            )
        )
    return rows


def fit_chassis_twist(
    steer_angle_rad: Sequence[float],
    steer_rate_rad_s: Sequence[float],
    wheel_speed_m_s: Sequence[float],
    geometry: RobotGeometry,
) -> TwistFit:
    """
    Fit (v_x, v_y, w) to four rolling speeds and four no-side-slip constraints.

    Wheel i's centre sits above its contact B_i = p_i + d_i n_i, which moves with the chassis
    and, while the wheel steers, by -d_i beta_dot_i u_i relative to it. The wheel speed measures
    the centre's velocity along u_i; along n_i it does not slide. Eight equations, three
    unknowns, solved by least squares.

    Args:
        steer_angle_rad: beta_i, one per wheel (any sequence of numbers).
        steer_rate_rad_s: d beta_i / dt, one per wheel.
        wheel_speed_m_s: Rolling speed along u_i, one per wheel.
        geometry: Wheel geometry.

    Returns:
        The fitted twist, its covariance and the residual.

    """
    # In plain floats: the bridge fits every sample on its bus thread, and numpy's cost per
    # call (about twenty calls on 8x3 arrays) was far above the arithmetic. The normal
    # equations are solved by their adjugate; numpy's least squares only where they are not
    # well posed (never, with four distinct wheels).
    rows, measured, lateral = [], [], []
    wheels = wheel_rows(steer_angle_rad, steer_rate_rad_s, wheel_speed_m_s, geometry)
    for cos_b, sin_b, rolling_arm, lateral_arm, rolling_m_s in wheels:
        # Chassis velocity at B_i is (v_x - w B_y, v_y + w B_x): rolling, then lateral.
        rows.append((cos_b, sin_b, rolling_arm))
        measured.append(rolling_m_s)
        lateral.append((-sin_b, cos_b, lateral_arm))
    rows += lateral
    measured += [0.0] * len(lateral)
    # The normal matrix N = A^T A and A^T m, column by column.
    col0, col1, col2 = zip(*rows, strict=True)
    n00, n01, n02 = _dot(col0, col0), _dot(col0, col1), _dot(col0, col2)
    n11, n12, n22 = _dot(col1, col1), _dot(col1, col2), _dot(col2, col2)
    r0, r1, r2 = _dot(col0, measured), _dot(col1, measured), _dot(col2, measured)
    # Cofactors of the symmetric normal matrix N.
    c00 = n11 * n22 - n12 * n12
    c01 = n02 * n12 - n01 * n22
    c02 = n01 * n12 - n02 * n11
    c11 = n00 * n22 - n02 * n02
    c12 = n01 * n02 - n00 * n12
    c22 = n00 * n11 - n01 * n01
    det = n00 * c00 + n01 * c01 + n02 * c02
    well_posed = det > _WELL_POSED * (n00 + n11 + n22) ** 3
    if well_posed:
        inverse = [
            [c00 / det, c01 / det, c02 / det],
            [c01 / det, c11 / det, c12 / det],
            [c02 / det, c12 / det, c22 / det],
        ]
        twist = [row[0] * r0 + row[1] * r1 + row[2] * r2 for row in inverse]
    else:
        twist = np.linalg.lstsq(np.array(rows), np.array(measured), rcond=None)[0].tolist()
    v_x, v_y, w = twist
    residual = [
        m - (a * v_x + b * v_y + c * w) for (a, b, c), m in zip(rows, measured, strict=True)
    ]
    squares = sum(r * r for r in residual)
    dof = max(len(rows) - 3, 1)
    variance = max(squares / dof, _MEASUREMENT_VARIANCE_FLOOR)
    if not well_posed:
        covariance = np.eye(3) * 1e6  # unobservable direction: say so, do not invent
    else:
        covariance = np.array(inverse) * variance
    rms = math.sqrt(squares / len(rows))
    return TwistFit(np.array(twist), covariance, rms)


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
