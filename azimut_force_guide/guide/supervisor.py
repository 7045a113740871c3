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
Safety supervision of the force guide: any fault means zero velocity, and a person re-enables.

States: DISABLED (start, unless auto-enabled), ENABLED, FAULT (with the reason). A fault stops
the robot at once, resets the pipeline state and stays until a person enables again. Every
condition that can fault the guide holds while its cause is there, and an enable request is
refused, with the reason, while any of them holds:

- the latest sample: non-finite, implausible (guide/plausibility.py), a wheel speed beyond
  any the wheels reach, or stamped out of step with its arrival (before or the same as the
  one before it, or a silence after it that its arrival did not show);
- the sample rate over the last ``rate_window_samples`` samples, off by more than
  ``rate_tolerance``;
- samples lost (between the robot and the guide, bus or DDS) beyond
  ``max_sample_loss_fraction`` of the last ``sample_loss_window`` samples;
- no sample for ``input_timeout_s`` (stale input);
- outside conditions the bridge reports (a robot fault, the e-stop).

After a fault, a full rate window of good samples must have come since, and since the last
sample that showed a problem or the last silence, so that the rate and the loss are measured
on samples of after the fault, not assumed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
import enum
import math

from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.errors import ConfigError
from azimut_force_guide.guide.plausibility import PlausibilityLimits, SensorPlausibility
from azimut_force_guide.guide.sample_timing import SampleTiming
from azimut_force_guide.parameter_fields import check_fields, parameter, same_as
from azimut_force_guide.protocol.assembly import COUNTER_MODULO

# The wheels reach 1.47 m/s (max_wheel_speed_m_s's range): a reading beyond twice that is a
# broken encoder or a forged message, and the inertia compensation would differentiate it.
MAX_WHEEL_SPEED_READING_M_S = 3.0

__all__ = ['GuideState', 'MAX_WHEEL_SPEED_READING_M_S', 'SafetyLimits', 'SafetySupervisor']


class GuideState(enum.Enum):
    """What the force guide is doing."""

    DISABLED = 'disabled'
    ENABLED = 'enabled'
    FAULT = 'fault'


@dataclass(frozen=True)
class SafetyLimits:
    """Thresholds of the supervisor (each field's declaration says what it is)."""

    input_timeout_s: float = parameter(
        0.05,
        'No complete sample for this long is a fault (stale input), s',
        0.001,
        5.0,
        read_only=True,
    )
    rate_hz: float = same_as(PipelineParams, 'rate_hz')
    rate_tolerance: float = parameter(
        0.3,
        'Relative deviation of the measured sample rate from rate_hz that is a fault',
        0.01,
        0.5,
        read_only=True,
    )
    rate_window_samples: int = parameter(
        50,
        'Samples over which the sample rate is measured; a re-enable after a fault needs '
        'this many good samples since it, since the last sample that showed a problem and '
        'since the last silence',
        2,
        10000,
        read_only=True,
    )
    sample_loss_window: int = parameter(
        100,
        'Samples over which lost samples are counted (the bridge: counter gaps on the bus; '
        'the guide: gaps in the stamps it gets)',
        10,
        10000,
        read_only=True,
    )
    max_sample_loss_fraction: float = parameter(
        0.05,
        'More samples lost than this fraction of the window holds the robot (a fault)',
        0.0,
        0.5,
        read_only=True,
    )
    plausibility: PlausibilityLimits = field(default_factory=PlausibilityLimits)

    def __post_init__(self) -> None:
        """Check each value against its declaration; the timeout must exceed a period."""
        check_fields(self)
        if self.input_timeout_s <= 1.0 / self.rate_hz:
            raise ConfigError(
                'input_timeout_s',
                f'{self.input_timeout_s} s must exceed one sample period '
                f'1 / rate_hz = {1.0 / self.rate_hz:g} s',
            )


