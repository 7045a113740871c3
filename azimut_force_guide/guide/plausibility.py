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
- stuck: a torque reading bit-for-bit unchanged for ``stuck_samples`` samples: a live load
  cell's noise moves it by at least one LSB (0.001 N m) far more often than that.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

__all__ = ['PlausibilityLimits', 'SensorPlausibility']


@dataclass(frozen=True)
class PlausibilityLimits:
    """
    What the joints can physically do (the parameters' defaults say where each comes from).

    Attributes:
        max_dea_torque_nm: Largest |torque| a DEA can sense, N m.
        steer_limit_rad: Mechanical steering range, +- about forward, rad.
        steer_margin_rad: Tolerance beyond it (encoder offset, overshoot), rad.
        max_torque_rate_nm_s: Fastest change of a DEA torque, N m/s.
        max_steer_rate_rad_s: Fastest change of a steer angle, rad/s.
        stuck_samples: Identical torque readings in a row that are a stuck sensor (0: off).
        rate_hz: Sample rate (the jump checks compare consecutive samples).

    """

    max_dea_torque_nm: float = 15.0
    steer_limit_rad: float = math.pi / 2
    steer_margin_rad: float = 0.05
    max_torque_rate_nm_s: float = 500.0
    max_steer_rate_rad_s: float = 10.0
    stuck_samples: int = 100
    rate_hz: float = 100.0


_WHEELS = ('front_left', 'rear_left', 'rear_right', 'front_right')


def _wheels(mask: np.ndarray) -> str:
    return ', '.join(_WHEELS[i] if i < len(_WHEELS) else str(i) for i in np.flatnonzero(mask))


class SensorPlausibility:
    """
    Checks each sample against the limits; remembers what the jump and stuck checks need.

    Args:
        limits: The limits.

    """

    def __init__(self, limits: PlausibilityLimits) -> None:
        self.limits = limits
        self._last_torque: np.ndarray | None = None
        self._last_angle: np.ndarray | None = None
        self._run: np.ndarray | None = None  # identical readings in a row, per wheel
        self.condition = ''

    def restart(self) -> None:
        """Forget the previous sample (after a silence: no jump across it)."""
        self._last_torque = None
        self._last_angle = None

    def check(
        self, torque_nm: np.ndarray, steer_angle_rad: np.ndarray, periods: int = 1
    ) -> str:
        """
        Check one sample; return what is implausible in it ('' when nothing).

        Args:
            torque_nm: DEA torques, N m (finite: the supervisor checks that first).
            steer_angle_rad: Steer angles, rad.
            periods: Sample periods since the previous sample (more than 1 when some were
                lost: the joints had that long to move).

        """
        limits = self.limits
        torque_nm = np.asarray(torque_nm, dtype=float)
        steer_angle_rad = np.asarray(steer_angle_rad, dtype=float)
        problems = []
        beyond = np.abs(torque_nm) > limits.max_dea_torque_nm
        if beyond.any():
            problems.append(
                f'DEA torque beyond +-{limits.max_dea_torque_nm:g} N m on {_wheels(beyond)}'
            )
        stop_rad = limits.steer_limit_rad + limits.steer_margin_rad
        outside = np.abs(steer_angle_rad) > stop_rad
        if outside.any():
            problems.append(
                f'steer angle beyond +-{stop_rad:.3f} rad (the mechanical stop) on '
                f'{_wheels(outside)}'
            )
        period_s = max(periods, 1) / limits.rate_hz
        if self._last_torque is not None:
            step_nm = limits.max_torque_rate_nm_s * period_s
            torque_jump = np.abs(torque_nm - self._last_torque) > step_nm
            if torque_jump.any():
                problems.append(
                    f'DEA torque jumped by more than {step_nm:g} N m since the last sample on '
                    f'{_wheels(torque_jump)}'
                )
            step_rad = limits.max_steer_rate_rad_s * period_s
            angle_jump = np.abs(steer_angle_rad - self._last_angle) > step_rad
            if angle_jump.any():
                problems.append(
                    f'steer angle jumped by more than {step_rad:g} rad since the last sample on '
                    f'{_wheels(angle_jump)}'
                )
            self._run = np.where(torque_nm == self._last_torque, self._run + 1, 1)
        else:
            self._run = np.ones(len(torque_nm), dtype=int)
        if limits.stuck_samples:
            stuck = self._run >= limits.stuck_samples
            if stuck.any():
                problems.append(
                    f'DEA torque stuck (the same reading {limits.stuck_samples} samples in a '
                    f'row) on {_wheels(stuck)}'
                )
        self._last_torque = torque_nm
        self._last_angle = steer_angle_rad
        self.condition = '; '.join(problems)
        return self.condition
