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
down or bus-off, another node commanding the robot (a second ICR_COMMAND master), and samples
lost on the bus beyond a small fraction: each is a condition that holds while its cause is
there. While any holds, the bridge sends stops and the force guide faults.
"""

from __future__ import annotations

import collections

from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.protocol.assembly import COUNTER_MODULO, Sample, WheelSet
from azimut_force_guide.protocol.messages import RobotState, RobotStatus

__all__ = ['RobotFaults', 'SampleLoss']

# A counter jump larger than this is the stream starting again (the robot rebooted, the link
# came back), not samples lost.
_MAX_COUNTED_GAP = COUNTER_MODULO // 4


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
    def reason(self) -> str:
        """Describe the condition ('' when the loss is within the fraction)."""
        if self._lost_in_window <= self._max_lost:
            return ''
        return (
            f'{self._lost_in_window} of the last {len(self._recent)} samples lost on the bus '
            f'(more than {self._max_lost / self._window:.0%})'
        )


class RobotFaults:
    """
    Gathers every condition that holds the robot into one reason.

    Args:
        loss: The sample-loss condition.
        foreign_hold_s: A foreign ICR_COMMAND holds the robot this long after the last one
            (bus clock), s.

    """

    def __init__(self, loss: SampleLoss, foreign_hold_s: float) -> None:
        self.loss = loss
        self._foreign_hold_s = foreign_hold_s
        self._foreign_seen_s: float | None = None
        self._steer = ''
        self._drive = ''
        self._status = ''
        self._bus = ''
        self.reason = ''
        self.status: RobotStatus | None = None
        self.changes = 0
        # Wheels (0..3) whose steering module is off / at its mechanical limit, last sample.
        self.steering_disabled: tuple[int, ...] = ()
        self.steering_at_limit: tuple[int, ...] = ()

    def on_sample(self, sample: Sample) -> None:
        """Take a complete sample: its steering fault, enable and limit bits, its counter."""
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

    def on_wheels(self, wheels: WheelSet) -> None:
        """Take a complete wheel set: its drive fault bits."""
        self._drive = '; '.join(
            f'drive fault on wheel {w.wheel}' for w in wheels.wheels if w.fault
        )

    def on_status(self, status: RobotStatus) -> None:
        """ROBOT_STATUS: fault and e-stop states (and any state the protocol does not have)."""
        self.status = status
        if status.state in (RobotState.IDLE, RobotState.RUNNING):
            self._status = ''
            return
        known = status.state in RobotState._value2member_map_
        state = RobotState(status.state).name.lower() if known else f'state {status.state}'
        self._status = f'robot reports {state} (fault code {status.fault_code})'

    def on_foreign_command(self, stamp_s: float) -> None:
        """Take an ICR_COMMAND frame we did not send: another node commands the robot."""
        self._foreign_seen_s = stamp_s

    def on_bus_state(self, state: BusState, why: str = '') -> None:
        """Take the controller's state, or the link's (down, cannot open)."""
        if state in (BusState.BUS_OFF, BusState.DOWN):
            self._bus = f'CAN bus {state.value}' + (f': {why}' if why else '')
        else:
            self._bus = ''
        if state is BusState.DOWN:
            self.loss.restart()

    def update(self, bus_now_s: float) -> bool:
        """Recompute the reason at bus_now_s (frames' clock); True when it changed."""
        reasons = [self._steer, self._drive, self._status, self._bus, self.loss.reason]
        if self._foreign_seen_s is not None:
            if bus_now_s - self._foreign_seen_s <= self._foreign_hold_s:
                reasons.append('another node sends ICR_COMMAND frames (a second master)')
            else:
                self._foreign_seen_s = None
        reason = '; '.join(r for r in reasons if r)
        if reason == self.reason:
            return False
        self.reason = reason
        self.changes += 1
        return True
