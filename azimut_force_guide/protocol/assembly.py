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
Assemble the per-wheel frames of one robot sample into one sample.

The robot samples its four wheels synchronously and stamps the four STEER_STATE (and the four
WHEEL_STATE) frames of a sample with the same counter. Frames may come in any order, twice, late,
or not at all; nothing odd is raised out of the receive loop, everything is counted by reason.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass
import operator
from typing import Generic, TypeVar

from azimut_force_guide.core.geometry import NUM_WHEELS
from azimut_force_guide.protocol.messages import SteerState, WheelState
import numpy as np

__all__ = ['COUNTER_MODULO', 'Sample', 'SampleAssembler', 'SteerReadings', 'WheelSet']

COUNTER_MODULO = 256
# A counter up to half the modulus ahead is newer; anything else is behind (wrap-around).
_NEWER_LIMIT = COUNTER_MODULO // 2
# More open counters than this are garbage or a dead wheel: the oldest is given up.
_MAX_PENDING = 4
# An open counter this far behind the newest complete one is given up: it could otherwise be
# completed by a frame of the next lap of the 8-bit counter, mixing two samples.
_KEEP_OPEN = 8
# A counter's frames by wheel, as a tuple of wheels 0..3 (four wheels: itemgetter gives a tuple).
_IN_WHEEL_ORDER = operator.itemgetter(*range(NUM_WHEELS))

ItemT = TypeVar('ItemT')


@dataclass(frozen=True)
class WheelSet:
    """
    The four WHEEL_STATE frames of one counter.

    Attributes:
        counter: The sample counter.
        wheels: WheelState of wheels 0..3.
        stamp_s: Receive time of the frame that completed the set, s.

    """

    counter: int
    wheels: tuple[WheelState, ...]
    stamp_s: float


class SteerReadings:
    """The four STEER_STATE records of a sample (``steer``) as arrays, wheels 0..3."""

    steer: tuple[SteerState, ...]

    @property
    def torque_nm(self) -> np.ndarray:
        """Give the DEA torques, N m."""
        return np.array([s.torque_nm for s in self.steer])

    @property
    def steer_angle_rad(self) -> np.ndarray:
        """Give the steer angles, rad."""
        return np.array([s.steer_angle_rad for s in self.steer])

    @property
    def steer_rate_rad_s(self) -> np.ndarray:
        """Give the steer rates, rad/s."""
        return np.array([s.steer_rate_rad_s for s in self.steer])


@dataclass(frozen=True)
class Sample(SteerReadings):
    """
    A complete sample: the four STEER_STATE frames of one counter.

    Attributes:
        counter: The sample counter (what ICR_COMMAND.sample_counter echoes).
        steer: SteerState of wheels 0..3.
        stamp_s: Receive time of the frame that completed the sample, s.
        wheels: The WheelSet of the same counter if it was complete by then, else None.
        first_stamp_s: Receive time of its first STEER_STATE frame, s: the robot sampled it
            no later than that, so its age is at least the time since. None (a sample made by
            hand): ``stamp_s``.

    """

    counter: int
    steer: tuple[SteerState, ...]
    stamp_s: float
    wheels: WheelSet | None = None
    first_stamp_s: float | None = None

    @property
    def oldest_stamp_s(self) -> float:
        """Give the receive time of its first frame, s (``stamp_s`` when not known)."""
        return self.stamp_s if self.first_stamp_s is None else self.first_stamp_s