class SafetySupervisor:
    """Tracks the state and decides when something is a fault."""

    def __init__(self, limits: SafetyLimits, enabled: bool = False) -> None:
        """Start DISABLED, or ENABLED when auto-enabled."""
        self.limits = limits
        self.state = GuideState.ENABLED if enabled else GuideState.DISABLED
        self.fault_reason = ''
        self.fault_count = 0
        gap_s = limits.input_timeout_s
        self._rate = SampleTiming(limits.rate_window_samples, limits.rate_hz, gap_s)
        self._loss = SampleTiming(limits.sample_loss_window, limits.rate_hz, gap_s)
        self._plausibility = SensorPlausibility(limits.plausibility)
        self._last_arrival_s: float | None = None
        self._last_counter: int | None = None
        self._last_stamp_s: float | None = None
        self._sample_condition = ''
        self._samples_since_fault: int | None = None  # None: no fault yet
        self._external: dict[str, str] = {}

    @property
    def measured_rate_hz(self) -> float | None:
        """Give the sample rate over the window (from sample stamps), None until it is full."""
        return self._rate.measured_rate_hz

    @property
    def samples_lost(self) -> int:
        """Count the samples that never reached the guide (gaps in the stamps, in periods)."""
        return self._loss.lost_total

    def set_limits(self, limits: SafetyLimits) -> None:
        """Take new thresholds; the windows keep their newest samples."""
        self._rate.set_window(limits.rate_window_samples)
        self._loss.set_window(limits.sample_loss_window)
        self._plausibility.limits = limits.plausibility
        self.limits = limits

    def check_sample(
        self,
        stamp_s: float,
        arrival_s: float,
        torque_nm: Sequence[float],
        angle_rad: Sequence[float],
        steer_rate_rad_s: Sequence[float] | None = None,
        counter: int | None = None,
        wheel_speed_m_s: Sequence[float] | None = None,
    ) -> str:
        """
        Check one sample (in every state); return the condition it shows ('' when fine).

        steer_rate_rad_s, wheel_speed_m_s: the steer rates and wheel speeds reported, when the
        sample has them (the inertia compensation reads them). counter: the sample's counter,
        when known (in-process): the periods since the last sample are counted with it, not
        guessed from the stamps.
        """
        last_arrival_s, self._last_arrival_s = self._last_arrival_s, arrival_s
        arrival_gap_s = None if last_arrival_s is None else arrival_s - last_arrival_s
        if self._samples_since_fault is not None:
            silent = arrival_gap_s is not None and arrival_gap_s > self.limits.input_timeout_s
            if silent and self.state is not GuideState.ENABLED:
                # A silence during the fault (or after a disable that followed it): what came
                # before it says nothing about after.
                self._samples_since_fault = 0
            self._samples_since_fault += 1
        self._sample_condition = self._sample_problem(
            stamp_s,
            arrival_gap_s,
            torque_nm,
            angle_rad,
            steer_rate_rad_s,
            counter,
            wheel_speed_m_s,
        )
        if self._sample_condition:
            if self._samples_since_fault is not None:
                # A problem sample: the re-enable's window counts from the one after it.
                self._samples_since_fault = 0
            return self._sample_condition
        if self._external:
            return '; '.join(self._external.values())
        return ''

    def _counted_periods(self, counter: int | None, stamp_periods: int) -> tuple[int, bool]:
        # (periods since the last sample, whether the counter counted them.) A receive stamp
        # a few ms late rounds to 2 periods, and the next one back to 1, with nothing lost;
        # the counter says what passed, within a period of the stamps. Its 8 bits cannot tell
        # a silence of 256 periods, nor a counter that went back (a restart, a replay); and a
        # jump the stamps do not show would widen the jump limits: the fewer periods then.
        last, self._last_counter = self._last_counter, counter
        if counter is None or last is None or stamp_periods >= COUNTER_MODULO // 2:
            return stamp_periods, False
        gap = (counter - last) % COUNTER_MODULO
        if 0 < gap and abs(gap - stamp_periods) <= 1:
            return gap, True
        return min(gap, stamp_periods) if gap else stamp_periods, False

    def _sample_problem(
        self,
        stamp_s: float,
        arrival_gap_s: float | None,
        torque_nm: Sequence[float],
        angle_rad: Sequence[float],
        steer_rate_rad_s: Sequence[float] | None,
        counter: int | None,
        wheel_speed_m_s: Sequence[float] | None,
    ) -> str:
        last_stamp_s, self._last_stamp_s = self._last_stamp_s, stamp_s
        periods, counted = self._counted_periods(counter, self._rate.add(stamp_s))
        self._loss.add(stamp_s)
        if last_stamp_s is not None and stamp_s < last_stamp_s:
            # The wall clock stepped back (an NTP or RTC step), or a sample older than the
            # last came: the time between samples, which every check and filter here counts
            # on, is unknown for this one. Zero velocity, and a person enables again.
            self._plausibility.restart()
            return (
                f'sample stamped {last_stamp_s - stamp_s:.3f} s before the one before it (the '
                'clock stepped back?)'
            )
        if last_stamp_s is not None and stamp_s == last_stamp_s:
            # One sample twice (a second publisher, a relay, two bridges on one bus): stepped
            # twice, the admittance would run at twice the rate, and the windows restart.
            self._plausibility.restart()
            return 'sample stamped the same as the one before it (a duplicate: a second source?)'
        stamp_gap_s = None if last_stamp_s is None else stamp_s - last_stamp_s
        if (
            stamp_gap_s is not None
            and arrival_gap_s is not None
            and stamp_gap_s > self.limits.input_timeout_s >= arrival_gap_s
        ):
            # A silence in the stamps that the arrivals did not show (the wall clock stepped
            # forward, wrong stamps, or a stall of ours that hid a real silence): it restarts
            # the rate and loss windows and would widen the jump limits, unseen by the stale
            # check. The jump limits start afresh either way.
            self._plausibility.restart()
            if self.state is GuideState.ENABLED:
                return (
                    f'sample stamped {stamp_gap_s:.3f} s after the one before it but arrived '
                    f'{arrival_gap_s:.3f} s after it (the clock stepped forward, or a stall hid '
                    'a silence?)'
                )
            # Not moving: a backlog read in a burst after a stall is no fault, but as after a
            # silence a re-enable's count of samples since a fault starts again.
            if self._samples_since_fault is not None:
                self._samples_since_fault = 0
        # The plausibility check makes the floats it keeps; here only finiteness is asked.
        finite = all(map(math.isfinite, torque_nm)) and all(map(math.isfinite, angle_rad))
        if steer_rate_rad_s is not None:
            finite = finite and all(map(math.isfinite, steer_rate_rad_s))
        if wheel_speed_m_s is not None:
            # A NaN there would stay in the compensation's filters for good.
            finite = finite and all(map(math.isfinite, wheel_speed_m_s))
        if not finite:
            self._plausibility.restart()
            return 'non-finite torque, steer angle, steer rate or wheel speed in the sample'
        if wheel_speed_m_s is not None:
            fastest = max(map(abs, wheel_speed_m_s), default=0.0)
            if fastest > MAX_WHEEL_SPEED_READING_M_S:
                self._plausibility.restart()
                return (
                    f'wheel speed {fastest:.3g} m/s in the sample, beyond any the wheels reach '
                    f'({MAX_WHEEL_SPEED_READING_M_S:g} m/s)'
                )
        implausible = self._plausibility.check(
            torque_nm, angle_rad, periods, steer_rate_rad_s, counted, wheel_speed_m_s
        )
        if implausible:
            return implausible
        limits = self.limits
        rate = self._rate.measured_rate_hz
        if rate is not None and abs(rate / limits.rate_hz - 1.0) > limits.rate_tolerance:
            return (
                f'sample rate {rate:.1f} Hz is far from rate_hz {limits.rate_hz:g} Hz '
                f'(tolerance {limits.rate_tolerance:.0%})'
            )
        lost = self._loss.lost_in_window
        if lost > limits.max_sample_loss_fraction * limits.sample_loss_window:
            return (
                f'{lost} of the last {self._loss.span_samples} samples lost before the guide '
                f'(more than {limits.max_sample_loss_fraction:.0%}), or a robot slower than '
                f'rate_hz'
            )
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
        """Name the outside conditions that hold now (robot fault, e-stop)."""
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
        # What was measured before the fault says nothing about after it.
        self._rate.restart()
        self._loss.restart()
        self._samples_since_fault = 0
        return True

    def holding(self, now_s: float) -> str:
        """Name every condition that holds now ('' when none): what an enable would meet."""
        reasons = list(self._external.values())
        stale = self.check_stale(now_s)
        if stale:
            reasons.append(stale)
        if self._sample_condition:
            reasons.append(self._sample_condition)
        since = self._samples_since_fault
        window = self.limits.rate_window_samples
        if since is not None and since < window:
            reasons.append(
                f'{since} of the {window} samples a re-enable needs since the fault '
                f'({self.fault_reason})'
            )
        return '; '.join(reasons)

    def enable(self, on: bool, now_s: float) -> tuple[bool, str]:
        """Take a person's request; enabling is refused while any condition holds."""
        if not on:
            self.state = GuideState.DISABLED
            return True, 'disabled'
        holding = self.holding(now_s)
        if holding:
            return False, f'cannot enable: {holding}'
        was_fault = self.state is GuideState.FAULT
        self.state = GuideState.ENABLED
        self.fault_reason = ''
        return True, 'enabled after fault' if was_fault else 'enabled'
