"""Inertia compensation: the chassis' own inertia, seen by the DEAs, taken out of the wrench.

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

import math

import numpy as np

from azimut_force_guide.core.geometry import RobotGeometry

__all__ = ['AccelerationObserver', 'LagSelector', 'band_compensation', 'mode1_chassis_rates']


def mode1_chassis_rates(
    steer_angle_rad: np.ndarray,
    steer_rate_rad_s: np.ndarray,
    wheel_speed_m_s: np.ndarray,
    geometry: RobotGeometry,
) -> tuple[float, float]:
    """Forward velocity and yaw rate that best explain the four rolling speeds (Mode 1).

    The reduced form of odometry.fit_chassis_twist for a Mode-1 motion (no lateral velocity):
    wheel i's contact B_i = p_i + d_i n_i rolls at
    ``s_i + d_i beta_dot_i = v cos beta_i + w (B_x,i sin beta_i - B_y,i cos beta_i)``;
    four equations, two unknowns, solved by the 2 x 2 normal equations (a few array operations
    per sample instead of a general least-squares solve).

    Args:
        steer_angle_rad: beta_i, shape (4,).
        steer_rate_rad_s: d beta_i / dt, shape (4,).
        wheel_speed_m_s: Rolling speed along u_i, shape (4,).
        geometry: Wheel geometry.

    Returns:
        (v m/s, w rad/s); (0, 0) when the wheels' directions leave them undetermined.
    """
    cos_b, sin_b = np.cos(steer_angle_rad), np.sin(steer_angle_rad)
    contact_x = geometry.x - geometry.d * sin_b
    contact_y = geometry.y + geometry.d * cos_b
    arm = contact_x * sin_b - contact_y * cos_b
    rolling = wheel_speed_m_s + geometry.d * steer_rate_rad_s
    a11 = float(cos_b @ cos_b)
    a12 = float(cos_b @ arm)
    a22 = float(arm @ arm)
    b1 = float(cos_b @ rolling)
    b2 = float(arm @ rolling)
    determinant = a11 * a22 - a12 * a12
    if determinant <= 1e-9 * max(a11 * a22, 1e-12):
        return 0.0, 0.0
    return (a22 * b1 - a12 * b2) / determinant, (a11 * b2 - a12 * b1) / determinant


def band_compensation(
    sensed: float, acceleration: float, minimum: float, maximum: float
) -> tuple[float, float]:
    """Add ``m * acceleration`` to a force, m in [minimum, maximum] taking it closest to zero.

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


class AccelerationObserver:
    """Chassis accelerations from the wheel odometry, delayed like the DEA torques.

    Differences successive odometry rates and passes them through first-order lags that stand
    for the DEA's elasticity (minus the half sample the wheel speeds already lag by, as a
    module reports them as count differences over the sample period): one lag, or several
    candidates for :class:`LagSelector` to choose from. The pipeline then filters them with
    the torques' own low-pass.
    """

    def __init__(self, lag_s: float | tuple[float, ...], dt_s: float) -> None:
        """At rest.

        Args:
            lag_s: Time constant of the lag, s (0: none), or a tuple of candidate lags.
            dt_s: Sample period, s.
        """
        self._dt_s = dt_s
        lags = lag_s if isinstance(lag_s, tuple) else (lag_s,)
        self._single = not isinstance(lag_s, tuple)
        self._poles = np.array([math.exp(-dt_s / t) if t > 0.0 else 0.0 for t in lags])
        self.reset()

    def reset(self) -> None:
        """Forget the motion: the next sample gives zero acceleration."""
        self._previous: tuple[float, float] | None = None
        self._lagged = np.zeros((2, len(self._poles)))

    def step(self, velocity_m_s: float, yaw_rate_rad_s: float):
        """One sample of the odometry rates in, the lagged accelerations out.

        Returns:
            (a_x m/s^2, alpha rad/s^2) for one lag; for candidate lags two arrays (a_x per
            candidate, alpha per candidate).
        """
        if self._previous is None:
            self._previous = (velocity_m_s, yaw_rate_rad_s)
        accel = (velocity_m_s - self._previous[0]) / self._dt_s
        alpha = (yaw_rate_rad_s - self._previous[1]) / self._dt_s
        self._previous = (velocity_m_s, yaw_rate_rad_s)
        lagged, poles = self._lagged, self._poles
        lagged[0] = poles * lagged[0] + (1.0 - poles) * accel
        lagged[1] = poles * lagged[1] + (1.0 - poles) * alpha
        if self._single:
            return float(lagged[0, 0]), float(lagged[1, 0])
        return lagged[0].copy(), lagged[1].copy()


