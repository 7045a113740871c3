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
The samples' arrival as the force guide sees it: the rate they come at, and how many are lost.

Both come from the stamps of the last ``window`` samples (the receive times the bridge gives
them). The loss is the window's span in sample periods against the samples that arrived in it,
so jitter and bursts (a stalled reader delivering five samples at once) do not count as loss;
only samples that never came do, whether the bus or DDS lost them.
"""

from __future__ import annotations

import collections

__all__ = ['SampleTiming']


class SampleTiming:
    """
    Rate and loss over a sliding window of sample stamps.

    Args:
        window: Samples in the window.
        rate_hz: The robot's sample rate (what a period is).
        max_gap_s: Two samples further apart than this are a silence (the stale check's
            business): the window starts afresh after it.

    """

    def __init__(self, window: int, rate_hz: float, max_gap_s: float) -> None:
        self._stamps: collections.deque[float] = collections.deque(maxlen=window)
        self._rate_hz = rate_hz
        self._max_gap_s = max_gap_s
        self.lost_total = 0

    @property
    def window(self) -> int:
        """Give the window's length, samples."""
        return self._stamps.maxlen

    @property
    def full(self) -> bool:
        """Tell whether the window holds ``window`` samples."""
        return len(self._stamps) == self._stamps.maxlen

    def restart(self) -> None:
        """Forget the window (after a fault or a silence: it says nothing about after)."""
        self._stamps.clear()

    def add(self, stamp_s: float) -> int:
        """
        Take the stamp of the next sample; give the sample periods since the newest (at least 1).

        The periods are counted before a silence restarts the window: a sample after a lost
        one says 2, the first sample after a silence the silence's length in periods.
        """
        stamps = self._stamps
        periods = 1
        if stamps:
            gap_s = stamp_s - stamps[-1]
            periods = max(round(gap_s * self._rate_hz), 1)
            if gap_s > self._max_gap_s or gap_s <= 0.0:
                # A silence or a stamp that goes back (a restarted clock): start afresh.
                stamps.clear()
            else:
                self.lost_total += periods - 1
        stamps.append(stamp_s)
        return periods

    @property
    def measured_rate_hz(self) -> float | None:
        """Give the rate over the window (None until it is full)."""
        if not self.full:
            return None
        return (len(self._stamps) - 1) / (self._stamps[-1] - self._stamps[0])

    @property
    def span_samples(self) -> int:
        """Count the sample periods the window spans (first and last sample included)."""
        stamps = self._stamps
        if len(stamps) < 2:
            return len(stamps)
        return round((stamps[-1] - stamps[0]) * self._rate_hz) + 1

    @property
    def lost_in_window(self) -> int:
        """Count the samples missing from the window's span."""
        return max(self.span_samples - len(self._stamps), 0)

    def set_window(self, window: int) -> None:
        """Change the window's length, keeping the newest stamps."""
        self._stamps = collections.deque(self._stamps, maxlen=window)
