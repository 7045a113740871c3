"""Stage 5: the Mode-1 restriction of the ICR to the half-lines x = 0, |y| >= rho_min."""

from __future__ import annotations

__all__ = ['clamp_to_mode1']


def clamp_to_mode1(
    velocity_m_s: float, yaw_rate_rad_s: float, min_icr_distance_m: float
) -> tuple[float, bool]:
    """Limit the yaw rate so that the ICR (0, v / w) stays at least rho_min from the centre.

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
