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

"""BusLink: the link survives failures, backs off, and recovers; filters pass only ours."""

import socket
import threading

from azimut_force_guide.bridge.bus import (
    BusLink,
    echoes_own_frames,
    open_bus,
    protocol_filters,
    receive_buffer_bytes,
)
from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.errors import BusError
import can
import pytest

from ..can_tiers import make_tier, TIERS
from ..support import FakeClock


class FlakyBus(can.BusABC):
    """A bus that fails while `down` is set (like an interface taken down)."""

    def __init__(self, state):
        self.flags = state
        self.sent = []
        super().__init__(channel='flaky')

    def _recv_internal(self, timeout):
        if self.flags['down']:
            raise can.CanOperationError('Network is down', error_code=100)
        return can.Message(arbitration_id=0x110, data=bytes(8)), False

    def send(self, msg, timeout=None):
        if self.flags['down']:
            raise can.CanOperationError('Network is down', error_code=100)
        self.sent.append(msg)


def test_link_goes_down_backs_off_and_recovers():
    state = {'down': False, 'opens': 0}
    events = []
    clock = FakeClock()

    def factory():
        state['opens'] += 1
        if state['down']:
            raise BusError('cannot open: down')
        return FlakyBus(state)

    link = BusLink(
        factory,
        on_state=lambda s, why: events.append(s),
        min_backoff_s=0.125,
        max_backoff_s=0.5,
        clock=clock,
    )
    assert link.recv(0.001) is not None and link.up
    state['down'] = True
    assert link.recv(0.001) is None and not link.up  # the receive fails: back-off 0.125 s
    assert not link.send(can.Message(arbitration_id=0x100, data=bytes(8)))
    opens = []
    for _ in range(12):
        clock.advance(0.125)  # binary fractions: the clock adds up exactly
        link.recv(0.001)
        opens.append(state['opens'])
    # Retries after 0.125, 0.25, then every 0.5 s (the back-off doubles up to its maximum).
    assert [b - a for a, b in zip([1] + opens[:-1], opens, strict=True)] == [
        1, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0
    ]
    assert not link.up
    state['down'] = False
    clock.advance(0.5)
    assert link.recv(0.001) is not None
    assert link.up and link.reopen_count == 2
    # Down twice: the receive failed, then the reopening failed (a new reason).
    assert events == [BusState.ACTIVE, BusState.DOWN, BusState.DOWN, BusState.ACTIVE]
    assert link.send(can.Message(arbitration_id=0x100, data=bytes(8)))
    link.close()
    assert link.recv(0.001) is None


class ClosedUnderUs(can.BusABC):
    """
    A bus whose socket is closed while a receive waits on it (select on -1: ValueError).

    With ``link`` set, a send on another thread fails first (the interface went down) and
    the link shuts this bus, as it happens between the two threads.
    """

    def __init__(self):
        self.link = None
        super().__init__(channel='closed')

    def _recv_internal(self, timeout):
        if self.link is not None:
            assert not self.link.send(can.Message(arbitration_id=0x100, data=bytes(8)))
        raise ValueError('file descriptor cannot be a negative integer (-1)')

    def send(self, msg, timeout=None):
        raise can.CanOperationError('Network is down', error_code=100)


@pytest.mark.parametrize('send_failed_first', [False, True], ids=['alone', 'after a send'])
def test_a_receive_on_a_bus_closed_under_it_is_a_link_failure_not_a_crash(send_failed_first):
    bus = ClosedUnderUs()
    downs = []
    link = BusLink(
        lambda: bus,
        on_state=lambda state, why: downs.append(why) if state is BusState.DOWN else None,
    )
    if send_failed_first:
        bus.link = link
    assert link.recv(0.0) is None and not link.up
    # Said once: by the receive, or by the send that closed the bus (not again by the receive).
    said = 'send failed: Network is down' if send_failed_first else 'receive failed: file'
    assert len(downs) == 1 and downs[0].startswith(said), downs


class SendOnClosed(ClosedUnderUs):
    """Receives nothing; its send meets the socket the bus thread's failure closed."""

    def _recv_internal(self, timeout):
        return None, False

    def send(self, msg, timeout=None):
        raise ValueError('file descriptor cannot be a negative integer (-1)')


