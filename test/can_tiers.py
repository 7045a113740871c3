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
Run the same node tests on python-can's in-process `virtual` bus and on real SocketCAN vcan0.

python-can's back-to-back pattern: one test class, a `tier` fixture that gives it a bus. The
vcan tier is marked `vcan`; `./dev test` runs it natively where vcan0 exists, otherwise inside
the QEMU guest (tools/vcan_guest). With AZIMUT_REQUIRE_VCAN=1 (what ./dev test sets) a missing
vcan0 fails the tier instead of skipping it.

Python in the emulated guest runs 13-50x slower, so logs are replayed in slow motion:
AZIMUT_TEST_TIME_SCALE stretches every log and every rate/timeout parameter of the nodes by the
same factor, and the assertions stay exactly the same.
"""

from __future__ import annotations

import os
import socket
import subprocess
import threading
import time
import uuid

from azimut_force_guide.bridge.bus import open_bus
from azimut_force_guide.errors import BusError
import can
import pytest

TIME_SCALE = float(os.environ.get('AZIMUT_TEST_TIME_SCALE', '1'))
VCAN_CHANNEL = os.environ.get('AZIMUT_TEST_VCAN', 'vcan0')


def vcan_available(channel: str = VCAN_CHANNEL) -> bool:
    """Whether a raw CAN socket can bind to the channel here."""
    try:
        sock = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    except (OSError, AttributeError):
        return False
    try:
        sock.bind((channel,))
    except OSError:
        return False
    finally:
        sock.close()
    return True


class _Downable(can.BusABC):
    """Wraps a virtual bus; fails like a SocketCAN bus whose interface is down."""

    def __init__(self, inner: can.BusABC, tier: VirtualTier) -> None:
        self._inner = inner
        self._tier = tier
        super().__init__(channel=inner.channel_info)

    def _recv_internal(self, timeout):
        if self._tier.down:
            time.sleep(min(timeout or 0.0, 0.01))
            raise can.CanOperationError('Network is down', error_code=100)
        return self._inner.recv(timeout), True

    def send(self, msg, timeout=None):
        if self._tier.down:
            raise can.CanOperationError('Network is down', error_code=100)
        self._inner.send(msg, timeout)

    def shutdown(self):
        self._inner.shutdown()
        super().shutdown()


class RestampingBus(can.BusABC):
    """
    A bus whose received frames carry a clock's time instead of their receive time.

    Lockstep tests inject a FakeClock into the nodes and give their bus this wrapper, so that
    the frames they read carry the log's time on every tier (SocketCAN stamps in the kernel).

    Args:
        inner: The real bus (shut down with this one).
        clock: The clock.

    """

    def __init__(self, inner: can.BusABC, clock) -> None:
        self._inner = inner
        self._clock = clock
        super().__init__(channel=inner.channel_info)

    def _recv_internal(self, timeout):
        message = self._inner.recv(timeout)
        if message is not None:
            message.timestamp = self._clock()
        return message, False

    def send(self, msg, timeout=None):
        self._inner.send(msg, timeout)

    def shutdown(self):
        self._inner.shutdown()
        super().shutdown()


class VirtualTier:
    """python-can's in-process virtual bus; a fresh channel per test."""

    name = 'virtual'
    bus_type = 'virtual'

    def __init__(self) -> None:
        self.channel = f'azimut-{uuid.uuid4().hex[:8]}'
        self.down = False

    def bus(self) -> can.BusABC:
        return can.Bus(interface='virtual', channel=self.channel)

    def bridge_factory(self, frame_ids):
        def factory():
            if self.down:
                raise BusError(f'virtual interface {self.channel} is down')
            return _Downable(open_bus('virtual', self.channel, frame_ids), self)

        return factory

    def set_link(self, up: bool) -> None:
        self.down = not up


class VcanTier:
    """Real SocketCAN on vcan0 (kernel filters, kernel timestamps, real socket errors)."""

    name = 'vcan'
    bus_type = 'socketcan'

    def __init__(self) -> None:
        self.channel = VCAN_CHANNEL

    def bus(self) -> can.BusABC:
        bus = can.Bus(interface='socketcan', channel=self.channel)
        bus.socket.setsockopt(socket.SOL_SOCKET, getattr(socket, 'SO_RCVBUFFORCE', 33), 1 << 24)
        return bus

    def bridge_factory(self, frame_ids):
        return None  # the node opens vcan0 from its parameters, exactly as on the robot

    def set_link(self, up: bool) -> None:
        subprocess.run(
            ['ip', 'link', 'set', self.channel, 'up' if up else 'down'], check=True, timeout=10
        )


def make_tier(name: str):
    """Make the tier object for a fixture parameter, skipping (or failing) without vcan."""
    if name == 'virtual':
        return VirtualTier()
    if not vcan_available():
        message = f'no {VCAN_CHANNEL} here: ./dev test runs this tier in the QEMU guest'
        if os.environ.get('AZIMUT_REQUIRE_VCAN') == '1':
            pytest.fail(message)
        pytest.skip(message)
    return VcanTier()


TIERS = ['virtual', pytest.param('vcan', marks=pytest.mark.vcan)]


