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
then only needs to cover the noise). The tare is limited to a friction-sized offset per
wheel, so that a hand on the handle at enable cannot be tared away as an offset.
"""

from __future__ import annotations

import numpy as np

__all__ = ['TorqueTare']


class TorqueTare:
    """Averages ``samples`` torque samples after :meth:`start`, then holds the offset."""

    def __init__(self, samples: int, limit_nm: float, channels: int = 4) -> None:
        """
        No offset yet, not collecting.

        Args:
            samples: Samples to average (0: the tare is off).
            limit_nm: Largest offset per wheel, N m (larger averages are clipped to it).
            channels: Number of DEAs.

        """
        self.samples = samples
        self.limit_nm = limit_nm
        # Plain floats: one sample is four values, on the control path.
        self._offset = [0.0] * channels
        self._sum = [0.0] * channels
        self._count = samples  # not collecting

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
        self._sum = [0.0] * len(self._sum)
        self._count = 0

    def step(self, torque_nm: np.ndarray) -> np.ndarray:
        """
        Subtract the offset from one sample (and collect it while taring).

        Returns:
            The torques less the offset in force (the previous one while collecting).

        """
        return np.array(self.step_values(np.asarray(torque_nm, dtype=float).tolist()))

    def step_values(self, torque_nm: list[float]) -> list[float]:
        """Do :meth:`step` on a list of floats; give a list (no arrays)."""
        tared = [t - o for t, o in zip(torque_nm, self._offset, strict=True)]
        if self._count < self.samples:
            self._sum = [s + t for s, t in zip(self._sum, torque_nm, strict=True)]
            self._count += 1
            if self._count == self.samples:
                limit = self.limit_nm
                self._offset = [min(max(s / self.samples, -limit), limit) for s in self._sum]
        return tared

    def step_block(self, torque_nm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Do :meth:`step` on n samples at once.

        Args:
            torque_nm: Shape (n, channels), oldest first.

        Returns:
            The tared torques, shape (n, channels), and which samples were being collected.

        """
        torque_nm = np.asarray(torque_nm, dtype=float)
        collecting = np.zeros(len(torque_nm), dtype=bool)
        tared = torque_nm - self.offset_nm
        taken = min(len(torque_nm), max(self.samples - self._count, 0))
        if taken:
            collecting[:taken] = True
            for row in torque_nm[:taken].tolist():
                self.step_values(row)  # sample by sample: the same sums, to the last bit
            tared[taken:] = torque_nm[taken:] - self.offset_nm
        return tared, collecting