def test_a_send_on_a_bus_closed_under_it_is_a_lost_frame_not_a_crash():
    downs = []
    link = BusLink(
        SendOnClosed,
        on_state=lambda state, why: downs.append(why) if state is BusState.DOWN else None,
    )
    assert link.recv(0.0) is None and link.up
    assert not link.send(can.Message(arbitration_id=0x100, data=bytes(8)))
    assert not link.up and len(downs) == 1 and downs[0].startswith('send failed')


class _ReplacedWhileWaiting:
    """The link's lock: once armed, its next taker finds the bus replaced by the bus thread."""

    def __init__(self, link, successor) -> None:
        self._lock = threading.Lock()
        self._link, self._successor = link, successor
        self.armed = False

    def __enter__(self):
        self._lock.acquire()
        if self.armed:
            # The bus thread failed the bus and opened the next one while this thread waited.
            self.armed = False
            self._link._bus = self._successor
        return self

    def __exit__(self, *exc) -> None:
        self._lock.release()


class FailsLate(SendOnClosed):
    """Its send fails; the link's lock is armed as it does."""

    def __init__(self):
        super().__init__()
        self.lock = None
        self.shut = False

    def send(self, msg, timeout=None):
        if self.lock is not None:
            self.lock.armed = True
        raise can.CanOperationError('Network is down', error_code=100)

    def shutdown(self):
        self.shut = True
        super().shutdown()


def test_a_send_failing_on_a_bus_replaced_since_leaves_its_successor_up():
    # The send's failure was judged on the bus before it took the lock: it shut the bus the
    # bus thread had just reopened (a second outage and hold, for one failure).
    failing, successor = FailsLate(), FailsLate()
    link = BusLink(lambda: failing)
    assert link.recv(0.0) is None and link.up
    failing.lock = link._lock = _ReplacedWhileWaiting(link, successor)
    assert not link.send(can.Message(arbitration_id=0x100, data=bytes(8)))
    assert link._bus is successor and not successor.shut


class ReopenedDuringShutdown(SendOnClosed):
    """Its send fails; while it is shut down the bus thread runs, and receives."""

    def __init__(self, clock):
        super().__init__()
        self.clock = clock

    def send(self, msg, timeout=None):
        raise can.CanOperationError('Network is down', error_code=100)

    def shutdown(self):
        # A thread switch inside the send's failure: the bus thread, past the back-off,
        # finds no bus and opens the next one.
        self.clock.advance(1.0)
        assert self.link.recv(0.0) is None
        super().shutdown()


def test_a_link_reopened_while_a_send_fails_is_reported_up_last():
    # The send's failure had set the link's state after the lock: the bus thread reopened in
    # between (no ACTIVE: still "up"), then the send marked the open link down, for good.
    clock, states = FakeClock(), []
    failing = ReopenedDuringShutdown(clock)
    buses = iter([failing, SendOnClosed()])
    link = BusLink(
        lambda: next(buses), on_state=lambda *change: states.append(change), clock=clock
    )
    failing.link = link
    assert link.recv(0.0) is None and link.up
    assert not link.send(can.Message(arbitration_id=0x100, data=bytes(8)))
    assert link.up and link._bus is not None and link.reopen_count == 2
    assert states == [
        (BusState.ACTIVE, ''),
        (BusState.DOWN, 'send failed: Network is down [Error Code 100]'),
        (BusState.ACTIVE, ''),
    ]


class QueueFull(SendOnClosed):
    """Receives nothing; its transmit queue is full (the robot unpowered: no ack)."""

    error = can.CanOperationError('Transmit buffer full')

    def send(self, msg, timeout=None):
        raise self.error


@pytest.mark.parametrize(
    'error',
    [
        can.CanOperationError('Transmit buffer full'),  # python-can, once the timeout passed
        can.CanOperationError('Failed to transmit: No buffer space available', 105),
        can.CanOperationError('Failed to transmit: Resource temporarily unavailable', 11),
    ],
    ids=['timeout', 'ENOBUFS', 'EAGAIN'],
)
def test_a_full_transmit_queue_is_a_lost_frame_not_a_link_to_reopen(error):
    # It had torn the link down: a reopen cycle, a hold and lost frames, for one frame.
    downs = []
    bus = QueueFull()
    bus.error = error
    link = BusLink(
        lambda: bus,
        on_state=lambda state, why: downs.append(why) if state is BusState.DOWN else None,
    )
    assert link.recv(0.0) is None and link.up
    assert not link.send(can.Message(arbitration_id=0x100, data=bytes(8)))
    assert link.up and downs == []