class _CounterWindow(Generic[ItemT]):
    """
    Collects one frame per wheel for each counter and says when a counter is complete.

    A frame is held as an item: its record (live) or its row in a block of frames (replay).
    """

    def __init__(
        self, kind: str, stale_after_s: float, problems: collections.Counter, drop_older: bool
    ) -> None:
        self._kind = kind
        self._drop_older = drop_older
        self._stale_after_s = stale_after_s
        self._problems = problems
        self.conflicts = 0
        self._pending: dict[int, dict[int, ItemT]] = {}
        # What each pending frame held (its payload, or its record), to tell a copy of a
        # frame from a different frame for the same wheel and counter; the same of the latest
        # complete counter; counters given up for such a conflict (their frames are refused).
        self._contents: dict[int, dict[int, object]] = {}
        # When each open counter's first frame came: a sample is at least as old as that.
        self._first_stamp_s: dict[int, float] = {}
        self.completed_first_stamp_s = 0.0
        self._latest_contents: dict[int, object] = {}
        self._refused: set[int] = set()
        self._latest: int | None = None
        self._latest_stamp_s = 0.0

    def reset(self) -> None:
        self._pending.clear()
        self._contents.clear()
        self._first_stamp_s.clear()
        self._latest_contents = {}
        self._refused.clear()
        self._latest = None

    def _count(self, reason: str) -> None:
        self._problems[f'{self._kind}_{reason}'] += 1

    @property
    def pending_items(self) -> list[ItemT]:
        """Give the items of every counter still open."""
        return [item for frames in self._pending.values() for item in frames.values()]

    def add(
        self, counter: int, wheel: int, item: ItemT, stamp_s: float, content: object
    ) -> tuple | None:
        """
        Add one frame; return the items of wheels 0..3 when its counter just became complete.

        ``content`` is what the frame says (equal for two copies of one frame): a second,
        different frame for a wheel and counter is a conflict, and its counter is given up.
        """
        if self._latest is not None and stamp_s - self._latest_stamp_s > self._stale_after_s:
            # Silence longer than the counter can disambiguate: start afresh.
            self._abandon(list(self._pending))
            self._refused.clear()
            self._latest = None
        if self._latest is not None:
            ahead = (counter - self._latest) % COUNTER_MODULO
            if ahead == 0:
                self._count_copy(self._latest_contents.get(wheel), content)
                return None
            if ahead >= _NEWER_LIMIT and counter not in self._pending:
                self._count('late_frame')
                if self._drop_older:
                    # Live, a frame for a sample older than the newest complete one contradicts
                    # the stream: each module sends its frames in order, and a newer counter is
                    # complete only once every module's frame of it came, after its older
                    # ones. A second sender whose counter runs ahead (a replay, a simulator on
                    # the wrong bus) makes the robot's own frames all look late.
                    self.conflicts += 1
                return None
        if counter in self._refused:
            self._count('late_frame')
            return None
        frames = self._pending.setdefault(counter, {})
        contents = self._contents.setdefault(counter, {})
        first_stamp_s = self._first_stamp_s.setdefault(counter, stamp_s)
        if wheel in frames:
            if self._count_copy(contents[wheel], content):
                # Which of the two is the robot's is unknown: neither is used.
                self._abandon([counter])
                self._refused.add(counter)
            return None
        frames[wheel] = item
        contents[wheel] = content
        if len(frames) < NUM_WHEELS:
            if len(self._pending) > _MAX_PENDING:
                self._abandon([self._oldest_pending()])
            return None
        del self._pending[counter]
        self._latest_contents = self._contents.pop(counter)
        del self._first_stamp_s[counter]
        self.completed_first_stamp_s = min(first_stamp_s, stamp_s)
        if self._latest is None or not self._is_behind(counter, self._latest):
            self._latest = counter
        if self._refused:
            self._refused = {c for c in self._refused if not self._is_behind(c, counter)}
        if self._pending:  # usually nothing else is open: no scan on the control path
            if self._drop_older:
                self._abandon([c for c in self._pending if self._is_behind(c, counter)])
            self._abandon(
                [
                    c
                    for c in self._pending
                    if _KEEP_OPEN < (self._latest - c) % COUNTER_MODULO < _NEWER_LIMIT
                ]
            )
        self._latest_stamp_s = stamp_s
        return _IN_WHEEL_ORDER(frames)

    def flush(self) -> None:
        """End of the stream: every counter still open is incomplete."""
        self._abandon(list(self._pending))

    def add_rows(
        self,
        counter: np.ndarray,
        wheel: np.ndarray,
        stamp_s: np.ndarray,
        rows: np.ndarray,
        contents: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """
        Add n frames in order, as n calls of :meth:`add` with the items ``rows`` (integers).

        A counter's four frames in a row, in any wheel order, with nothing else open, complete
        at once, and so does a run of such counters each newer than the one before and within
        stale_after_s of it; anything else goes through :meth:`add` frame by frame.

        Returns:
            The rows of wheels 0..3 of each completed counter, shape (m, 4), and the row that
            completed it, shape (m,), in completion order.

        """
        count = len(counter)
        rows = np.asarray(rows, dtype=np.int64)
        whole = [False] * count
        if count >= NUM_WHEELS:
            window = np.lib.stride_tricks.sliding_window_view
            counters = window(counter, NUM_WHEELS)
            wheels = window(wheel, NUM_WHEELS)
            four = np.all(counters == counters[:, :1], axis=1)
            four &= np.bitwise_or.reduce(1 << wheels, axis=1) == (1 << NUM_WHEELS) - 1
            whole[: len(four)] = four.tolist()
            newest_array = window(stamp_s, NUM_WHEELS).max(axis=1)
            newest = newest_array.tolist()
            run_end = self._run_ends(counter, stamp_s, four, newest_array)
        counter_list, wheel_list, stamps = counter.tolist(), wheel.tolist(), stamp_s.tolist()
        row_list, content_list = rows.tolist(), np.asarray(contents).tolist()
        at_once, one_by_one = [], []
        completions = 0
        k = 0
        while k < count:
            value = counter_list[k]
            if (
                whole[k]
                and not self._pending
                and not self._refused
                and (
                    self._latest is None
                    or (
                        0 < (value - self._latest) % COUNTER_MODULO < _NEWER_LIMIT
                        and newest[k] - self._latest_stamp_s <= self._stale_after_s
                    )
                )
            ):
                # What add() does for these frames, without the open-counter bookkeeping: each
                # counter of the run is newer than the one before and comes in time.
                end = run_end[k]
                self._latest = counter_list[end]
                self._latest_stamp_s = stamps[end + NUM_WHEELS - 1]
                last_group = range(end, end + NUM_WHEELS)
                self._latest_contents = {wheel_list[j]: content_list[j] for j in last_group}
                groups = (end - k) // NUM_WHEELS + 1
                at_once.append((completions, k, groups))
                completions += groups
                k = end + NUM_WHEELS
                continue
            items = self.add(value, wheel_list[k], row_list[k], stamps[k], content_list[k])
            if items is not None:
                one_by_one.append((completions, items, row_list[k]))
                completions += 1
            k += 1
        samples = np.zeros((completions, NUM_WHEELS), dtype=np.int64)
        last = np.zeros(completions, dtype=np.int64)
        if at_once:
            where = np.concatenate([np.arange(c, c + g) for c, _, g in at_once])
            starts = np.concatenate(
                [np.arange(k, k + g * NUM_WHEELS, NUM_WHEELS) for _, k, g in at_once]
            )
            samples[where] = rows[np.argsort(wheels[starts], axis=1) + starts[:, np.newaxis]]
            last[where] = rows[starts + NUM_WHEELS - 1]
        for where, items, row in one_by_one:
            samples[where] = items
            last[where] = row
        return samples, last

    def _run_ends(
        self, counter: np.ndarray, stamp_s: np.ndarray, four: np.ndarray, newest: np.ndarray
    ) -> list[int]:
        """For each row starting a whole counter: where the run of whole counters from it ends."""
        count = len(four)
        # The whole counter at k + 4 follows the one at k as add() would take it after it.
        link = np.zeros(count, dtype=bool)
        if count > NUM_WHEELS:
            ahead = (counter[NUM_WHEELS:count] - counter[: count - NUM_WHEELS]) % COUNTER_MODULO
            link[: count - NUM_WHEELS] = (
                four[: count - NUM_WHEELS]
                & four[NUM_WHEELS:]
                & (ahead > 0)
                & (ahead < _NEWER_LIMIT)
                & (
                    newest[NUM_WHEELS:] - stamp_s[NUM_WHEELS - 1:count - 1]
                    <= self._stale_after_s
                )
            )
        ends = np.arange(count)
        for offset in range(NUM_WHEELS):
            # Along rows offset, offset + 4, ...: the first row at or after each whose link
            # to the next counter breaks.
            chain = link[offset::NUM_WHEELS]
            index = np.where(chain, len(chain), np.arange(len(chain)))
            first_break = np.minimum.accumulate(index[::-1])[::-1]
            first_break = np.minimum(first_break, len(chain) - 1)
            ends[offset::NUM_WHEELS] = offset + NUM_WHEELS * first_break
        return ends.tolist()

    def _oldest_pending(self) -> int:
        newest = next(reversed(self._pending))
        return max(self._pending, key=lambda c: (newest - c) % COUNTER_MODULO)

    @staticmethod
    def _is_behind(counter: int, reference: int) -> bool:
        return (counter - reference) % COUNTER_MODULO >= _NEWER_LIMIT

    def _abandon(self, counters: list[int]) -> None:
        for counter in counters:
            del self._pending[counter]
            del self._contents[counter]
            del self._first_stamp_s[counter]
            self._count('incomplete')

    def _count_copy(self, first: object, again: object) -> bool:
        """Count a second frame for a wheel and counter; True when it differs from the first."""
        if first is None or first == again:
            self._count('duplicate_frame')
            return False
        self._count('conflicting_frame')
        self.conflicts += 1
        return True


class SampleAssembler:
    """
    Turns a stream of decoded STEER_STATE / WHEEL_STATE records into complete samples.

    A sample is complete when the four STEER_STATE frames of one counter have arrived, in any
    order; samples come out in completion order. With ``drop_older`` (the live bridge) a
    counter still missing a wheel is given up (counted 'steer_incomplete') when a newer counter
    completes, so the control loop never waits for a lost frame and never acts on a sample
    older than one it already acted on. Without it (the offline replay: every complete sample
    is a row) an older counter stays open until it completes, falls eight counters behind the
    newest complete one, more than four counters are open, or the stream goes stale. Frames
    of a counter already complete are duplicates, frames of a counter given up are late; both
    are counted and dropped. A copy of a frame (the same bytes: CAN's double reception) is a
    duplicate; a different frame for a wheel and counter that already has one is a conflict
    (a second sender, a faulty module): it gives the counter up, since which of the two is the
    robot's is unknown, and the counter's later frames are refused. With ``drop_older`` a
    frame for a counter older than the newest complete one is a conflict too (one sender's
    frames come in order: it is another's, or a module's queue reordered). Counters wrap at
    256; a gap longer than ``stale_after_s`` resets the window.

    Attributes:
        problems: Counts by reason ('steer_incomplete', 'steer_duplicate_frame',
            'steer_conflicting_frame', 'steer_late_frame', and the same with 'wheel_').

    """

    def __init__(self, stale_after_s: float = 1.0, drop_older: bool = True) -> None:
        """
        Create an empty assembler.

        Args:
            stale_after_s: A silence longer than this forgets the counter history (at 100 Hz
                the counter wraps every 2.56 s, so it must stay below half of that).
            drop_older: Give up older incomplete counters once a newer one completes.

        """
        self.problems: collections.Counter[str] = collections.Counter()
        self._stale_after_s = stale_after_s
        self._steer = _CounterWindow[SteerState]('steer', stale_after_s, self.problems, drop_older)
        self._wheel = _CounterWindow[WheelState]('wheel', stale_after_s, self.problems, drop_older)
        self._latest_wheel_set: WheelSet | None = None

    def flush(self) -> None:
        """End of the stream: count every sample still waiting for a frame as incomplete."""
        self._steer.flush()
        self._wheel.flush()

    def reset(self) -> None:
        """Forget every pending frame and the counter history (keeps the problem counts)."""
        self._steer.reset()
        self._wheel.reset()
        self._latest_wheel_set = None

    def add_rows(
        self,
        steer: bool,
        counter: np.ndarray,
        wheel: np.ndarray,
        stamp_s: np.ndarray,
        rows,
        payloads: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """
        Feed n decoded STEER_STATE (or n WHEEL_STATE) frames given by rows (the replay).

        The same counting and the same samples as :meth:`add` frame by frame, without records:
        wheel sets are counted for their problems but not paired with samples.

        Args:
            steer: The frames are STEER_STATE frames, else WHEEL_STATE.
            counter: Their counters, shape (n,).
            wheel: Their wheel indices, shape (n,).
            stamp_s: Their receive times, s, shape (n,).
            rows: What identifies each frame (e.g. its row in the log), shape (n,).
            payloads: What each frame says, as :meth:`add`'s payload (the 8 data bytes as
                one integer, say), shape (n,).

        Returns:
            The rows of wheels 0..3 of each completed sample, shape (m, 4), and the row that
            completed it, shape (m,).

        """
        window = self._steer if steer else self._wheel
        return window.add_rows(counter, wheel, stamp_s, rows, payloads)

    @property
    def pending_rows(self) -> list:
        """Give what identifies every STEER_STATE frame still waiting for its sample."""
        return self._steer.pending_items

    @property
    def conflicts(self) -> int:
        """Give how many frames contradicted another of their wheel and counter, or the order."""
        return self._steer.conflicts + self._wheel.conflicts

    def add(
        self, record: SteerState | WheelState, stamp_s: float, payload: object = None
    ) -> Sample | WheelSet | None:
        """
        Feed one decoded frame.

        Args:
            record: A SteerState or WheelState.
            stamp_s: Its receive time, s.
            payload: What the frame said (its data bytes), to tell a copy of a frame from a
                different frame of the same wheel and counter; None: the record.

        Returns:
            A Sample when this frame completed one, a WheelSet when it completed the wheel
            frames of a counter, otherwise None.

        """
        content = record if payload is None else payload
        if isinstance(record, SteerState):
            steer = self._steer.add(record.counter, record.wheel, record, stamp_s, content)
            if steer is None:
                return None
            wheel_set = self._latest_wheel_set
            # The same counter a lap of the counter ago is another sample's.
            if wheel_set is not None and (
                wheel_set.counter != record.counter
                or stamp_s - wheel_set.stamp_s > self._stale_after_s
            ):
                wheel_set = None
            return Sample(
                record.counter, steer, stamp_s, wheel_set, self._steer.completed_first_stamp_s
            )
        wheels = self._wheel.add(record.counter, record.wheel, record, stamp_s, content)
        if wheels is None:
            return None
        self._latest_wheel_set = WheelSet(record.counter, wheels, stamp_s)
        return self._latest_wheel_set
