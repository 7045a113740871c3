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
What holds the robot, as the bus tells it: one reason, '' while nothing does.

The robot's own fault bits (a steering or drive module) and its ROBOT_STATUS, a bus that is
down or bus-off, another node commanding the robot (a second ICR_COMMAND master), samples
lost on the bus beyond a small fraction, and a wheel speed that its encoder does not show:
each is a condition that holds while its cause is there. While any holds, the bridge sends
stops and the force guide faults.
"""

from __future__ import annotations

import collections
import math

from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.bridge.odometry import encoder_advance
from azimut_force_guide.protocol.assembly import COUNTER_MODULO, Sample, WheelSet
from azimut_force_guide.protocol.messages import RobotState, RobotStatus

__all__ = ['RobotFaults', 'SampleLoss', 'WheelSpeedCheck']

# A counter jump larger than this is the stream starting again (the robot rebooted, the link
# came back), not samples lost.
_MAX_COUNTED_GAP = COUNTER_MODULO // 4
# What holds the robot, for a time, after a second sender shows itself on the bus.
_SECOND_MASTER = 'another node sends ICR_COMMAND frames (a second master)'
_SECOND_COMMANDER = (
    'a second commander on icr_command (two publishers, or two moving answers to one sample: '
    'another force guide, a stray publisher, a bag played)'
)
_SECOND_FRAME_SENDER = (
    'two different frames for one wheel and sample (or one ROBOT_STATUS counter), or a frame '
    "for a sample older than the newest (a second sender of the robot's frames, or a faulty "
    'module)'
)


class SampleLoss:
    """
    Samples lost on the bus, from the gaps between the counters of complete samples.

    Args:
        window: Samples the fraction is measured over.
        max_fraction: More lost than this fraction of the window holds the robot.

    """

    def __init__(self, window: int, max_fraction: float) -> None:
        self._window = window
        self._max_lost = max_fraction * window
        self._recent: collections.deque[int] = collections.deque()  # 1 lost, 0 received
        self._lost_in_window = 0
        self._last: int | None = None
        self.lost = 0

    def on_sample(self, counter: int) -> None:
        """Take the counter of a complete sample."""
        if self._last is not None:
            gap = (counter - self._last - 1) % COUNTER_MODULO
            if gap <= _MAX_COUNTED_GAP:
                self.lost += gap
                for _ in range(min(gap, self._window)):
                    self._push(1)
        self._push(0)
        self._last = counter

    def restart(self) -> None:
        """Start counting afresh (the link is back): no gap across the outage."""
        self._last = None

    def _push(self, lost: int) -> None:
        self._recent.append(lost)
        self._lost_in_window += lost
        if len(self._recent) > self._window:
            self._lost_in_window -= self._recent.popleft()

    @property
    def lost_in_window(self) -> int:
        """Give the samples lost among the last ``window``."""
        return self._lost_in_window

    @property
    def reason(self) -> str:
        """Describe the condition ('' when the loss is within the fraction)."""
        if self._lost_in_window <= self._max_lost:
            return ''
        # Words that do not change with the count while it holds: one change, one log line.
        return (
            f'samples lost on the bus: more than {self._max_lost / self._window:.0%} of the '
            f'last {self._window}'
        )


class WheelSpeedCheck:
    """
    Each wheel's reported speed against its own encoder.

    WHEEL_STATE carries both the encoder count and the rolling speed. Between two wheel sets
    a period apart the encoder's advance is the mean speed over the period, which is, within
    the quantisation (0.8 mm/s a count at 100 Hz, 1 mm/s of the speed field), the mean of the
    two speeds reported. A speed that drifts, sticks or is forged while the encoder says
    otherwise is a sensor fault; the inertia compensation would read it as a push (the
    compensation mass times a phantom acceleration) and move a robot nobody pushes. Judged on
    the mean over ``window`` wheel sets, so that one late or odd reading is not a fault: on
    every recorded log of the project the largest such mean was 6.6 mm/s.

    Sets a few periods apart (lost frames, a module sending at a fraction of the rate) are
    judged too, over their gap: every gap the wheel-silent hold lets pass must be judged, or a
    module that delivers one set in three would switch the check off for good. The gap is the
    counters', where the sets' receive stamps agree with it within a period. Over a gap of
    g periods the mean of the two speeds differs from the mean speed by at most
    (g T)^2 |jerk| / 12: 2 mm/s for 50 ms at 10 m/s^3, far below the tolerance.

    Args:
        rate_hz: The robot's sample rate.
        wheel_radius_m: Wheel radius.
        encoder_counts_per_rev: Encoder counts per wheel revolution.
        tolerance_m_s: A mean disagreement beyond this on any wheel holds the robot.
        window: Wheel sets the mean is taken over.
        max_gap_periods: The longest gap between two sets that is judged (the wheel-silent
            hold's tolerance); a longer one (a silence, a restart) starts afresh.

    """

    def __init__(
        self,
        rate_hz: float,
        wheel_radius_m: float,
        encoder_counts_per_rev: int,
        tolerance_m_s: float,
        window: int,
        max_gap_periods: int,
    ) -> None:
        if max_gap_periods < 1:
            raise ValueError(f'max_gap_periods {max_gap_periods} must be at least 1')
        self._period_s = 1.0 / rate_hz
        self._max_gap_periods = max_gap_periods
        self._metres_per_count = 2.0 * math.pi * wheel_radius_m / encoder_counts_per_rev
        self._tolerance_m_s = tolerance_m_s
        self._window = window
        self._last: tuple[int, list[int], list[float], float] | None = None
        self._residuals: list[collections.deque[float]] = []
        # Per wheel, the reported speed less the encoder's, m/s (mean over the window).
        self.mean_disagreement_m_s: list[float] = []
        self.reason = ''

    def restart(self) -> None:
        """Forget the last wheel set (the link went down): no advance across the outage."""
        self._last = None

    def on_wheels(self, wheels: WheelSet) -> None:
        """Take a complete wheel set; update the reason."""
        raw = [w.encoder_counts for w in wheels.wheels]
        speeds = [w.wheel_speed_m_s for w in wheels.wheels]
        last, self._last = self._last, (wheels.counter, raw, speeds, wheels.stamp_s)
        if last is None:
            return
        periods = (wheels.counter - last[0]) % COUNTER_MODULO
        if not 0 < periods <= self._max_gap_periods:
            return  # a silence or a restart: no advance to compare across it
        if abs((wheels.stamp_s - last[3]) / self._period_s - periods) > 1.0:
            # The 8-bit counter wraps every 256 periods: a gap of 3 that the receive stamps
            # put 2.59 s apart is 259 (a silence, a receive buffer overflowing), and its
            # advance no speed explains. Judged only where the stamps agree within a period.
            return
        if len(self._residuals) != len(raw):
            self._residuals = [collections.deque(maxlen=self._window) for _ in raw]
            self.mean_disagreement_m_s = [0.0] * len(raw)
        metres_per_s = self._metres_per_count / (periods * self._period_s)
        advances = encoder_advance(raw, last[1])
        beyond = []
        for wheel, (advance, speed, last_speed, residuals) in enumerate(
            zip(advances, speeds, last[2], self._residuals, strict=True)
        ):
            residuals.append(0.5 * (speed + last_speed) - advance * metres_per_s)
            if len(residuals) == self._window:
                self.mean_disagreement_m_s[wheel] = sum(residuals) / self._window
                if abs(self.mean_disagreement_m_s[wheel]) > self._tolerance_m_s:
                    beyond.append(str(wheel))
        # Words that change only with the wheels concerned: one change, one log line.
        self.reason = ''
        if beyond:
            self.reason = (
                f'wheel speed disagrees with the encoder on wheel {", ".join(beyond)} (mean of '
                f'{self._window} samples beyond {self._tolerance_m_s:g} m/s): a speed sensor '
                f'fault'
            )


class RobotFaults:
    """
    Gathers every condition that holds the robot into one reason.

    Args:
        loss: The sample-loss condition.
        foreign_hold_s: A foreign ICR_COMMAND, a second commander over DDS, or a frame that
            contradicts another for its wheel and sample, holds the robot this long after the
            last one (steady clock), s.
        speeds: The wheel-speed condition.
        wheel_timeout_samples: More samples than this in a row without a complete wheel set
            hold the robot (their wheel data would be that old), counted from the first
            sample while none has come. Counted in samples, not time: after a silence of the
            robot, its first sample has the wheel set of before it, and the silence is the
            stale check's business.
        status_timeout_s: No ROBOT_STATUS frame for longer than this (steady clock; from the
            first sample while none has come) holds the robot: its fault and e-stop states
            are then unknown, s.

    """

    def __init__(
        self,
        loss: SampleLoss,
        foreign_hold_s: float,
        speeds: WheelSpeedCheck,
        wheel_timeout_samples: int,
        status_timeout_s: float,
    ) -> None:
        self.loss = loss
        self._status_timeout_s = status_timeout_s
        self._status_seen_s: float | None = None  # None: none since the start or an outage
        # The robot sends ROBOT_STATUS (10 Hz): before one has come (at start, after a link
        # outage) its timeout runs from the first sample, not from a frame that may never
        # come. A status module dead since power-up leaves the state as unknown as one that
        # stopped.
        self._status_expected = True
        self.speeds = speeds
        self._wheel_timeout_samples = wheel_timeout_samples
        self._samples_without_wheels = 0  # from the first sample as well
        self._wheels_silent = ''
        self._foreign_hold_s = foreign_hold_s
        # A second sender on the bus (its words as the key): when it was last seen, steady.
        self._second_sender_seen_s: dict[str, float] = {}
        self._steer = ''
        self._drive = ''
        self._status = ''
        self._bus = ''
        self.reason = ''
        self.status: RobotStatus | None = None
        self._last_status_frame: RobotStatus | None = None  # the last read, since any outage
        self.changes = 0
        # Wheels (0..3) whose steering module is off / at its mechanical limit, last sample.
        self.steering_disabled: tuple[int, ...] = ()
        self.steering_at_limit: tuple[int, ...] = ()

    def on_sample(self, sample: Sample, sent_s: float) -> None:
        """Take a complete sample (stamped sent_s, steady): steering faults, bits, counter."""
        # One pass over the four records, before every command.
        faulty, disabled, at_limit = [], [], []
        for steer in sample.steer:
            if steer.fault:
                faulty.append(f'steering fault on wheel {steer.wheel}')
            if not steer.enabled:
                disabled.append(steer.wheel)
            if steer.at_limit:
                at_limit.append(steer.wheel)
        self._steer = '; '.join(faulty)
        self.steering_disabled = tuple(disabled)
        self.steering_at_limit = tuple(at_limit)
        self.loss.on_sample(sample.counter)
        if self._status_expected:
            self._status_expected = False
            self._status_seen_s = sent_s
        self._samples_without_wheels += 1
        if self._samples_without_wheels > self._wheel_timeout_samples:
            # A wheel module silent, or its frames lost: its drive fault bits and its speeds
            # are unknown. The same words every sample: one change, one log line.
            self._wheels_silent = (
                f'no complete WHEEL_STATE set for more than {self._wheel_timeout_samples} '
                f'samples'
            )

    def on_wheels(self, wheels: WheelSet) -> None:
        """Take a complete wheel set: its drive fault bits, its speeds against its encoders."""
        self._drive = '; '.join(
            f'drive fault on wheel {w.wheel}' for w in wheels.wheels if w.fault
        )
        self.speeds.on_wheels(wheels)
        self._samples_without_wheels = 0
        self._wheels_silent = ''

    def on_status(self, status: RobotStatus, sent_s: float, now_s: float) -> None:
        """
        ROBOT_STATUS: fault and e-stop states (any state the protocol lacks), fault codes.

        Its sign of life counts from sent_s (its stamp on the steady clock), a second sender's
        hold from now_s (its read).

        Its counter advances with every frame the robot sends: the same frame again (a
        gateway repeating a cached frame, CAN's double reception) says nothing new and does
        not count as a sign of life; a different frame with the same counter is a second
        sender (a forged "running" had cleared the hold the robot's own fault frame set).
        """
        last, self._last_status_frame = self._last_status_frame, status
        if last is not None and status.counter == last.counter:
            if status == last:
                return
            self._second_sender_seen_s[_SECOND_FRAME_SENDER] = now_s
        self.status = status
        self._status_seen_s = sent_s
        self._status_expected = False
        # A fault code names a fault (0 is none): idle or running with one is a robot that
        # contradicts itself, and held as a fault.
        if status.state in (RobotState.IDLE, RobotState.RUNNING) and not status.fault_code:
            self._status = ''
            return
        known = status.state in RobotState._value2member_map_
        state = RobotState(status.state).name.lower() if known else f'state {status.state}'
        self._status = f'robot reports {state} (fault code {status.fault_code})'

    def on_unreadable_status(self, sent_s: float) -> None:
        """Take a ROBOT_STATUS frame the codec cannot read: the robot's state is unknown."""
        self._status = 'ROBOT_STATUS unreadable (a wrong length or a remote frame): state unknown'
        self._status_seen_s = sent_s
        self._status_expected = False

    def on_foreign_command(self, now_s: float) -> None:
        """Take an ICR_COMMAND frame we did not send: another node commands the robot."""
        self._second_sender_seen_s[_SECOND_MASTER] = now_s

    def on_second_commander(self, now_s: float) -> None:
        """Take a second commander over DDS (two publishers, two answers to one sample)."""
        self._second_sender_seen_s[_SECOND_COMMANDER] = now_s

    def on_conflicting_frame(self, now_s: float) -> None:
        """Take frames contradicting the stream (assembler's conflicts): a second sender."""
        self._second_sender_seen_s[_SECOND_FRAME_SENDER] = now_s

    def on_bus_state(self, state: BusState, why: str = '') -> None:
        """Take the controller's state, or the link's (down, cannot open)."""
        if state in (BusState.BUS_OFF, BusState.DOWN):
            self._bus = f'CAN bus {state.value}' + (f': {why}' if why else '')
        else:
            self._bus = ''
        if state is BusState.DOWN:
            # What came before says nothing of the time after, but that the robot sends wheel
            # sets and ROBOT_STATUS: their timeouts start again with the first sample after,
            # so a module that stays silent is held as it would have been without the outage.
            self.loss.restart()
            self.speeds.restart()
            self._samples_without_wheels = 0
            self._wheels_silent = ''
            self._status_expected = True
            self._status_seen_s = None
            self._last_status_frame = None  # its counter says nothing of the frames after

    def update(self, now_s: float) -> bool:
        """
        Recompute the reason at now_s; True when it changed.

        Every time here is the bridge's steady clock (a frame's read; for a sign of life, its
        read less its age), not the frames' wall-clock stamps, which step.
        """
        reasons = [
            self._steer,
            self._drive,
            self._status,
            self._bus,
            self.loss.reason,
            self.speeds.reason,
            self._wheels_silent,
        ]
        seen_s = self._status_seen_s
        if seen_s is not None and now_s - seen_s > self._status_timeout_s:
            # The same words all along: one change, one log line.
            reasons.append(
                f"no ROBOT_STATUS for more than {self._status_timeout_s:g} s: the robot's "
                'state unknown'
            )
        seen = self._second_sender_seen_s
        for words in (_SECOND_MASTER, _SECOND_COMMANDER, _SECOND_FRAME_SENDER):  # one order
            if words in seen:
                if now_s - seen[words] <= self._foreign_hold_s:
                    reasons.append(words)
                else:
                    del seen[words]
        reason = '; '.join(r for r in reasons if r)
        if reason == self.reason:
            return False
        self.reason = reason
        self.changes += 1
        return True