def test_a_bus_that_never_opens_is_reported_once_per_reason():
    reasons = iter(['No such device'] * 3 + ['Network is down'] * 2)
    events = []
    clock = FakeClock()

    def factory():
        why = next(reasons, None)
        if why is None:
            return FlakyBus({'down': False})
        raise BusError(f'cannot open can0: {why}')

    link = BusLink(factory, on_state=lambda s, why: events.append((s, why)), clock=clock)
    for _ in range(6):
        link.recv(0.001)
        clock.advance(10.0)  # past any back-off
    assert events == [
        (BusState.DOWN, 'cannot open can0: No such device'),
        (BusState.DOWN, 'cannot open can0: Network is down'),
        (BusState.ACTIVE, ''),
    ]
    assert link.up and link.reopen_count == 1


class CappedSocket:
    """A socket as an unprivileged process gets it: SO_RCVBUFFORCE refused, rmem_max caps."""

    def __init__(self, rmem_max):
        self.rmem_max = rmem_max
        self.granted = 212992

    def setsockopt(self, level, option, value):
        if option == socket.SO_RCVBUF:
            self.granted = 2 * min(value, self.rmem_max)  # the kernel doubles it
        else:
            raise PermissionError(1, 'Operation not permitted')

    def getsockopt(self, level, option):
        return self.granted


class SocketBus(can.BusABC):
    def __init__(self, sock, **kwargs):
        self.socket = sock
        super().__init__(channel='capped')

    def _recv_internal(self, timeout):
        return None, False

    def send(self, msg, timeout=None):
        pass


class Recorded:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(('warning', text))

    def debug(self, text):
        self.lines.append(('debug', text))


@pytest.mark.parametrize(('rmem_max', 'warned'), [(212992, True), (64 * 1024 * 1024, False)])
def test_a_receive_buffer_smaller_than_asked_for_is_warned_about(monkeypatch, rmem_max, warned):
    sock = CappedSocket(rmem_max)
    monkeypatch.setattr(can, 'Bus', lambda **kwargs: SocketBus(sock))
    logger = Recorded()
    bus = open_bus('socketcan', 'can0', [0x110], 32 * 1024 * 1024, logger=logger)
    assert receive_buffer_bytes(bus) == 2 * min(32 * 1024 * 1024, rmem_max)
    warnings = [text for kind, text in logger.lines if kind == 'warning']
    if warned:
        assert warnings == [
            'can0: receive buffer 425984 bytes, below the 33554432 asked for: frames are lost '
            'at bus load (run with CAP_NET_ADMIN, or raise net.core.rmem_max)'
        ]
    else:
        assert warnings == []


def test_filters_are_exact_11_bit_matches():
    assert protocol_filters([0x110, 0x001]) == [
        {'can_id': 0x110, 'can_mask': 0x7FF, 'extended': False},
        {'can_id': 0x001, 'can_mask': 0x7FF, 'extended': False},
    ]


def test_virtual_bus_passes_error_frames_to_the_bridge():
    bus = open_bus('virtual', 'errors', [0x110])
    sender = can.Bus(interface='virtual', channel='errors')
    try:
        sender.send(can.Message(arbitration_id=0x040, is_error_frame=True, data=bytes(8)))
        assert bus.recv(0.5).is_error_frame
    finally:
        bus.shutdown()
        sender.shutdown()


@pytest.mark.parametrize('tier_name', TIERS)
def test_a_bus_the_bridge_opens_gives_it_none_of_its_own_frames(tier_name):
    # What echoes_own_frames says of SocketCAN and of the virtual bus: another socket sees
    # our frame, ours does not.
    tier = make_tier(tier_name)
    ours = open_bus(tier.bus_type, tier.channel, [0x100])
    other = tier.bus()
    try:
        ours.send(can.Message(arbitration_id=0x100, data=bytes(8), is_extended_id=False))
        assert other.recv(5.0) is not None
        assert ours.recv(0.2) is None
        assert not echoes_own_frames(tier.bus_type)
    finally:
        ours.shutdown()
        other.shutdown()


def test_open_bus_failure_is_a_bus_error():
    with pytest.raises(BusError, match='cannot open nosuchinterface bus'):
        open_bus('nosuchinterface', 'x', [0x110])
