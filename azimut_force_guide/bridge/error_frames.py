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

"""Decode SocketCAN error frames (linux/can/error.h) into a bus state and readable causes."""

from __future__ import annotations

from dataclasses import dataclass
import enum

__all__ = ['BusState', 'ErrorFrameInfo', 'decode_error_frame']

# Error classes in the id of an error frame.
_CLASSES = (
    (0x001, 'tx_timeout'),
    (0x002, 'lost_arbitration'),
    (0x004, 'controller'),
    (0x008, 'protocol_violation'),
    (0x010, 'transceiver'),
    (0x020, 'no_ack'),
    (0x040, 'bus_off'),
    (0x080, 'bus_error'),
    (0x100, 'restarted'),
)
# data[1] when the class has the controller bit.
_CONTROLLER = (
    (0x01, 'rx_overflow'),
    (0x02, 'tx_overflow'),
    (0x04, 'rx_warning'),
    (0x08, 'tx_warning'),
    (0x10, 'rx_passive'),
    (0x20, 'tx_passive'),
    (0x40, 'back_to_active'),
)


class BusState(enum.Enum):
    """Controller state as the error frames tell it, plus DOWN for an interface that is down."""

    ACTIVE = 'active'
    WARNING = 'warning'
    PASSIVE = 'error-passive'
    BUS_OFF = 'bus-off'
    DOWN = 'down'


@dataclass(frozen=True)
class ErrorFrameInfo:
    """
    What one error frame says.

    Attributes:
        causes: Names of every class and controller flag set.
        state: The state it moves the controller to, or None if it says nothing about it.

    """

    causes: tuple[str, ...]
    state: BusState | None


def decode_error_frame(error_class: int, data: bytes) -> ErrorFrameInfo:
    """
    Decode an error frame.

    Args:
        error_class: The frame's id without CAN_ERR_FLAG.
        data: Its payload (8 bytes; shorter is tolerated).

    Returns:
        The causes and, when the frame implies one, the new bus state.

    """
    causes = [name for bit, name in _CLASSES if error_class & bit]
    controller = data[1] if len(data) > 1 and error_class & 0x004 else 0
    causes += [name for bit, name in _CONTROLLER if controller & bit]
    state = None
    if error_class & 0x040:
        state = BusState.BUS_OFF
    elif controller & 0x30:
        state = BusState.PASSIVE
    elif controller & 0x0C:
        state = BusState.WARNING
    elif controller & 0x40 or error_class & 0x100:
        state = BusState.ACTIVE
    return ErrorFrameInfo(tuple(causes), state)
