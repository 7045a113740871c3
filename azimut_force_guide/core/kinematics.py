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
The inverse of the pipeline's output: an ICR command -> wheel steer angles and speeds.

The robot's firmware (and the simulator, which plays it) needs this; the pipeline itself does
not.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.icr import icr_to_twist
from azimut_force_guide.core.velocity_ratio import max_rate
import numpy as np

__all__ = ['WheelSetpoints', 'command_twist', 'fold_steer_angle', 'wheel_setpoints']


@dataclass(frozen=True)
class WheelSetpoints:
    """
    What each wheel module must do to realise a chassis twist.

    Attributes:
        steer_angle_rad: beta_i within [-pi/2, pi/2] of forward, shape (4,).
        axis_speed_m_s: Signed speed of each steering axis along u_i, shape (4,).
        wheel_speed_m_s: Signed speed of each contact point along u_i (what the propulsion
            loop tracks), shape (4,).
        velocity_m_s: Chassis forward velocity v.
        yaw_rate_rad_s: Chassis yaw rate w.

    """

    steer_angle_rad: np.ndarray
    axis_speed_m_s: np.ndarray
    wheel_speed_m_s: np.ndarray
    velocity_m_s: float
    yaw_rate_rad_s: float


def fold_steer_angle(angle_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Bring angles into [-pi/2, pi/2] by choosing beta or beta + pi.

    Args:
        angle_rad: Directions in (-pi, pi].

    Returns:
        (folded angles, sign): sign is -1 where the wheel now rolls backwards.

    """
    angle_rad = np.asarray(angle_rad, dtype=float)
    folded = np.where(angle_rad > math.pi / 2, angle_rad - math.pi, angle_rad)
    folded = np.where(folded < -math.pi / 2, folded + math.pi, folded)
    sign = np.where(folded == angle_rad, 1.0, -1.0)
    return folded, sign


def command_twist(
    icr_x: float, icr_z: float, ratio: float, max_wheel_speed_m_s: float, geometry: RobotGeometry
) -> tuple[float, float]:
    """
    Give the chassis twist (v m/s, w rad/s) a command (X, Z, p) asks for: -p m_max (X, Z).

    An ICR on a steering axis has no finite m_max: that axis cannot move, and neither does
    the robot at any p (returns zeros).
    """
    return icr_to_twist(icr_x, icr_z, _rate(icr_x, icr_z, ratio, max_wheel_speed_m_s, geometry))


def _rate(icr_x, icr_z, ratio, max_wheel_speed_m_s, geometry) -> float:
    rate = ratio * max_rate(icr_x, icr_z, max_wheel_speed_m_s, geometry)
    return rate if math.isfinite(rate) else 0.0


def wheel_setpoints(
    icr_x: float,
    icr_z: float,
    ratio: float,
    max_wheel_speed_m_s: float,
    geometry: RobotGeometry,
) -> WheelSetpoints:
    """
    Wheel angles and speeds for the command (X, Z, p).

    m = p * m_max(X, Z) and (v, w) = -m (X, Z). The steer angles follow the ICR even at p = 0
    (they point as for a forward motion), so a stopped command still says where the wheels go.

    Args:
        icr_x: X, in [-1, 1].
        icr_z: Z, >= 0, with X^2 + Z^2 = 1.
        ratio: Velocity ratio p in [-1, 1].
        max_wheel_speed_m_s: Speed of the fastest steering axis at p = 1.
        geometry: Wheel geometry.

    Returns:
        The setpoints of the four wheels.

    """
    rate = _rate(icr_x, icr_z, ratio, max_wheel_speed_m_s, geometry)
    velocity_m_s, yaw_rate_rad_s = icr_to_twist(icr_x, icr_z, rate)
    # Axis velocity per unit of -m: used for the direction so that p = 0 still steers.
    direction_x = icr_x - icr_z * geometry.y
    direction_y = icr_z * geometry.x
    raw_angle = np.arctan2(direction_y, direction_x)
    steer_angle_rad, sign = fold_steer_angle(raw_angle)
    axis_speed_m_s = -rate * sign * np.hypot(direction_x, direction_y)
    # The contact sits d_i along n_i, so it moves at v_axis + w z x (d_i n_i) = v_axis - w d_i u_i.
    wheel_speed_m_s = axis_speed_m_s - yaw_rate_rad_s * geometry.d
    return WheelSetpoints(
        steer_angle_rad, axis_speed_m_s, wheel_speed_m_s, velocity_m_s, yaw_rate_rad_s
    )
