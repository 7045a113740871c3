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
Torque tare: the DEAs' standing offsets, measured while the handle is free, subtracted after.

A DEA's zero drifts and its gearbox holds a friction torque of a few hundredths of a N m per
wheel: with a dead band wide enough to hide them (the paper's 0.1 N m) every push loses
4 x 0.1 / 0.0875 = 4.6 N. Averaged over a few samples at enable, while nobody holds the handle
and the robot stands still, the offsets can be subtracted and the dead band made narrow (it
then only needs to cover the noise).

Torques alone cannot tell an offset from a hand, but a hand pushes, and it is not still: the
offsets, taken through the wrench reconstruction, add up to the wrench the tare would take
away, and an offset does not move between the window's two halves. A tare whose wrench is
above ``max_force_n`` or ``max_torque_nm``, whose torques moved by more than
``steadiness_nm`` (a hand, or a robot still settling after it let go), or taken while a
handle switch shows a hand, is refused and measured again; the input stays at zero, so the
robot stands still until the handle is free. A push it does take leaves, once released, a
pull no larger than those bounds: below the hands-off thresholds, so the robot still stops.
(Clipped instead, as before, an 8 N push at enable drove the simulated robot backwards at
0.2 m/s once let go.)

Each wheel's offset is also clipped to ``limit_nm``: a robot that stopped with its wheels
pulling against each other reads large torques that add up to no wrench (measured in the
simulator: up to 5 N m a wheel after a trial). That stress is no offset: it goes when the
wheels roll, and what was tared of it would then read as a push at other steer angles (up to
2.3 N at 0.05 N m a wheel, 6.8 N at 0.15).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.wrench import applied_wrench, AppliedWrench
import numpy as np

__all__ = ['TareBounds', 'TorqueTare']

_SWITCH_SHOWS_A_HAND = 'the handle switch shows a hand'


@dataclass(frozen=True)
class TareBounds:
    """
    What standing readings a tare takes for the DEAs' offsets.

    Attributes:
        limit_nm: Largest offset per wheel, N m (a larger mean is clipped to it).
        max_force_n: Largest force the offsets may add up to, N (more: refused).
        max_torque_nm: Largest torque about z they may add up to, N m (more: refused).
        steadiness_nm: Largest change of a wheel's mean torque between the window's first
            and second half, N m (more: refused).

    """

    limit_nm: float = math.inf
    max_force_n: float = math.inf
    max_torque_nm: float = math.inf
    steadiness_nm: float = math.inf


class TorqueTare:
    """Averages ``samples`` torque samples after :meth:`start`, then holds the offset."""

    #: Tares refused since :meth:`start` (a hand on the handle).
    refusals: int
    #: Why the last one was, in words ('' before any).
    refusal: str
    #: The wrench it would have taken away (None: refused for another reason, or none).
    refused_wrench: AppliedWrench | None

    def __init__(
        self,
        samples: int,
        bounds: TareBounds = TareBounds(),
        geometry: RobotGeometry | None = None,
        channels: int = 4,
    ) -> None:
        """
        No offset yet, not collecting.

        Args:
            samples: Samples to average (0: the tare is off).
            bounds: What it takes for offsets.
            geometry: Wheel positions and contact offsets (the wrench of the offsets).
            channels: Number of DEAs.

        """
        self.samples = samples
        self.bounds = bounds
        self.geometry = RobotGeometry() if geometry is None else geometry
        # Plain floats: one sample is four values, on the control path.
        self._offset = [0.0] * channels
        self._sum = [0.0] * channels
        self._first = self._sum  # the first half's sum, once it is complete
        self._count = samples  # not collecting
        self.refusals = 0
        self.refusal = ''
        self.refused_wrench = None

    @property
    def offset_nm(self) -> np.ndarray:
        """Give the offset in force per DEA, N m."""
        return np.array(self._offset)

    @property
    def collecting(self) -> bool:
        """Tell whether samples are being averaged."""
        return self._count < self.samples

    def start(self) -> None:
        """Average the next ``samples`` samples (a new enable)."""
        self._restart()
        self.refusals = 0
        self.refusal = ''
        self.refused_wrench = None

    def step(
        self, torque_nm: np.ndarray, steer_angle_rad: np.ndarray, contact: bool = False
    ) -> np.ndarray:
        """
        Subtract the offset from one sample (and collect it while taring).

        Args:
            torque_nm: One sample's DEA torques, N m.
            steer_angle_rad: Its steer angles, rad (the wrench of the offsets).
            contact: A handle switch shows a hand: the tare starts again.

        Returns:
            The torques less the offset in force (the previous one while collecting).

        """
        values = np.asarray(torque_nm, dtype=float).tolist()
        angles = np.asarray(steer_angle_rad, dtype=float).tolist()
        return np.array(self.step_values(values, angles, contact))

    def step_values(
        self, torque_nm: list[float], steer_angle_rad: list[float], contact: bool = False
    ) -> list[float]:
        """Do :meth:`step` on lists of floats; give a list (no arrays)."""
        tared = [t - o for t, o in zip(torque_nm, self._offset, strict=True)]
        if self._count < self.samples:
            if contact:
                # One refusal per hand: while it stays, the window stays empty.
                if self._count or self.refusal != _SWITCH_SHOWS_A_HAND:
                    self._refuse(_SWITCH_SHOWS_A_HAND)
                return tared
            self._sum = [s + t for s, t in zip(self._sum, torque_nm, strict=True)]
            self._count += 1
            if self._count == self.samples // 2:
                self._first = self._sum
            if self._count == self.samples:
                self._finish(steer_angle_rad)
        return tared

    def _finish(self, steer_angle_rad: list[float]) -> None:
        bounds = self.bounds
        half = self.samples // 2
        if half:
            rest = self.samples - half
            moved_nm = max(
                abs((s - f) / rest - f / half) for s, f in zip(self._sum, self._first, strict=True)
            )
            if moved_nm > bounds.steadiness_nm:
                self._refuse(
                    f'a DEA torque moved by {moved_nm:.3f} N m during it (offsets stay '
                    f'within {bounds.steadiness_nm:g} N m)'
                )
                return
        limit = bounds.limit_nm
        offset = [min(max(s / self.samples, -limit), limit) for s in self._sum]
        wrench = applied_wrench(offset, steer_angle_rad, self.geometry)
        force_n = math.hypot(wrench.force_x_n, wrench.force_y_n)
        torque_nm = abs(wrench.torque_z_nm)
        if force_n > bounds.max_force_n or torque_nm > bounds.max_torque_nm:
            self._refuse(
                f'the DEAs add up to {force_n:.1f} N and {torque_nm:.2f} N m at rest (offsets '
                f'give at most {bounds.max_force_n:g} N and {bounds.max_torque_nm:g} N m)',
                wrench,
            )
        else:
            self._offset = offset

    def _refuse(self, why: str, wrench: AppliedWrench | None = None) -> None:
        # A hand, not offsets: the previous offset stays, the tare starts again.
        self.refusals += 1
        self.refusal = why
        self.refused_wrench = wrench
        self._restart()

    def _restart(self) -> None:
        self._sum = [0.0] * len(self._sum)
        self._first = self._sum
        self._count = 0

    def step_block(
        self, torque_nm: np.ndarray, steer_angle_rad: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """
        Do :meth:`step` on n samples at once (no handle switch).

        Args:
            torque_nm: Shape (n, channels), oldest first.
            steer_angle_rad: The same samples' steer angles, shape (n, channels).

        Returns:
            The tared torques, shape (n, channels), and which samples were being collected.

        """
        torque_nm = np.asarray(torque_nm, dtype=float)
        steer_angle_rad = np.asarray(steer_angle_rad, dtype=float)
        collecting = np.zeros(len(torque_nm), dtype=bool)
        tared = torque_nm - self.offset_nm
        row = 0
        # Sample by sample while collecting, through step_values (the same sums to the last
        # bit, and a refused tare starts again), then the offset in force for the rest.
        while row < len(torque_nm) and self.collecting:
            collecting[row] = True
            self.step_values(torque_nm[row].tolist(), steer_angle_rad[row].tolist())
            row += 1
        if row:
            tared[row:] = torque_nm[row:] - self.offset_nm
        return tared, collecting
