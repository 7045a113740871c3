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
Stage 2: a bank of identical low-pass filters, one per wheel.

The paper's Chebyshev type I (designed and run exactly as the paper's pipeline specifies,
through scipy's sosfilt), or a Butterworth: the Chebyshev's 4th order at 5 Hz delays the torques by
86-107 ms, which closes the loop through the robot's own inertia with too much phase lag; a 2nd
order Butterworth at 10-15 Hz delays them by 15-25 ms. The Butterworth bank runs the sections in
plain numpy (transposed direct form II), a few array operations per sample and no scipy call.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

__all__ = [
    'BUTTERWORTH',
    'CHEBYSHEV',
    'FILTER_TYPES',
    'ChebyshevFilterBank',
    'SosFilterBank',
    'design_butterworth_sos',
    'design_chebyshev_sos',
]

CHEBYSHEV = 'chebyshev'
BUTTERWORTH = 'butterworth'
FILTER_TYPES = (CHEBYSHEV, BUTTERWORTH)


def design_chebyshev_sos(
    order: int, ripple_db: float, cutoff_hz: float, rate_hz: float
) -> np.ndarray:
    """
    Design the low-pass exactly as the paper's pipeline prescribes.

    Args:
        order: Filter order N.
        ripple_db: Pass-band ripple rp, dB.
        cutoff_hz: Pass-band edge Wn, Hz (below rate_hz / 2).
        rate_hz: Sampling rate fs, Hz.

    Returns:
        Second-order sections, shape (n_sections, 6).

    """
    return signal.cheby1(
        N=order, rp=ripple_db, Wn=cutoff_hz, btype='low', fs=rate_hz, output='sos'
    )


def design_butterworth_sos(order: int, cutoff_hz: float, rate_hz: float) -> np.ndarray:
    """
    Design a Butterworth low-pass (maximally flat, unit DC gain) as second-order sections.

    Args:
        order: Filter order N.
        cutoff_hz: -3 dB frequency, Hz (below rate_hz / 2).
        rate_hz: Sampling rate, Hz.

    Returns:
        Second-order sections, shape (n_sections, 6).

    """
    return signal.butter(N=order, Wn=cutoff_hz, btype='low', fs=rate_hz, output='sos')


def _dc_gain(sos: np.ndarray) -> float:
    return float(np.prod(np.sum(sos[:, :3], axis=1) / np.sum(sos[:, 3:], axis=1)))


class SosFilterBank:
    """
    Filters ``channels`` signals with the same second-order sections, in plain numpy.

    Same interface as :class:`ChebyshevFilterBank`; transposed direct form II per section,
    the state ``(z1, z2)`` of each section and channel in two arrays.
    """

    def __init__(self, sos: np.ndarray, channels: int) -> None:
        """Create the bank with a zero initial state."""
        self._channels = channels
        self._set_sos(sos)
        self._z1 = np.zeros((self._sos.shape[0], channels))
        self._z2 = np.zeros((self._sos.shape[0], channels))
        self._last_output = np.zeros(channels)

    def _set_sos(self, sos: np.ndarray) -> None:
        sos = np.array(sos, dtype=float)
        # Normalised so that a0 = 1, one row of plain floats per section.
        self._sos = sos
        self._sections = [
            tuple(float(c) for c in row[:3] / row[3]) + tuple(float(c) for c in row[4:] / row[3])
            for row in sos
        ]

    @property
    def sos(self) -> np.ndarray:
        """Give the design in use (a copy)."""
        return self._sos.copy()

    @property
    def last_output(self) -> np.ndarray:
        """Give the outputs of the latest step (a copy)."""
        return self._last_output.copy()

    def reset(self) -> None:
        """Return to the zero initial state."""
        self._z1[...] = 0.0
        self._z2[...] = 0.0
        self._last_output[...] = 0.0

    def step(self, sample: np.ndarray) -> np.ndarray:
        """Filter one sample of every channel (a new array, shape (channels,))."""
        x = np.asarray(sample, dtype=float)
        for k, (b0, b1, b2, a1, a2) in enumerate(self._sections):
            z1, z2 = self._z1[k], self._z2[k]
            y = b0 * x + z1
            z1[:] = b1 * x - a1 * y + z2
            z2[:] = b2 * x - a2 * y
            x = y
        self._last_output = x
        return x.copy()

    def redesign(self, sos: np.ndarray, output: np.ndarray | None = None) -> None:
        """Switch to a new design without a jump in the output (see ChebyshevFilterBank)."""
        sos = np.array(sos, dtype=float)
        if output is not None:
            self._last_output = np.array(output, dtype=float)
        held_input = self._last_output / _dc_gain(sos)
        unit_step_zi = signal.sosfilt_zi(sos)
        self._set_sos(sos)
        self._z1 = unit_step_zi[:, np.newaxis, 0] * held_input[np.newaxis, :]
        self._z2 = unit_step_zi[:, np.newaxis, 1] * held_input[np.newaxis, :]


class ChebyshevFilterBank:
    """
    Filters ``channels`` signals with the same design, all in one scipy call per sample.

    One ``sosfilt`` call costs about 25 us whatever the number of channels, so the four wheels
    share one call instead of four.
    """

    def __init__(self, sos: np.ndarray, channels: int) -> None:
        """
        Create the bank with a zero initial state.

        Args:
            sos: Second-order sections, shape (n_sections, 6).
            channels: Number of independent signals.

        """
        self._channels = channels
        self._sos = np.array(sos, dtype=float)
        self._zi = np.zeros((self._sos.shape[0], channels, 2))
        self._last_output = np.zeros(channels)

    @property
    def sos(self) -> np.ndarray:
        """Give the design in use (a copy)."""
        return self._sos.copy()

    @property
    def last_output(self) -> np.ndarray:
        """Give the outputs of the latest step (a copy)."""
        return self._last_output.copy()

    def reset(self) -> None:
        """Return to the zero initial state."""
        self._zi[...] = 0.0
        self._last_output[...] = 0.0

    def step(self, sample: np.ndarray) -> np.ndarray:
        """
        Filter one sample of every channel.

        Args:
            sample: Shape (channels,).

        Returns:
            The filtered sample, shape (channels,), a new array.

        """
        output, self._zi = signal.sosfilt(
            self._sos, np.reshape(sample, (self._channels, 1)), axis=1, zi=self._zi
        )
        self._last_output = output[:, 0]
        return self._last_output.copy()

    def redesign(self, sos: np.ndarray, output: np.ndarray | None = None) -> None:
        """
        Switch to a new design without a jump in the output.

        The new filter starts in the steady state whose output is the current output: the
        state it would have reached with its input held at ``last_output / dc_gain`` for ever
        (``sosfilt_zi`` scaled per channel). From there the new dynamics carry the output to
        the new steady value smoothly. A zero state would instead drop the output to zero for
        one sample, and an unscaled one would jump by the ratio of the two DC gains.

        Args:
            sos: The new second-order sections, any number of sections.
            output: Start from this output instead of the latest one (a new bank taking over
                from another).

        """
        sos = np.array(sos, dtype=float)
        if output is not None:
            self._last_output = np.array(output, dtype=float)
        dc_gain = float(np.prod(np.sum(sos[:, :3], axis=1) / np.sum(sos[:, 3:], axis=1)))
        held_input = self._last_output / dc_gain
        unit_step_zi = signal.sosfilt_zi(sos)  # (n_sections, 2), steady state for input 1
        self._zi = unit_step_zi[:, np.newaxis, :] * held_input[np.newaxis, :, np.newaxis]
        self._sos = sos
