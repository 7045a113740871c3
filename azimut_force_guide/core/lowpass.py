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

"""Stage 2: a bank of identical Chebyshev type I low-pass filters, one per wheel."""

from __future__ import annotations

import numpy as np
from scipy import signal

__all__ = ['ChebyshevFilterBank', 'design_chebyshev_sos']


def design_chebyshev_sos(
    order: int, ripple_db: float, cutoff_hz: float, rate_hz: float
) -> np.ndarray:
    """
    Design the low-pass exactly as force-guide-pipeline.md prescribes.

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
        """Design in use (a copy)."""
        return self._sos.copy()

    @property
    def last_output(self) -> np.ndarray:
        """Output of the latest step (a copy)."""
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

    def redesign(self, sos: np.ndarray) -> None:
        """
        Switch to a new design without a jump in the output.

        The new filter starts in the steady state whose output is the current output: the
        state it would have reached with its input held at ``last_output / dc_gain`` for ever
        (``sosfilt_zi`` scaled per channel). From there the new dynamics carry the output to
        the new steady value smoothly. A zero state would instead drop the output to zero for
        one sample, and an unscaled one would jump by the ratio of the two DC gains.

        Args:
            sos: The new second-order sections, any number of sections.

        """
        sos = np.array(sos, dtype=float)
        dc_gain = float(np.prod(np.sum(sos[:, :3], axis=1) / np.sum(sos[:, 3:], axis=1)))
        held_input = self._last_output / dc_gain
        unit_step_zi = signal.sosfilt_zi(sos)  # (n_sections, 2), steady state for input 1
        self._zi = unit_step_zi[:, np.newaxis, :] * held_input[np.newaxis, :, np.newaxis]
        self._sos = sos
