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
Is a sample physically possible? The DEA torques and steer angles against what the joints can do.

A reading no joint can produce is a broken sensor, a corrupted frame or a forged sample, and
the pipeline would turn it into motion (a torque stuck at the int16 limit reads as a strong
pull; an angle beyond the mechanical stop flips the sign of a push). Each check is a condition
that holds while its cause is in the latest samples:

- range: a torque beyond the actuator's range, an angle beyond the mechanical stop plus margin;
- jump: a change between two consecutive samples faster than the joint can move (the DEA's
  elastic element and the steering servo bound the rates), judged per sample period;
- wheel speed jump: a steering axis's speed along its rolling direction (the wheel speed
  reading plus d_i times the steer rate, as the odometry reads it) that changes faster than
  the chassis can accelerate and the direction turn (the inertia compensation differences it:
  a one-sample glitch of 2.9 m/s read as a push moved the command to -0.71 m/s, measured);
- stuck: a torque reading bit-for-bit unchanged for ``stuck_samples`` samples: a live load
  cell's noise moves it by at least one LSB (0.001 N m) far more often than that;
- steer rate: a reported steer rate faster than any steer angle may change, or one the angles
  do not show: over a period (or a few lost samples, when the sample counter says how many:
  in-process) the angle's advance is the mean rate, within what the servo's
  acceleration and the module's filtering allow, so the mean over ``steer_rate_window_s`` of
  (mean of the two rates reported - advance per second) must stay within
  ``steer_rate_tolerance_rad_s``. The rate feeds the inertia compensation: a drifting one reads
  as a push (measured: a reading ramping by 5 rad/s^2 on one wheel moved a still robot at
  0.12 m/s within 4 s; capped at 1 rad/s of error, it did not).
