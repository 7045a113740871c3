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

"""Stage 6: twist <-> ICR through the gnomonic projection (paper eqs 18-21, 23)."""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = ['IcrPoint', 'STOPPED_NORM', 'icr_to_twist', 'twist_to_icr']

# Below this twist norm the robot is considered stopped and the ICR is held (spec stage 6).
STOPPED_NORM = 1e-9


class IcrPoint(NamedTuple):
    """
    The ICR on the upper half of the projection circle, and the signed chassis rate.

    A named tuple: made once per sample, where a frozen dataclass costs several times more.

    Attributes:
        icr_x: X of the projection, in [-1, 1].
        icr_z: Z of the projection, >= 0 (upper hemisphere).
        rate: m, with (v, w) = -m (X, Z); 0 when stopped.
        rho_m: X / Z, the ICR's y coordinate in base_link (+inf for a straight line).
        gamma_rad: 0 when X >= 0, pi otherwise.

    """

    icr_x: float
    icr_z: float
    rate: float
    rho_m: float
    gamma_rad: float

    @property
    def stopped(self) -> bool:
        """Whether the twist was below STOPPED_NORM and the ICR was held."""
        return self.rate == 0.0


def _polar(icr_x: float, icr_z: float) -> tuple[float, float]:
    rho_m = icr_x / icr_z if icr_z != 0.0 else math.inf
    gamma_rad = 0.0 if icr_x >= 0.0 else math.pi
    return rho_m, gamma_rad


def twist_to_icr(
    velocity_m_s: float, yaw_rate_rad_s: float, held_icr_x: float, held_icr_z: float
) -> IcrPoint:
    """
    Project a (v, w) twist onto the upper half of the unit circle.

    The lower hemisphere is removed so that each ICR has one representation; the sign of the
    motion goes into m instead. While stopped the previous ICR is held, so the wheels are not
    re-steered towards an arbitrary direction.

    Args:
        velocity_m_s: Forward velocity v.
        yaw_rate_rad_s: Yaw rate w.
        held_icr_x: X of the previous cycle (initially 1).
        held_icr_z: Z of the previous cycle (initially 0).

    Returns:
        The ICR point; invariant ``(v, w) == -rate * (icr_x, icr_z)`` and ``icr_z >= 0``.

    """
    norm = math.hypot(velocity_m_s, yaw_rate_rad_s)
    if norm < STOPPED_NORM:
        return IcrPoint(held_icr_x, held_icr_z, 0.0, *_polar(held_icr_x, held_icr_z))
    icr_x = -velocity_m_s / norm
    icr_z = -yaw_rate_rad_s / norm
    rate = norm
    if icr_z < 0.0 or (icr_z == 0.0 and icr_x < 0.0):
        icr_x, icr_z, rate = -icr_x, -icr_z, -norm
    return IcrPoint(icr_x, icr_z, rate, *_polar(icr_x, icr_z))


def icr_to_twist(icr_x: float, icr_z: float, rate: float) -> tuple[float, float]:
    """Inverse projection: (v, w) = -m (X, Z)."""
    return -rate * icr_x, -rate * icr_z
