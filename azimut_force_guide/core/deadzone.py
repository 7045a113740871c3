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

"""Stage 1: continuous dead zone on the DEA torques."""

from __future__ import annotations

from collections.abc import Iterable
import math

import numpy as np

__all__ = ['dead_zone', 'dead_zone_values']


def dead_zone(
    torque_nm: np.ndarray, deadband_nm: float, out: np.ndarray | None = None
) -> np.ndarray:
    """
    Remove residual actuator friction: ``sign(tau) * max(|tau| - deadband, 0)``.

    Continuous (no jump at the band edge), so a torque that grows through the band gives a
    force that grows from zero.

    Args:
        torque_nm: DEA torques, any shape.
        deadband_nm: Half width of the band, >= 0.
        out: Optional output array of the same shape (avoids an allocation per cycle).

    Returns:
        The dead-zoned torques.

    """
    magnitude = np.subtract(np.abs(torque_nm), deadband_nm, out=out)
    np.maximum(magnitude, 0.0, out=magnitude)
    return np.copysign(magnitude, torque_nm, out=magnitude)


def dead_zone_values(torque_nm: Iterable[float], deadband_nm: float) -> list[float]:
    """
    Do :func:`dead_zone` on plain floats (one sample, on the control path): the same numbers.

    Args:
        torque_nm: DEA torques, floats.
        deadband_nm: Half width of the band, >= 0.

    Returns:
        The dead-zoned torques, a list.

    """
    return [math.copysign(max(abs(t) - deadband_nm, 0.0), t) for t in torque_nm]
