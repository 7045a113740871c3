"""Stage 1: continuous dead zone on the DEA torques."""

from __future__ import annotations

import numpy as np

__all__ = ['dead_zone']


def dead_zone(
    torque_nm: np.ndarray, deadband_nm: float, out: np.ndarray | None = None
) -> np.ndarray:
    """Remove residual actuator friction: ``sign(tau) * max(|tau| - deadband, 0)``.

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