"""

from __future__ import annotations

import collections
from dataclasses import dataclass
import math

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.parameter_fields import check_fields, parameter, same_as

__all__ = ['PlausibilityLimits', 'SensorPlausibility']


@dataclass(frozen=True)
class PlausibilityLimits:
    """What the joints can physically do (each field's declaration says where it comes from)."""

    max_dea_torque_nm: float = parameter(
        15.0,
        'Largest |DEA torque| a wheel can put on its steering axis; beyond is a broken '
        'reading (a fault). Default: the tyre friction limit of the heaviest robot '
        '(0.8 x 69 kg x g / 4 at the 0.0875 m contact offset: 11.8 N m) plus the patch '
        'scrub torque (1.2 N m), with margin; the wire carries up to 32.767, N m',
        0.1,
        32.767,
        read_only=True,
    )
    steer_limit_rad: float = parameter(
        math.pi / 2,
        'Mechanical steering range about forward (+-), rad',
        0.1,
        math.pi,
        read_only=True,
    )
    steer_margin_rad: float = parameter(
        0.05,
        'A steer angle beyond steer_limit_rad by more than this is a broken reading, rad',
        0.0,
        0.5,
        read_only=True,
    )
    max_torque_rate_nm_s: float = parameter(
        500.0,
        'Fastest change of a DEA torque (5 N m per 10 ms sample: a third of the range; the '
        'elastic element cannot change faster); faster is a broken reading, N m/s',
        1.0,
        100000.0,
        read_only=True,
    )
    max_steer_rate_rad_s: float = parameter(
        10.0,
        'Fastest change of a steer angle (several times the steering servo rate limit); '
        'faster is a broken reading, rad/s',
        0.1,
        1000.0,
        read_only=True,
    )
    steer_rate_tolerance_rad_s: float = parameter(
        1.0,
        "A steer rate reading that differs from the steer angle's advance by more than this, "
        'on the mean over steer_rate_window_s, is a broken reading (a fault). Recorded and '
        'synthetic logs: at most 0.11 rad/s; the simulated robot: 0.22, rad/s',
        0.05,
        10.0,
        read_only=True,
    )
    steer_rate_window_s: float = parameter(
        0.1,
        'Time over which a steer rate reading is compared with the steer angle (a lag of the '
        'reading shows as its change times the lag over this), s',
        0.01,
        10.0,
        read_only=True,
    )
    max_wheel_accel_m_s2: float = parameter(
        40.0,
        'Fastest change of the speed along its rolling direction of a steering axis, the '
        'wheel speed reading plus its contact offset times its steer rate (steering an offset '
        "contact rolls the wheel): the chassis's acceleration (the tyres' friction: 0.8 g at "
        'the centre, about as much again from yaw at an axis) and the turn of the rolling '
        'direction (speed x steer rate: 1.5 m/s x 10 rad/s), 31 m/s^2, with margin. Faster is '
        'a broken reading, which the inertia compensation would take for a push, m/s^2',
        1.0,
        10000.0,
        read_only=True,
    )
    stuck_samples: int = parameter(
        100,
        'A DEA torque reading bit-for-bit unchanged this many samples in a row is a stuck '
        'sensor (a live load cell moves by an LSB far more often); 0: no check',
        0,
        100000,
        read_only=True,
    )
    rate_hz: float = same_as(PipelineParams, 'rate_hz')
    wheel_contact_offset_m: tuple[float, ...] = same_as(RobotGeometry, 'wheel_contact_offset_m')

    def __post_init__(self) -> None:
        """Check each value against its declaration."""
        check_fields(self)


_WHEELS = ('front_left', 'rear_left', 'rear_right', 'front_right')

# What a wheel speed may change between two samples whatever the rate: a speed the module
# measures over a short period moves by a count or two of its encoder (one count, 2 pi x
# 0.0762 m / 60000, is 8 mm/s over 1 ms), and a steer rate read a sample off its wheel speed
# while the servo reverses leaves d beta_ddot T (0.03 m/s at 1 kHz), m/s. At 100 Hz the
# acceleration bound is above it (0.4 m/s).
_WHEEL_SPEED_NOISE_M_S = 0.1


def _wheels(indices: list[int]) -> str:
    return ', '.join(_WHEELS[i] if i < len(_WHEELS) else str(i) for i in indices)


class SensorPlausibility:
    """
    Checks each sample against the limits; remembers what the jump and stuck checks need.

    In plain floats: four readings a sample, on the control path, where numpy's per-call
    cost on a cold cache is several times the arithmetic.

    Args:
        limits: The limits.

    """

    def __init__(self, limits: PlausibilityLimits) -> None:
        self.limits = limits
        self._last_torque: list[float] | None = None
        self._last_angle: list[float] | None = None
        self._last_rate: list[float] | None = None
        self._last_speed: list[float] | None = None
        # Per wheel, the last periods' (mean rate reported - angle advance per second), rad/s,
        # and their sum (kept as they come and go: no sum over the window per sample).
        self._rate_residuals: list[collections.deque[float]] = []
        self._rate_residual_sums: list[float] = []
        self._run: list[int] = []  # identical readings in a row, per wheel
        self.condition = ''

    def restart(self) -> None:
        """Forget the previous sample (after a silence: no jump across it)."""
        self._last_torque = None
        self._last_angle = None
        self._last_rate = None
        self._last_speed = None

    def check(
        self,
        torque_nm,
        steer_angle_rad,
        periods: int = 1,
        steer_rate_rad_s=None,
        periods_counted: bool = False,
        wheel_speed_m_s=None,
    ) -> str:
        """
        Check one sample; return what is implausible in it ('' when nothing).

        Args:
            torque_nm: DEA torques, N m (finite: the supervisor checks that first), one per
                wheel (any sequence of numbers).
            steer_angle_rad: Steer angles, rad.
            periods: Sample periods since the previous sample (more than 1 when some were
                lost: the joints had that long to move).
            steer_rate_rad_s: Steer rates reported, rad/s (finite), when the sample has them.
            periods_counted: periods was counted with the sample counter (in-process), not
                rounded from receive stamps, whose jitter makes a period look like two: only
                then is the steer rate compared across a gap.
            wheel_speed_m_s: Wheel speeds reported, m/s (finite), when the sample has them;
                judged with the steer rates (a sample without either ends the comparison: no
                jump across it; the inertia compensation does not read them then either).

        """
        limits = self.limits
        max_torque = limits.max_dea_torque_nm
        stop_rad = limits.steer_limit_rad + limits.steer_margin_rad
        period_s = max(periods, 1) / limits.rate_hz
        step_nm = limits.max_torque_rate_nm_s * period_s
        step_rad = limits.max_steer_rate_rad_s * period_s
        stuck_samples = limits.stuck_samples
        last_torque, last_angle = self._last_torque, self._last_angle
        readings = list(zip(torque_nm, steer_angle_rad, strict=True))
        if last_torque is not None and len(last_torque) != len(readings):
            raise ValueError(f'{len(readings)} wheels after {len(last_torque)}')
        # One pass over the wheels (the wheels each check names, by index); the words only
        # when something is wrong.
        torques, angles, run = [], [], []
        beyond, outside, torque_jump, angle_jump, stuck = [], [], [], [], []
        for i, (torque, angle) in enumerate(readings):
            torque, angle = float(torque), float(angle)
            torques.append(torque)
            angles.append(angle)
            if abs(torque) > max_torque:
                beyond.append(i)
            if abs(angle) > stop_rad:
                outside.append(i)
            if last_torque is None:
                run.append(1)
            else:
                if abs(torque - last_torque[i]) > step_nm:
                    torque_jump.append(i)
                if abs(angle - last_angle[i]) > step_rad:
                    angle_jump.append(i)
                run.append(self._run[i] + 1 if torque == last_torque[i] else 1)
            if stuck_samples and run[i] >= stuck_samples:
                stuck.append(i)
        self._run = run
        problems = []
        if steer_rate_rad_s is not None:
            problems += self._check_rates(steer_rate_rad_s, angles, periods, periods_counted)
        if wheel_speed_m_s is None or steer_rate_rad_s is None:
            self._last_speed = None
        else:
            problems += self._check_speeds(wheel_speed_m_s, steer_rate_rad_s, period_s)
        if beyond:
            problems.append(f'DEA torque beyond +-{max_torque:g} N m on {_wheels(beyond)}')
        if outside:
            problems.append(
                f'steer angle beyond +-{stop_rad:.3f} rad (the mechanical stop) on '
                f'{_wheels(outside)}'
            )
        if torque_jump:
            problems.append(
                f'DEA torque jumped by more than {step_nm:g} N m since the last sample on '
                f'{_wheels(torque_jump)}'
            )
        if angle_jump:
            problems.append(
                f'steer angle jumped by more than {step_rad:g} rad since the last sample on '
                f'{_wheels(angle_jump)}'
            )
        if stuck:
            problems.append(
                f'DEA torque stuck (the same reading {stuck_samples} samples in a '
                f'row) on {_wheels(stuck)}'
            )
        self._last_torque = torques
        self._last_angle = angles
        self.condition = '; '.join(problems)
        return self.condition

    def _check_speeds(self, wheel_speed_m_s, steer_rate_rad_s, period_s: float) -> list[str]:
        # The axis's speed along u_i: a wheel whose module steers rolls d_i beta_dot_i less
        # (its contact swings about the axis), which a servo reversing its rate changes by
        # 0.3 m/s in a few ms (the simulated robot's 1.74 rad/s): no jump of the chassis.
        offsets = self.limits.wheel_contact_offset_m
        rows = zip(wheel_speed_m_s, offsets, steer_rate_rad_s, strict=True)
        speeds = [float(v) + d * float(r) for v, d, r in rows]
        last, self._last_speed = self._last_speed, speeds
        if last is None:
            return []
        step_m_s = max(self.limits.max_wheel_accel_m_s2 * period_s, _WHEEL_SPEED_NOISE_M_S)
        pairs = zip(speeds, last, strict=True)
        jumped = [i for i, (v, w) in enumerate(pairs) if abs(v - w) > step_m_s]
        if not jumped:
            return []
        return [
            f'wheel speed jumped by more than {step_m_s:g} m/s since the last sample on '
            f'{_wheels(jumped)} (its steering counted)'
        ]

    def _check_rates(
        self, steer_rate_rad_s, angles: list[float], periods: int, counted: bool
    ) -> list[str]:
        limits = self.limits
        rates = [float(r) for r in steer_rate_rad_s]
        if len(rates) != len(angles):
            raise ValueError(f'{len(rates)} steer rates for {len(angles)} wheels')
        window = max(round(limits.steer_rate_window_s * limits.rate_hz), 1)
        last_rate, last_angle = self._last_rate, self._last_angle
        self._last_rate = rates
        beyond = [i for i, rate in enumerate(rates) if abs(rate) > limits.max_steer_rate_rad_s]
        judged = periods == 1 or (counted and 0 < periods < window)
        if last_rate is None or last_angle is None or not judged:
            # Nothing to compare over (the first sample, a gap as long as the window, a gap
            # only the stamps tell): the comparison starts afresh. A shorter gap the counter
            # tells (lost samples) is compared over its length: restarting there would let a
            # sample lost every few periods switch the check off. Over g periods the mean of
            # the two rates is the mean rate within (g T)^2 |jerk| / 12. A stamp a few ms late
            # rounds to 2 periods with none lost: compared over 2, a wheel steering at 6 rad/s
            # would show 3 rad/s of residual.
            self._rate_residuals = [collections.deque(maxlen=window) for _ in rates]
            self._rate_residual_sums = [0.0] * len(rates)
            return self._rate_problems(beyond, [])
        disagree = []
        sums = self._rate_residual_sums
        limit = window * limits.steer_rate_tolerance_rad_s
        per_s = limits.rate_hz / periods
        for i, rate in enumerate(rates):
            residuals = self._rate_residuals[i]
            if len(residuals) == window:
                sums[i] -= residuals[0]  # about to leave the window
            residual = 0.5 * (rate + last_rate[i]) - (angles[i] - last_angle[i]) * per_s
            residuals.append(residual)
            sums[i] += residual
            if len(residuals) == window and abs(sums[i]) > limit:
                disagree.append(i)
        return self._rate_problems(beyond, disagree)

    def _rate_problems(self, beyond: list[int], disagree: list[int]) -> list[str]:
        limits = self.limits
        problems = []
        if beyond:
            problems.append(
                f'steer rate reading beyond +-{limits.max_steer_rate_rad_s:g} rad/s on '
                f'{_wheels(beyond)}'
            )
        if disagree:
            problems.append(
                f'steer rate disagrees with the steer angle (mean over '
                f'{limits.steer_rate_window_s:g} s beyond {limits.steer_rate_tolerance_rad_s:g} '
                f'rad/s) on {_wheels(disagree)}'
            )
        return problems
