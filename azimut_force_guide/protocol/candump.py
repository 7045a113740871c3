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
Read and write candump log files (``candump -l`` format).

One frame per line: ``(1436509053.850870) vcan0 123#DEADBEEF``. Identifiers of 3 hex digits are
standard, of 8 extended (bit 29 set marks a kernel error frame); ``123#R`` is a remote frame;
``123##<flags><data>`` a CAN FD frame. A trailing direction flag (`` R`` / `` T``, candump -x)
is accepted.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
import os
import re

from azimut_force_guide.errors import CanLogError

__all__ = [
    'CAN_ERR_FLAG',
    'LogFrame',
    'as_can_message',
    'format_frame',
    'read_candump',
    'write_candump',
]

CAN_ERR_FLAG = 0x20000000
_CAN_EFF_MASK = 0x1FFFFFFF

_LINE = re.compile(
    r'^\((?P<ts>\d+(?:\.\d+)?)\)\s+(?P<channel>\S+)\s+'
    r'(?P<id>[0-9A-Fa-f]{3}|[0-9A-Fa-f]{8})#(?P<payload>\S*)(?:\s+[RT])?\s*$'
)
_HEX = re.compile(r'^(?:[0-9A-Fa-f]{2})*$')


@dataclass(frozen=True)
class LogFrame:
    """
    One frame of a candump log.

    Attributes:
        timestamp_s: The log's timestamp, s.
        channel: Interface name as logged.
        arbitration_id: 11- or 29-bit id (error flag removed).
        data: Payload bytes.
        is_extended_id: 29-bit id.
        is_error_frame: Kernel error frame (id has CAN_ERR_FLAG).
        is_remote_frame: Remote transmission request.
        is_fd: CAN FD frame.
        line: 1-based line number in the file (0 when not read from a file).

    """

    timestamp_s: float
    channel: str
    arbitration_id: int
    data: bytes
    is_extended_id: bool = False
    is_error_frame: bool = False
    is_remote_frame: bool = False
    is_fd: bool = False
    line: int = 0


def as_can_message(frame: LogFrame, timestamp_s: float | None = None):
    """
    Make the frame a python-can Message (what a bus would deliver), at its log time or another.

    Args:
        frame: A log frame.
        timestamp_s: Timestamp to give it (default: the log's).

    """
    import can  # only here: reading and writing logs needs no python-can

    return can.Message(
        timestamp=frame.timestamp_s if timestamp_s is None else timestamp_s,
        arbitration_id=frame.arbitration_id,
        data=frame.data,
        is_extended_id=frame.is_extended_id,
        is_error_frame=frame.is_error_frame,
        is_remote_frame=frame.is_remote_frame,
        channel=frame.channel,
    )


def _parse(text: str, path: str, line_no: int) -> LogFrame:
    match = _LINE.match(text)
    if match is None:
        shown = text if len(text) <= 60 else text[:57] + '...'
        raise CanLogError(path, f'not a candump -l frame: {shown!r}', line_no)
    raw_id = int(match['id'], 16)
    extended = len(match['id']) == 8
    if not extended and raw_id > 0x7FF:
        raise CanLogError(path, f'standard id {match["id"]} is above 0x7FF', line_no)
    error = extended and bool(raw_id & CAN_ERR_FLAG)
    payload = match['payload']
    remote = fd = False
    if payload.startswith('#'):
        fd = True
        if len(payload) < 2 or payload[1] not in '0123456789ABCDEFabcdef':
            raise CanLogError(path, 'CAN FD frame without a flags digit', line_no)
        payload = payload[2:]
    elif payload[:1] in ('R', 'r'):
        remote = True
        payload = ''
    if not _HEX.match(payload):
        raise CanLogError(
            path, f'payload {payload!r} is not an even number of hex digits', line_no
        )
    data = bytes.fromhex(payload)
    if len(data) > (64 if fd else 8):
        raise CanLogError(path, f'payload of {len(data)} bytes is too long', line_no)
    return LogFrame(
        timestamp_s=float(match['ts']),
        channel=match['channel'],
        arbitration_id=raw_id & (_CAN_EFF_MASK if extended else 0x7FF),
        data=data,
        is_extended_id=extended and not error,
        is_error_frame=error,
        is_remote_frame=remote,
        is_fd=fd,
        line=line_no,
    )


def read_candump(path: str | os.PathLike) -> Iterator[LogFrame]:
    """
    Yield the frames of a candump log in file order.

    Blank lines are skipped; anything else that is not a frame is an error.

    Raises:
        CanLogError: The file cannot be read, or a line is not a candump frame (with its number).

    """
    name = os.fspath(path)
    try:
        handle = open(name, encoding='ascii', errors='strict', newline='')
    except OSError as error:
        raise CanLogError(name, f'cannot open: {error.strerror or error}') from error
    with handle:
        line_no = 0
        try:
            for line_no, text in enumerate(handle, start=1):
                text = text.strip()
                if text:
                    yield _parse(text, name, line_no)
        except UnicodeDecodeError as error:
            raise CanLogError(
                name, f'not a text candump log ({error.reason})', line_no + 1
            ) from error
        except OSError as error:
            raise CanLogError(
                name, f'read failed: {error.strerror or error}', line_no + 1
            ) from error


def format_frame(
    timestamp_s: float,
    channel: str,
    arbitration_id: int,
    data: bytes,
    is_extended_id: bool = False,
    is_error_frame: bool = False,
) -> str:
    """Format one frame as a candump -l line (no newline)."""
    if is_error_frame:
        ident = f'{(arbitration_id & _CAN_EFF_MASK) | CAN_ERR_FLAG:08X}'
    elif is_extended_id:
        ident = f'{arbitration_id:08X}'
    else:
        ident = f'{arbitration_id:03X}'
    return f'({timestamp_s:.6f}) {channel} {ident}#{bytes(data).hex().upper()}'


def write_candump(path: str | os.PathLike, lines: Iterable[str]) -> None:
    """Write formatted candump lines to a file, one per line."""
    with open(path, 'w', encoding='ascii') as handle:
        for line in lines:
            handle.write(line + '\n')
