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
Inertia compensation: the chassis' own inertia, seen by the DEAs, taken out of the wrench.

The DEAs measure the ground's forces on the wheels, so the reconstructed wrench is
``F_user - M a`` (and ``T_user - J alpha``): whenever the robot accelerates, its inertia reads
as a push against the motion, and closed through the admittance and the torque filter's lag
that term destabilises the loop unless the virtual mass is a large part of the real one.
The wheels measure the motion: the chassis acceleration from wheel odometry, delayed like the
torques (the DEA's elastic lag, then the very same low-pass), multiplied by a compensation mass,
cancels the term in phase.

The robot's mass is not known to the guide (a payload of up to 34 kg doubles it), so the
compensation mass is chosen per sample within a band [M_min, M_max]: the value that brings the
force closest to zero (:func:`band_compensation`). The robot's own inertia, whatever its load
within the band, never reads as a push (hands off, a braking robot reads zero and stops); a push
while accelerating is under-read by at most ``(M - M_min) a``, i.e. a loaded robot feels heavier
than the empty one, which is honest and passive.
"""

from __future__ import annotations

from collections.abc import Sequence
import math

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.odometry import wheel_rows

__all__ = [
    'AccelerationObserver',
    'band_compensation',
    'lag_band_compensation',
    'mode1_chassis_rates',
]


def mode1_chassis_rates(
    steer_angle_rad: Sequence[float],
    steer_rate_rad_s: Sequence[float],
    wheel_speed_m_s: Sequence[float],
    geometry: RobotGeometry,
) -> tuple[float, float]:
    """
    Forward velocity and yaw rate that best explain the four rolling speeds (Mode 1).

    The reduced form of odometry.fit_chassis_twist for a Mode-1 motion (no lateral velocity):
    wheel i's contact B_i = p_i + d_i n_i rolls at
    ``s_i + d_i beta_dot_i = v cos beta_i + w (B_x,i sin beta_i - B_y,i cos beta_i)``;
    four equations, two unknowns, solved by the 2 x 2 normal equations (a few sums per sample
    instead of a general least-squares solve).

    Args:
        steer_angle_rad: beta_i, shape (4,).
        steer_rate_rad_s: d beta_i / dt, shape (4,).
        wheel_speed_m_s: Rolling speed along u_i, shape (4,).
        geometry: Wheel geometry.

    Returns:
        (v m/s, w rad/s); (0, 0) when the wheels' directions leave them undetermined.

    """
    # Plain floats: four wheels a sample, on the control path (numpy's per-call cost is larger
    # than the arithmetic, several times so on a cold cache).
    a11 = a12 = a22 = b1 = b2 = 0.0
    for cos_b, _, arm, _, rolling in wheel_rows(
        steer_angle_rad, steer_rate_rad_s, wheel_speed_m_s, geometry
    ):
        a11 += cos_b * cos_b
        a12 += cos_b * arm
        a22 += arm * arm
        b1 += cos_b * rolling
        b2 += arm * rolling
    determinant = a11 * a22 - a12 * a12
    if determinant <= 1e-9 * max(a11 * a22, 1e-12):
        return 0.0, 0.0
    return (a22 * b1 - a12 * b2) / determinant, (a11 * b2 - a12 * b1) / determinant


def band_compensation(
    sensed: float, acceleration: float, minimum: float, maximum: float
) -> tuple[float, float]:
    """
    Add ``m * acceleration`` to a force, m in [minimum, maximum] taking it closest to zero.

    ``minimum == maximum`` is a fixed compensation. The result has the sign of
    ``sensed + minimum * acceleration`` (or is zero) and never a larger magnitude.

    Args:
        sensed: Force (or torque) the DEAs report, which carries ``-m_true * acceleration``.
        acceleration: The acceleration, delayed and filtered like the sensed force.
        minimum: Lightest plausible mass (or yaw inertia), >= 0.
        maximum: Heaviest plausible one, >= minimum.

    Returns:
        (compensated force, the mass used).

    """
    if acceleration == 0.0:
        return sensed, minimum
    mass = min(max(-sensed / acceleration, minimum), maximum)
    return sensed + mass * acceleration, mass


def lag_band_compensation(
    sensed: float, accel_a: float, accel_b: float, minimum: float, maximum: float
) -> float:
    """
    Compute the band's compensation, with the acceleration delayed by either of two lags.

    The DEA's elastic lag is not known to the guide: a braking robot whose DEAs lag more (or
    less) than assumed leaves a residual after the band that reads as a push just when the
    robot stops. Explaining away what either lag (or, approximately, any lag between them)
    can explain keeps that transient from re-engaging a robot the hands have left.

    Args:
        sensed: The sensed force (or torque).
        accel_a: The acceleration delayed by one lag (filtered like the force).
        accel_b: The same delayed by the other lag.
        minimum: Lightest plausible mass (or yaw inertia).
        maximum: Heaviest plausible one.

    Returns:
        Zero when the two explanations bracket zero, else the one closer to it.

    """
    force_a, _ = band_compensation(sensed, accel_a, minimum, maximum)
    force_b, _ = band_compensation(sensed, accel_b, minimum, maximum)
    if force_a * force_b <= 0.0:
        return 0.0
    return force_a if abs(force_a) < abs(force_b) else force_b


class AccelerationObserver:
    """
    Chassis accelerations from the wheel odometry, delayed like the DEA torques.

    Differences successive odometry rates and passes them through a first-order lag that
    stands for the DEA's elasticity (minus the half sample the wheel speeds already lag by, as
    a module reports them as count differences over the sample period). The pipeline then
    filters them with the torques' own low-pass.
    """

    def __init__(self, lag_s: float, dt_s: float) -> None:
        """
        At rest.

        Args:
            lag_s: Time constant of the lag, s (0: none).
            dt_s: Sample period, s.

        """
        self._dt_s = dt_s
        self._pole = math.exp(-dt_s / lag_s) if lag_s > 0.0 else 0.0
        self.reset()

    def reset(self) -> None:
        """Forget the motion: the next sample gives zero acceleration."""
        self._previous: tuple[float, float] | None = None
        self._lagged = [0.0, 0.0]

    def step(self, velocity_m_s: float, yaw_rate_rad_s: float) -> tuple[float, float]:
        """One sample of the odometry rates in, the lagged (a_x m/s^2, alpha rad/s^2) out."""
        if self._previous is None:
            self._previous = (velocity_m_s, yaw_rate_rad_s)
        accel = (velocity_m_s - self._previous[0]) / self._dt_s
        alpha = (yaw_rate_rad_s - self._previous[1]) / self._dt_s
        self._previous = (velocity_m_s, yaw_rate_rad_s)
        pole = self._pole
        self._lagged[0] = pole * self._lagged[0] + (1.0 - pole) * accel
        self._lagged[1] = pole * self._lagged[1] + (1.0 - pole) * alpha
        return self._lagged[0], self._lagged[1]