class Player(threading.Thread):
    """Sends logged messages with their (already scaled) relative timing."""

    def __init__(self, bus: can.BusABC, messages: list) -> None:
        super().__init__(name='player', daemon=True)
        self._bus = bus
        self._messages = messages
        self._stopped = threading.Event()
        self.lost = 0

    def stop(self) -> None:
        """Stop before the end of the log (the frame being sent still goes)."""
        self._stopped.set()
        self.join()

    def run(self) -> None:
        # Frames closer than a millisecond go out as one burst after one sleep: a thread that
        # wakes per frame (9 per sample) would starve the nodes of the GIL on a 2-core machine.
        start = time.monotonic()
        first = self._messages[0].timestamp
        for message in self._messages:
            if self._stopped.is_set():
                return
            delay = start + (message.timestamp - first) - time.monotonic()
            if delay > 0.001:
                self._stopped.wait(delay)
            try:
                self._bus.send(message)
            except can.CanOperationError:
                # A socket reports an interface that went down (and up) once, on its next
                # call: that frame is lost, as on a real bus; the log goes on.
                self.lost += 1


class Monitor(threading.Thread):
    """An independent socket on the bus that records every frame with its receive time."""

    def __init__(self, bus: can.BusABC) -> None:
        super().__init__(name='monitor', daemon=True)
        self._bus = bus
        self.frames: list[can.Message] = []
        self._running = True

    def run(self) -> None:
        while self._running:
            try:
                message = self._bus.recv(0.05)
            except can.CanOperationError:
                continue  # the interface went down under the monitor: keep listening
            if message is not None:
                self.frames.append(message)

    def stop(self) -> None:
        self._running = False
        self.join(timeout=2.0)

    def summary(self) -> dict:
        """Frames seen by id (for assertion messages)."""
        counts: dict[str, int] = {}
        for frame in list(self.frames):
            key = 'error' if frame.is_error_frame else f'0x{frame.arbitration_id:03X}'
            counts[key] = counts.get(key, 0) + 1
        return counts

    def commands(self, codec, after_s: float = 0.0) -> list:
        """Decode the ICR_COMMAND frames seen, with receive times (after a time, optional)."""
        return [
            (m.timestamp, codec.decode(m.arbitration_id, m.data))
            for m in list(self.frames)
            if m.arbitration_id == 0x100 and not m.is_error_frame and m.timestamp >= after_s
        ]


# How long a test waits for an event before it gives up and says what did not happen. Only a
# broken test ever waits this long: a loaded machine or the emulated guest is slow, not wrong,
# so no test asserts how soon something happens (bench/ measures that).
PATIENCE_S = 60.0


def wait_for(predicate, timeout_s: float = PATIENCE_S, period_s: float = 0.01) -> bool:
    """Poll until predicate() is true or timeout_s (scaled by TIME_SCALE) has passed."""
    deadline = time.monotonic() + timeout_s * TIME_SCALE
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period_s)
    return predicate()


def wait_until(predicate, what: str, timeout_s: float = PATIENCE_S) -> None:
    """Wait for an event; fail saying what did not happen if it never comes."""
    if not wait_for(predicate, timeout_s):
        raise AssertionError(f'waited {timeout_s * TIME_SCALE:g} s for {what}: it never happened')


def completes_sample(message, seen: dict[int, set[int]]) -> int | None:
    """Give the counter of the sample this frame completes (its 4th STEER_STATE), else None."""
    if message.is_error_frame or not 0x110 <= message.arbitration_id <= 0x113:
        return None
    if len(message.data) != 8:
        return None
    wheels = seen.setdefault(message.data[7], set())
    wheels.add(message.arbitration_id)
    if len(wheels) < 4:
        return None
    del seen[message.data[7]]
    return message.data[7]


class SampleOrder:
    """
    Which complete samples the bridge answers, across the calls of one rig's lockstep.

    Only one newer than the newest it completed (counters wrap at 256; after a second of
    silence, the assembler's stale_after_s, any is new): a second stream's samples can make
    the robot's own all older, and they go unanswered.
    """

    def __init__(self) -> None:
        self._seen: dict[int, set[int]] = {}
        self._newest: tuple[int, float] | None = None  # counter, time

    def answered(self, message) -> int | None:
        """Give the counter of the sample this frame completes if it will be answered."""
        counter = completes_sample(message, self._seen)
        if counter is None:
            return None
        newest = self._newest
        if (
            newest is None
            or 0 < (counter - newest[0]) % 256 < 128
            or message.timestamp - newest[1] > 1.0
        ):
            self._newest = (counter, message.timestamp)
            return counter
        return None


def play_in_lockstep(
    bus: can.BusABC, messages: list, monitor, clock, order: SampleOrder | None = None
) -> None:
    """
    Send a log sample by sample, each once the nodes have answered the one before.

    The clock (a test's FakeClock, injected into the nodes) reads each frame's log time as it
    goes out, and the nodes' bus gives the frames that time as their stamp: the nodes see the
    log exactly as the robot sent it, whatever the speed of this machine.

    Args:
        bus: Where the frames go.
        messages: The log's frames (python-can messages, log timestamps).
        monitor: A Monitor on the bus; the answer to a sample is the ICR_COMMAND naming it.
        clock: A FakeClock; it is set to each frame's timestamp before the frame is sent.
        order: What the bridge completed before (a rig's, kept across its calls); None: a
            fresh one.

    """
    order = SampleOrder() if order is None else order
    for message in messages:
        clock.now_s = message.timestamp
        mark = len(monitor.frames)
        bus.send(message)
        counter = order.answered(message)
        if counter is not None:
            wait_until(
                lambda counter=counter, mark=mark: any(
                    m.arbitration_id == 0x100 and m.data[7] == counter
                    for m in monitor.frames[mark:]
                ),
                f'the answer to sample {counter}',
            )
