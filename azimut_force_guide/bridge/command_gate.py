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
The last gate before the bus: which ICR_COMMAND frame goes out, a command or a stop.

A command goes out only if it answers a sample taken less than command_timeout_s ago: its age
when the bridge read it (on the frames' clock: frames that waited in the socket while the
bridge was behind) plus the time since on the steady clock (however late it comes, it never
answers an old state of the robot), no older than one already answered, with finite values
within the DBC's ranges, while nothing holds the robot (e-stop, fault), and the first moving
answer to its sample (a second one is a second commander: another guide, a stray publisher
on icr_command). Otherwise a stop goes out instead, with the reason. With no command for
command_timeout_s the gate sends stops of its own at the command rate, so that the firmware's
100 ms watchdog never has to.
"""

from __future__ import annotations

import collections
from collections.abc import Callable
import math
from typing import NamedTuple

from azimut_force_guide.errors import CodecError
from azimut_force_guide.protocol.messages import IcrCommand

__all__ = ['CommandDecision', 'CommandGate']

# Samples remembered to trace a command back to its sample counter by its stamp.
_TRACE_DEPTH = 64


class CommandDecision(NamedTuple):
    """
    The frame sent for one command.

    Attributes:
        frame: (arbitration id, data) to send.
        forwarded: The command went out as given; False when a stop replaced it.
        reason: Why it was replaced ('' when forwarded).

    """

    frame: tuple[int, bytes]
    forwarded: bool
    reason: str = ''


class CommandGate:
    """
    Decides every ICR_COMMAND frame the bridge sends.

    Args:
        encode: Turns an IcrCommand into (id, data), raising CodecError out of range.
        command_timeout_s: A sample older than this is not answered; no command for this
            long and the gate sends stops on its own, s.
        command_period_s: Period of those stops, s.

    """

    def __init__(
        self,
        encode: Callable[[IcrCommand], tuple[int, bytes]],
        command_timeout_s: float,
        command_period_s: float,
    ) -> None:
        self._encode = encode
        self.command_timeout_s = command_timeout_s
        self._command_period_s = command_period_s
        # stamp ns -> (sample counter, steady time the sample was taken, its number)
        self._trace: collections.OrderedDict[int, tuple[int, float, int]] = (
            collections.OrderedDict()
        )
        # The samples' order is the order the bridge completed them in (their stamps are the
        # wall clock's, which NTP may step back): each remembered sample gets the next number.
        self._sequence = 0
        self._named_sequence = 0  # the number of the last sample a frame on the bus named
        self._last_counter = 0
        self._last_icr = (1.0, 0.0)
        self._last_command_s = -math.inf
        self._last_sent_s = -math.inf
        self._moving = False  # the last frame sent was a moving command
        self.timed_out = True
        self.counts: collections.Counter[str] = collections.Counter()

    def remember(self, stamp_ns: int, counter: int, sampled_s: float) -> None:
        """
        Note a complete sample: a command may now answer it (by its stamp).

        Args:
            stamp_ns: Its stamp (the frames' clock), which a command names.
            counter: Its counter.
            sampled_s: When it was taken, on the steady clock: the time it was read, less its
                age then.

        """
        self._sequence += 1
        self._trace[stamp_ns] = (counter, sampled_s, self._sequence)
        while len(self._trace) > _TRACE_DEPTH:
            self._trace.popitem(last=False)

    def forget_samples(self) -> None:
        """Forget the samples (the link went down): nobody answers those any more."""
        self._trace.clear()

    def decide(
        self,
        icr_x: float,
        icr_z: float,
        velocity_ratio: float,
        sample_stamp_ns: int,
        now_s: float,
        held_by: str = '',
    ) -> CommandDecision:
        """
        Turn one command into the frame to send: the command, or a stop.

        A velocity ratio of 0 goes out with enable = 0 (same effect on the robot: propulsion
        stopped, steering held), so that the firmware's re-arm sequence (enable 0 then 1)
        happens every time the robot is at rest.

        Args:
            icr_x: X of the command.
            icr_z: Z of the command.
            velocity_ratio: p of the command.
            sample_stamp_ns: The stamp of the sample it answers.
            now_s: Steady time.
            held_by: What holds the robot ('estop', 'robot_fault', ...; '' for nothing).

        """
        self._last_command_s = now_s
        self.timed_out = False
        traced = self._trace.get(sample_stamp_ns)
        # A stop that replaces the answer to a sample names that sample, unless it came
        # before one already named: the counters on the bus never go back.
        named = traced is not None and traced[2] >= self._named_sequence
        answers = (traced[0], traced[2]) if named else None
        # Each sample is answered once (a guide's own stop after its answer, on a fault or a
        # disable, is a stop still): a second moving answer comes from a second commander,
        # which a faulted or disabled guide's stop would otherwise not stop. Every decision on
        # a sample at least as new as the last named names it: named before is answered before.
        answered_before = traced is not None and traced[2] == self._named_sequence
        if held_by:
            return self._stop(now_s, held_by, answers)
        if traced is None:
            return self._stop(now_s, 'untraceable_stamp')
        counter, sampled_s, sequence = traced
        if now_s - sampled_s > self.command_timeout_s:
            return self._stop(now_s, 'stale_sample', answers)
        if sequence < self._named_sequence:
            return self._stop(now_s, 'out_of_order')
        if not (math.isfinite(icr_x) and math.isfinite(icr_z) and math.isfinite(velocity_ratio)):
            return self._stop(now_s, 'not_finite', answers)
        if answered_before and velocity_ratio != 0.0:
            return self._stop(now_s, 'second_answer', answers)
        command = IcrCommand(icr_x, icr_z, velocity_ratio, 1, velocity_ratio != 0.0, counter)
        try:
            frame = self._encode(command)
        except CodecError:
            return self._stop(now_s, 'out_of_range', answers)
        self._last_icr = (icr_x, icr_z)
        self._last_counter = counter
        self._named_sequence = sequence
        self._last_sent_s = now_s
        self._moving = command.enable
        self.counts['commands_forwarded'] += 1
        return CommandDecision(frame, True)

    def tick(self, now_s: float, held_by: str = '') -> tuple[int, bytes] | None:
        """
        Give the stop the bus needs now, if any (call it at least every command period).

        Args:
            now_s: Steady time.
            held_by: What holds the robot: stops go out at the command rate while it does,
                and at once when the last frame sent was a moving command (a hold that
                began since).

        """
        stale = now_s - self._last_command_s > self.command_timeout_s
        if stale and not self.timed_out:
            self.timed_out = True
            self.counts['command_timeouts'] += 1
        # 0.999: timer ticks land a hair early as often as late.
        due = now_s - self._last_sent_s >= self._command_period_s * 0.999
        if (stale or held_by) and (due or (held_by and self._moving)):
            return self._stop(now_s, 'command_timeout' if stale else held_by).frame
        return None

    def stop_frame(self, now_s: float, reason: str = 'requested') -> tuple[int, bytes]:
        """Make a stop command now (the last ICR held, the last counter repeated)."""
        return self._stop(now_s, reason).frame

    def _stop(
        self, now_s: float, reason: str, answers: tuple[int, int] | None = None
    ) -> CommandDecision:
        self.counts[f'stops_{reason}'] += 1
        if answers is not None:
            self._last_counter, self._named_sequence = answers
        icr_x, icr_z = self._last_icr
        frame = self._encode(IcrCommand(icr_x, icr_z, 0.0, 1, False, self._last_counter))
        self._last_sent_s = now_s
        self._moving = False
        return CommandDecision(frame, False, reason)