class LagSelector:
    """Picks, among candidate lags, the one whose delayed acceleration best explains the force.

    The DEA's elastic lag is a property of the actuator that a guide cannot assume (0-100 ms
    across plausible designs), and a compensation delayed by the wrong lag leaves a residual
    out of phase with the motion, which destabilises the loop as surely as no compensation.
    Above about 1 Hz the sensed force is dominated by the robot's own inertia (the user's arm,
    a spring-damper, contributes a few per cent of ``M a`` there), so for each candidate j the
    high-passed force y and the high-passed, identically filtered acceleration x_j are
    regressed, ``y = -m_j x_j``, with exponential forgetting; the candidate with the smallest
    residual ``S_yy - S_xy,j^2 / S_xx,j`` wins. Its mass m_j is reported (not used: the
    admittance's compensation mass stays the band's lightest).
    """

    def __init__(
        self,
        candidates_s: tuple[float, ...],
        initial: int,
        dt_s: float,
        high_pass_hz: float = 1.0,
        low_pass_hz: float = 4.0,
        memory_s: float = 10.0,
        min_excitation: float = 1e-3,
    ) -> None:
        """Start with the candidate at index ``initial``.

        Args:
            candidates_s: The candidate lags, s.
            initial: Index of the candidate used until the data say otherwise.
            dt_s: Sample period, s.
            high_pass_hz: Corner of the first-order high-pass on both signals.
            low_pass_hz: Corner of the first-order low-pass on both (the wheel speeds'
                quantisation makes the acceleration noisy above a few Hz, and noise in the
                regressor biases every mass low).
            memory_s: Time constant of the exponential forgetting.
            min_excitation: Below this S_xx (m^2/s^4) of the least excited candidate the
                choice stays (too little motion to judge).
        """
        self.candidates_s = candidates_s
        self._initial = initial
        tau = 1.0 / (2.0 * math.pi * high_pass_hz)
        self._hp = tau / (tau + dt_s)
        self._lp = 1.0 - math.exp(-2.0 * math.pi * low_pass_hz * dt_s)
        self._forget = math.exp(-dt_s / memory_s)
        self._min_excitation = min_excitation
        self.reset()

    def reset(self) -> None:
        """Forget the statistics, back to the initial candidate."""
        n = len(self.candidates_s)
        self.index = self._initial
        self.mass_kg = 0.0
        self._x_prev = np.zeros(n)
        self._x_hp = np.zeros(n)
        self._y_prev = 0.0
        self._y_hp = 0.0
        self._x_band = np.zeros(n)
        self._y_band = 0.0
        self._sxx = np.zeros(n)
        self._sxy = np.zeros(n)
        self._syy = 0.0

    def step(self, force_n: float, accelerations: np.ndarray) -> int:
        """One sample: the filtered sensed force and the filtered candidate accelerations.

        Returns:
            The index of the candidate to use now.
        """
        hp, forget = self._hp, self._forget
        self._x_hp = hp * (self._x_hp + accelerations - self._x_prev)
        self._x_prev = accelerations
        self._y_hp = hp * (self._y_hp + force_n - self._y_prev)
        self._y_prev = force_n
        self._x_band = self._x_band + self._lp * (self._x_hp - self._x_band)
        self._y_band = self._y_band + self._lp * (self._y_hp - self._y_band)
        x, y = self._x_band, self._y_band
        self._sxx = forget * self._sxx + x * x
        self._sxy = forget * self._sxy + x * y
        self._syy = forget * self._syy + y * y
        if float(np.min(self._sxx)) > self._min_excitation:
            explained = self._sxy * self._sxy / self._sxx
            best = int(np.argmax(np.where(self._sxy < 0.0, explained, -1.0)))
            if self._sxy[best] < 0.0:
                self.index = best
                self.mass_kg = float(-self._sxy[best] / self._sxx[best])
        return self.index
