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
Safety supervision of the force guide: any fault means zero velocity, and a human re-enables.

States: DISABLED (start, unless auto-enabled), ENABLED, FAULT (with the reason). A fault stops
the robot at once, resets the pipeline state and stays until the operator enables again; an
enable request is refused while the cause is still there.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass
import enum
import math

import numpy as np

__all__ = ['GuideState', 'SafetyLimits', 'SafetySupervisor']


class GuideState(enum.Enum):
    """What the force guide is doing."""

    DISABLED = 'disabled'
    ENABLED = 'enabled'
    FAULT = 'fault'


@dataclass(frozen=True)
class SafetyLimits:
    """
    Thresholds of the supervisor.

    Attributes:
        input_timeout_s: No complete sample for this long -> fault (stale input).
        rate_hz: Expected sample rate.
        rate_tolerance: Relative deviation of the measured rate that is a fault (0.3 = 30 %).
        rate_window: Samples over which the rate is measured.

    """

    input_timeout_s: float = 0.05
    rate_hz: float = 100.0
    rate_tolerance: float = 0.3
    rate_window: int = 50


class SafetySupervisor:
    """Tracks the state and decides when something is a fault."""

    def __init__(self, limits: SafetyLimits, enabled: bool = False) -> None:
        """Start DISABLED, or ENABLED when auto-enabled."""
        self.limits = limits
        self.state = GuideState.ENABLED if enabled else GuideState.DISABLED
        self.fault_reason = ''
        self.fault_count = 0
        self._intervals: collections.deque[float] = collections.deque(maxlen=limits.rate_window)
        self._last_stamp_s: float | None = None
        self._last_arrival_s: float | None = None
        self._external: dict[str, str] = {}

    @property
    def measured_rate_hz(self) -> float | None:
        """Sample rate over the window (from sample stamps), None until the window is full."""
        if len(self._intervals) < self._intervals.maxlen:
            return None
        mean = sum(self._intervals) / len(self._intervals)
        return 1.0 / mean if mean > 0 else math.inf

    def set_limits(self, limits: SafetyLimits) -> None:
        """Take new thresholds (live tuning); the rate window restarts if its length changed."""
        if limits.rate_window != self.limits.rate_window:
            self._intervals = collections.deque(self._intervals, maxlen=limits.rate_window)
        self.limits = limits

    def check_sample(
        self, stamp_s: float, arrival_s: float, torque_nm: np.ndarray, angle_rad: np.ndarray
    ) -> str:
        """Check one sample; return the fault it reveals ('' when fine)."""
        if self._last_stamp_s is not None:
            interval = stamp_s - self._last_stamp_s
            # A gap longer than the input timeout is the stale check's business, not a rate.
            if interval <= self.limits.input_timeout_s:
                self._intervals.append(interval)
        self._last_stamp_s = stamp_s
        self._last_arrival_s = arrival_s
        if not (np.all(np.isfinite(torque_nm)) and np.all(np.isfinite(angle_rad))):
            return 'non-finite torque or steer angle in the sample'
        rate = self.measured_rate_hz
        limits = self.limits
        if rate is not None and abs(rate / limits.rate_hz - 1.0) > limits.rate_tolerance:
            return (
                f'sample rate {rate:.1f} Hz is far from rate_hz {limits.rate_hz:g} Hz '
                f'(tolerance {limits.rate_tolerance:.0%})'
            )
        if self._external:
            return '; '.join(self._external.values())
        return ''

    def check_stale(self, now_s: float) -> str:
        """Return a fault if no sample arrived for input_timeout_s ('' otherwise)."""
        if self._last_arrival_s is None:
            return ''
        silence_s = now_s - self._last_arrival_s
        if silence_s > self.limits.input_timeout_s:
            return f'stale input: no complete sample for {silence_s * 1000:.0f} ms'
        return ''

    @property
    def external_reasons(self) -> tuple[str, ...]:
        """Fault conditions outside the samples that hold now (robot fault, e-stop)."""
        return tuple(self._external.values())

    def set_external(self, source: str, reason: str) -> None:
        """Set a fault condition outside the samples (robot fault, e-stop); '' clears it."""
        if reason:
            self._external[source] = reason
        else:
            self._external.pop(source, None)

    def fault(self, reason: str) -> bool:
        """Enter FAULT (from any state but FAULT); return True if this is a new fault."""
        if self.state is GuideState.FAULT:
            return False
        self.state = GuideState.FAULT
        self.fault_reason = reason
        self.fault_count += 1
        # A rate measured before the fault says nothing about after it.
        self._intervals.clear()
        self._last_stamp_s = None
        return True

    def enable(self, on: bool, now_s: float) -> tuple[bool, str]:
        """Operator request; refused while a fault's cause persists."""
        if not on:
            self.state = GuideState.DISABLED
            return True, 'disabled'
        if self._external:
            return False, 'cannot enable: ' + '; '.join(self._external.values())
        stale = self.check_stale(now_s)
        if stale:
            return False, f'cannot enable: {stale}'
        was_fault = self.state is GuideState.FAULT
        self._intervals.clear()
        self.state = GuideState.ENABLED
        self.fault_reason = ''
        return True, 'enabled after fault' if was_fault else 'enabled'
