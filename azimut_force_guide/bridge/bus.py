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
The CAN bus side of the bridge: python-can done properly for SocketCAN.

Kernel receive filters for exactly the protocol's ids (error frames pass as well), a large
receive buffer (a Python receiver otherwise loses frames when the bus is loaded: vcan and real
controllers have no back-pressure), kernel timestamps (python-can's socketcan gives them), and a
link that survives the interface going down or bus-off: it reports, backs off, reopens.
"""

from __future__ import annotations

import collections
from collections.abc import Callable, Iterable
import errno
import logging
import socket
import threading
import time

from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.errors import BusError
import can

__all__ = [
    'BusLink',
    'echoes_own_frames',
    'interface_is_up',
    'open_bus',
    'protocol_filters',
    'receive_buffer_bytes',
]

_LOG = logging.getLogger(__name__)
_SO_RCVBUFFORCE = getattr(socket, 'SO_RCVBUFFORCE', 33)


def protocol_filters(frame_ids: Iterable[int]) -> list[dict]:
    """python-can filters passing exactly these 11-bit ids."""
    return [{'can_id': i, 'can_mask': 0x7FF, 'extended': False} for i in frame_ids]


# Buses that give a socket its own frames back although opened with receive_own_messages=False:
# udp_multicast (the host's multicast loopback) and gs_usb (candleLight firmware echoes every
# frame sent; python-can passes the echoes on). SocketCAN (CAN_RAW_RECV_OWN_MSGS off; other
# sockets see the frames), the virtual bus, pcan, kvaser and slcan give nothing back.
_ECHO_BUS_TYPES = frozenset({'udp_multicast', 'gs_usb'})


def echoes_own_frames(bus_type: str) -> bool:
    """
    Whether a bus of this type gives our own frames back (False when not known).

    Taken for an echo, a copy of one of our last commands (a replay by another node) would be
    swallowed; an echo taken for another node's frame is a second master, a hold that shows.
    """
    return bus_type in _ECHO_BUS_TYPES


def _queue_full(error: can.CanOperationError) -> bool:
    code = getattr(error, 'error_code', None)
    return code in (errno.ENOBUFS, errno.EAGAIN) or 'buffer full' in str(error).lower()


def interface_is_up(channel: str) -> bool | None:
    """Whether a network interface is administratively up (IFF_UP), None if unknown/absent."""
    try:
        with open(f'/sys/class/net/{channel}/flags', encoding='ascii') as handle:
            return bool(int(handle.read().strip(), 16) & 0x1)
    except (OSError, ValueError):
        return None


def receive_buffer_bytes(bus: can.BusABC) -> int | None:
    """Read the socket receive buffer the kernel gave a bus (None: the bus has no socket)."""
    sock = getattr(bus, 'socket', None)
    if sock is None:
        return None
    try:
        return sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
    except OSError:
        return None


def _grow_receive_buffer(bus: can.BusABC, size_bytes: int, logger) -> int | None:
    sock = getattr(bus, 'socket', None)
    if sock is None or size_bytes <= 0:
        return receive_buffer_bytes(bus)
    try:
        sock.setsockopt(socket.SOL_SOCKET, _SO_RCVBUFFORCE, size_bytes)
    except OSError:
        # Without CAP_NET_ADMIN only rmem_max applies: still ask, and report what we got.
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, size_bytes)
        except OSError as error:
            logger.warning(f'cannot set the receive buffer: {error}')
    return receive_buffer_bytes(bus)


def open_bus(
    bus_type: str,
    channel: str,
    frame_ids: Iterable[int],
    receive_buffer_bytes: int = 32 * 1024 * 1024,
    logger=None,
    **kwargs,
) -> can.BusABC:
    """
    Open a python-can bus filtered to the protocol.

    Args:
        bus_type: python-can interface ('socketcan', 'virtual', ...).
        channel: Channel ('can0', 'vcan0', or a virtual bus name).
        frame_ids: The ids to receive (kernel filters on socketcan; elsewhere every frame
            comes through and the bridge counts strangers as unknown ids).
        receive_buffer_bytes: Socket receive buffer to ask for (socketcan only). The kernel
            reports twice what it granted; a smaller buffer than asked (no CAP_NET_ADMIN:
            net.core.rmem_max caps it) is warned about.
        logger: Where to say so (a node's logger; default: this module's logging logger).
        **kwargs: Passed to can.Bus.

    Raises:
        BusError: The bus cannot be opened, with the interface and the OS's reason.

    """
    logger = logger or _LOG
    # Kernel filters on SocketCAN, where error frames bypass them (CAN_RAW_ERR_FILTER). Other
    # interfaces filter in software and would drop error frames too: the bridge filters there.
    filters = protocol_filters(frame_ids) if bus_type == 'socketcan' else None
    try:
        bus = can.Bus(
            interface=bus_type,
            channel=channel,
            can_filters=filters,
            receive_own_messages=False,
            **kwargs,
        )
    except (can.CanError, OSError, ValueError, ImportError) as error:
        raise BusError(f'cannot open {bus_type} bus {channel!r}: {error}') from error
    got = _grow_receive_buffer(bus, receive_buffer_bytes, logger)
    if got is not None and got < receive_buffer_bytes:
        logger.warning(
            f'{channel}: receive buffer {got} bytes, below the {receive_buffer_bytes} asked '
            'for: frames are lost at bus load (run with CAP_NET_ADMIN, or raise '
            'net.core.rmem_max)'
        )
    elif got is not None:
        logger.debug(f'{channel}: receive buffer {got} bytes')
    return bus


class BusLink:
    """
    A bus that reopens itself: recv and send never raise, the state says what is going on.

    One thread receives; any thread may send (python-can buses are safe for that, and a lock
    guards the swap when the bus is reopened).
    """

    def __init__(
        self,
        factory: Callable[[], can.BusABC],
        channel: str = '',
        on_state: Callable[[BusState, str], None] | None = None,
        min_backoff_s: float = 0.1,
        max_backoff_s: float = 2.0,
        logger=None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        """
        Create the link; the first open happens on the first recv.

        Args:
            factory: Opens the bus (raises BusError when it cannot).
            channel: Interface name, to watch its IFF_UP flag ('' for none).
            on_state: Called with (DOWN, why) when the link fails or cannot open, and
                (ACTIVE, '') when it is up; once per change (a new reason is one).
            min_backoff_s: First retry delay.
            max_backoff_s: Longest retry delay.
            logger: A node's logger (default: this module's logging logger).
            clock: Steady clock for the back-off, s.

        """
        self._logger = logger or _LOG
        self._clock = clock
        self._factory = factory
        self._channel = channel
        self._on_state = on_state or (lambda state, why: None)
        self._min_backoff_s = min_backoff_s
        self._max_backoff_s = max_backoff_s
        self._backoff_s = min_backoff_s
        self._retry_at = 0.0
        self._bus: can.BusABC | None = None
        # Guards the bus, its state (up, the back-off) and the changes to report: the bus
        # thread and a sending thread both fail and reopen it.
        self._lock = threading.Lock()
        self._closed = False
        self.up = False
        self.reopen_count = 0
        self.last_error = ''
        self.receive_buffer_bytes: int | None = None
        self._changes: collections.deque[tuple[BusState, str]] = collections.deque()
        # One thread reports, in the changes' order. Not reentrant: on_state must not send
        # on, or close, this link (the node's callback only judges the faults).
        self._report_lock = threading.Lock()
        self._reported: tuple[BusState, str] | None = None

    def _report_changes(self) -> None:
        # In the order the changes were made (under the lock), each once: a DOWN decided on
        # one thread is never said after the ACTIVE of a reopen that followed it on the
        # other (the link would stay held, up). Once per change: a bus that stays
        # unopenable for an hour is said once, not every retry; a new reason is a change.
        with self._report_lock:
            while True:
                with self._lock:
                    if not self._changes:
                        return
                    change = self._changes.popleft()
                if self._reported != change:
                    self._reported = change
                    self._on_state(*change)

    def _fail(self, why: str, failed: can.BusABC | None = None) -> None:
        # failed: the bus that failed; None for the link itself (cannot open, interface
        # down). Judged under the lock: a bus the other thread has replaced since failed
        # before, and was handled then; closing its successor would take a good link down.
        # The state changes with the bus, under the same lock: the other thread must not
        # find the bus gone with the back-off not yet set (it reopened at once, then this
        # thread marked the open link down for good).
        with self._lock:
            if failed is not None and failed is not self._bus:
                return
            # The bus last: recv reads it without the lock, and then the back-off must be set.
            self._retry_at = self._clock() + self._backoff_s
            self._backoff_s = min(self._backoff_s * 2.0, self._max_backoff_s)
            self.last_error = why
            self.up = False
            self._changes.append((BusState.DOWN, why))
            bus, self._bus = self._bus, None
        if bus is not None:
            try:
                bus.shutdown()
            except (can.CanError, OSError) as error:
                self._logger.debug(f'shutdown after failure: {error}')
        self._report_changes()

    def _try_open(self) -> bool:
        if self._channel and interface_is_up(self._channel) is False:
            self._fail(f'interface {self._channel} is down')
            return False
        try:
            bus = self._factory()
        except BusError as error:
            self._fail(str(error))
            return False
        with self._lock:
            if self._closed:
                bus.shutdown()
                return False
            self._bus = bus
            self._backoff_s = self._min_backoff_s
            if not self.up:
                self.up = True
                self.reopen_count += 1
                self._changes.append((BusState.ACTIVE, ''))
        self.receive_buffer_bytes = receive_buffer_bytes(bus)
        self._report_changes()
        return True

    def recv(self, timeout_s: float) -> can.Message | None:
        """Receive one frame, or None after timeout_s (or while the link is down)."""
        if self._closed:
            return None
        if self._bus is None:
            wait_s = self._retry_at - self._clock()
            if wait_s > 0:
                time.sleep(min(wait_s, timeout_s))
                return None
            if not self._try_open():
                return None
        bus = self._bus
        if bus is None:
            return None  # failed by a send on another thread since the check above
        try:
            message = bus.recv(timeout=timeout_s)
        except (can.CanError, OSError, AttributeError, ValueError) as error:
            # AttributeError, ValueError: the bus was shut down under us, by close() or by a
            # send that failed on another thread (python-can's select on a closed socket's
            # descriptor -1 raises ValueError). That send reported the failure already.
            if not self._closed:
                self._fail(f'receive failed: {error}', bus)
            return None
        if message is None and self._channel and interface_is_up(self._channel) is False:
            self._fail(f'interface {self._channel} is down', bus)
        return message

    def send(self, message: can.Message) -> bool:
        """Send one frame; False (and the link marked down if it broke) when it did not go."""
        with self._lock:
            bus = self._bus
        if bus is None:
            return False
        try:
            bus.send(message, timeout=0.01)
        except can.CanOperationError as error:
            # The tx queue full (bus-off, no ack; ENOBUFS, or python-can's "Transmit buffer
            # full" once the send timeout passed): a lost frame, not a dead link to reopen.
            if _queue_full(error):
                return False
            self._fail(f'send failed: {error}', bus)
            return False
        except (can.CanError, OSError, ValueError) as error:
            # ValueError: the bus thread's failed receive shut the bus under this send.
            self._fail(f'send failed: {error}', bus)
            return False
        return True

    def close(self) -> None:
        """Shut the bus down; recv and send become no-ops."""
        self._closed = True
        self.up = False
        with self._lock:
            bus, self._bus = self._bus, None
        if bus is not None:
            bus.shutdown()
