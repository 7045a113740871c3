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

"""Stage 7: the velocity ratio p = m / m_max (paper eq 22) and its saturation."""

from __future__ import annotations

import math

from azimut_force_guide.core.geometry import RobotGeometry
import numpy as np

__all__ = ['axis_speed_per_rate', 'max_rate', 'speed_cap_m_s', 'velocity_ratio']


def axis_speed_per_rate(icr_x: float, icr_z: float, geometry: RobotGeometry) -> np.ndarray:
    """
    Speed of each steering axis per unit of m: ``s_i = hypot(X - Z y_i, Z x_i)``.

    From (v, w) = -m (X, Z), the axis at (x_i, y_i) moves at -m (X - Z y_i, Z x_i).
    """
    return np.hypot(icr_x - icr_z * geometry.y, icr_z * geometry.x)


def max_rate(
    icr_x: float, icr_z: float, max_wheel_speed_m_s: float, geometry: RobotGeometry
) -> float:
    """
    m_max: the largest |m| at which no steering axis exceeds max_wheel_speed_m_s.

    An axis sitting exactly on the ICR does not move and sets no limit.
    """
    # Plain floats: numpy's per-call cost is larger than the arithmetic of four wheels.
    fastest = max([math.hypot(icr_x - icr_z * y, icr_z * x) for x, y in geometry.axes_m])
    if fastest == 0.0:
        return math.inf
    return max_wheel_speed_m_s / fastest


def speed_cap_m_s(max_wheel_speed_m_s: float, speed_limit_m_s: float) -> float:
    """
    Give the speed the fastest steering axis may reach: the live limit when one is set.

    max_wheel_speed_m_s is the scale of p (the firmware holds its own copy of it), so a
    limit can only lower the cap, never raise it.
    """
    if speed_limit_m_s > 0.0:
        return min(speed_limit_m_s, max_wheel_speed_m_s)
    return max_wheel_speed_m_s


def velocity_ratio(rate: float, max_rate_value: float) -> tuple[float, float]:
    """
    Velocity ratio and the factor that brings the twist within the wheel-speed limit.

    Args:
        rate: m of the command.
        max_rate_value: m_max for the command's ICR.

    Returns:
        (p, scale): p in [-1, 1]; scale is 1 unless |m / m_max| > 1, in which case it is
        m_max / |m| and the caller must scale its admittance state by it.

    """
    ratio = rate / max_rate_value
    if abs(ratio) > 1.0:
        return math.copysign(1.0, ratio), 1.0 / abs(ratio)
    return ratio, 1.0
