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

"""Stage 5: the Mode-1 restriction of the ICR to the half-lines x = 0, |y| >= rho_min."""

from __future__ import annotations

__all__ = ['clamp_to_mode1']


def clamp_to_mode1(
    velocity_m_s: float, yaw_rate_rad_s: float, min_icr_distance_m: float
) -> tuple[float, bool]:
    """
    Limit the yaw rate so that the ICR (0, v / w) stays at least rho_min from the centre.

    With no forward motion no yaw rate is allowed: Mode 1 cannot turn on the spot.

    Args:
        velocity_m_s: Forward velocity v.
        yaw_rate_rad_s: Yaw rate w.
        min_icr_distance_m: rho_min > 0.

    Returns:
        The clamped yaw rate, and whether the clamp changed it.

    """
    limit_rad_s = abs(velocity_m_s) / min_icr_distance_m
    clamped = min(max(yaw_rate_rad_s, -limit_rad_s), limit_rad_s)
    return clamped, clamped != yaw_rate_rad_s
