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
Encode and decode AZIMUT-3 frames, only through the DBC file.

The DBC (config/azimut3.dbc) is the single description of the wire format: frame ids, scales,
ranges. The code knows message names and signal names, nothing else, so a lab whose firmware
differs edits the DBC.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, field, fields
import math
import os
from pathlib import Path

from azimut_force_guide.core.geometry import NUM_WHEELS
from azimut_force_guide.errors import AzimutError, CodecError
from azimut_force_guide.protocol import generated
from azimut_force_guide.protocol.messages import (
    Estop,
    HandleWrench,
    IcrCommand,
    Record,
    RobotStatus,
    SteerState,
    WheelState,
)
from azimut_force_guide.resources import config_file
import cantools
from cantools.database.conversion import IdentityConversion, LinearConversion
from cantools.database.errors import EncodeError
import numpy as np

__all__ = ['AzimutCodec', 'DecodeError', 'DecodedColumns', 'FRAME_DLC', 'default_dbc_path']

FRAME_DLC = 8
DBC_NAME = 'azimut3.dbc'


class DecodeError(CodecError):
    """
    A frame that is not a valid protocol frame.

    Attributes:
        reason: A short machine-readable reason: 'unknown_id', 'extended_id', 'remote_frame',
            'wrong_dlc', 'out_of_range', 'undecodable'.

    """

    def __init__(self, reason: str, message: str) -> None:
        self.reason = reason
        super().__init__(message)


@dataclass
class DecodedColumns:
    """
    The STEER_STATE and WHEEL_STATE frames among n frames, decoded, one row per frame.

    Attributes:
        kind: STEER, WHEEL, or OTHER for any other frame (valid or not), shape (n,).
        wheel: Wheel index of the steer and wheel rows, shape (n,).
        counter: Sample counter of the steer and wheel rows, shape (n,).
        torque_nm: DEA torque of the steer rows, N m, shape (n,).
        steer_angle_rad: Steer angle of the steer rows, rad, shape (n,).
        other_records: Valid protocol frames of the other types.
        problems: Invalid frames by DecodeError reason.

    """

    OTHER = 0
    STEER = 1
    WHEEL = 2

    kind: np.ndarray
    wheel: np.ndarray
    counter: np.ndarray
    torque_nm: np.ndarray
    steer_angle_rad: np.ndarray
    other_records: int = 0
    problems: collections.Counter = field(default_factory=collections.Counter)

    def put(self, row: int, record: Record) -> None:
        """Enter one record decoded on its own (a frame the columns' fast path left out)."""
        if isinstance(record, SteerState):
            self.kind[row] = self.STEER
            self.torque_nm[row] = record.torque_nm
            self.steer_angle_rad[row] = record.steer_angle_rad
        elif isinstance(record, WheelState):
            self.kind[row] = self.WHEEL
        else:
            self.other_records += 1
            return
        self.wheel[row] = record.wheel
        self.counter[row] = record.counter


def default_dbc_path() -> Path:
    """
    Find the package's config/azimut3.dbc (source tree, pip or colcon install).

    Raises:
        CodecError: When no DBC is found.

    """
    try:
        return config_file(DBC_NAME)
    except AzimutError as error:
        raise CodecError(str(error)) from None


@dataclass(frozen=True)
class _Binding:
    """How one record type maps onto one DBC message: field name -> signal name."""

    record_type: type
    message_name: str
    signals: tuple[tuple[str, str], ...]
    wheel: int | None = None
    # Safety frames are never dropped for a value outside the DBC's range: an ESTOP with an
    # odd reason byte is still an e-stop, a ROBOT_STATUS with an odd state is still a fault.
    check_ranges: bool = True


def _bindings() -> list[_Binding]:
    steer = (
        ('torque_nm', 'dea_torque'),
        ('steer_angle_rad', 'steer_angle'),
        ('steer_rate_rad_s', 'steer_rate'),
        ('enabled', 'enabled'),
        ('fault', 'fault'),
        ('at_limit', 'at_limit'),
        ('counter', 'counter'),
    )
    wheel = (
        ('encoder_counts', 'encoder'),
        ('wheel_speed_m_s', 'wheel_speed'),
        ('enabled', 'enabled'),
        ('fault', 'fault'),
        ('counter', 'counter'),
    )
    bindings = [
        _Binding(
            Estop,
            'ESTOP',
            (
                ('source_node_id', 'source_node_id'),
                ('reason', 'reason'),
                ('latched', 'latched'),
                ('counter', 'counter'),
            ),
            check_ranges=False,
        ),
        _Binding(
            IcrCommand,
            'ICR_COMMAND',
            (
                ('icr_x', 'icr_x'),
                ('icr_z', 'icr_z'),
                ('velocity_ratio', 'velocity_ratio'),
                ('mode', 'mode'),
                ('enable', 'enable'),
                ('sample_counter', 'sample_counter'),
            ),
        ),
        _Binding(
            HandleWrench,
            'HANDLE_WRENCH',
            (
                ('force_x_n', 'force_x'),
                ('force_y_n', 'force_y'),
                ('torque_z_nm', 'torque_z'),
                ('status', 'status'),
                ('counter', 'counter'),
            ),
        ),
        _Binding(
            RobotStatus,
            'ROBOT_STATUS',
            (
                ('mode', 'mode'),
                ('state', 'state'),
                ('fault_code', 'fault_code'),
                ('battery_voltage_v', 'battery_voltage'),
                ('counter', 'counter'),
            ),
            check_ranges=False,
        ),
    ]
    for i in range(NUM_WHEELS):
        bindings.append(_Binding(SteerState, f'STEER_STATE_{i}', steer, wheel=i))
        bindings.append(_Binding(WheelState, f'WHEEL_STATE_{i}', wheel, wheel=i))
    return bindings


def _fast_signals(message, binding, by_name, bool_fields, int_fields) -> list[tuple] | None:
    """
    Derive a decoder of one message from the DBC, at load time.

    Per field: (name, start bit, mask, sign bit, scale, offset, lowest and highest accepted
    value, type). None where cantools must decode: big-endian, floating-point or multiplexed
    signals.
    """
    if message.is_multiplexed():
        return None
    fast = []
    for field_name, signal_name in binding.signals:
        signal = by_name[signal_name]
        if signal.byte_order != 'little_endian' or signal.is_float:
            return None
        mask = (1 << signal.length) - 1
        sign = 1 << (signal.length - 1) if signal.is_signed else 0
        tolerance = abs(signal.scale) / 2.0
        low = None if signal.minimum is None else signal.minimum - tolerance
        high = None if signal.maximum is None else signal.maximum + tolerance
        kind = bool if field_name in bool_fields else int if field_name in int_fields else float
        fast.append(
            (field_name, signal.start, mask, sign, signal.scale, signal.offset, low, high, kind)
        )
    return fast


def _rounding(conversion):
    """
    Say how the written-out encoder converts a value as cantools does.

    Returns:
        (offset, scale) for ``round((value - offset) / scale)``, None for ``round(value)``,
        else cantools' own function (called per value).

    """
    kind = type(conversion)
    if kind is LinearConversion and not conversion.is_float:
        return (conversion.offset, conversion.scale)
    if kind is IdentityConversion and not conversion.is_float:
        return None  # round(value) itself
    return conversion.numeric_scaled_to_raw


def _fast_packing(message, binding, by_name) -> list[tuple] | None:
    """
    Derive an encoder of one message from the DBC, at load time.

    Per field: (name, start bit, mask, lowest and highest raw value, lowest and highest
    accepted value, the scaled-to-raw conversion: (offset, scale) where cantools computes
    ``round((value - offset) / scale)``, else cantools' own function). None where cantools
    must encode: big-endian, floating-point or multiplexed signals, and signals with value
    tables.
    """
    if message.is_multiplexed():
        return None
    packing = []
    for field_name, signal_name in binding.signals:
        signal = by_name[signal_name]
        if signal.byte_order != 'little_endian' or signal.is_float or signal.conversion.choices:
            return None
        mask = (1 << signal.length) - 1
        raw_low, raw_high = (-(mask + 1) // 2, mask // 2) if signal.is_signed else (0, mask)
        # cantools' strict check: the DBC's range widened by a millionth of a step.
        tolerance = abs(signal.conversion.scale) * 1e-6
        low = -math.inf if signal.minimum is None else signal.minimum - tolerance
        high = math.inf if signal.maximum is None else signal.maximum + tolerance
        to_raw = _rounding(signal.conversion)
        packing.append((field_name, signal.start, mask, raw_low, raw_high, low, high, to_raw))
    return packing


class _MessageCodec:
    """One DBC message bound to one record type, with its field conversions precomputed."""

    def __init__(self, binding: _Binding, message: cantools.database.Message) -> None:
        self.binding = binding
        self.message = message
        self.frame_id = message.frame_id
        self._bool_fields = {
            f.name for f in fields(binding.record_type) if f.type in ('bool', bool)
        }
        self._int_fields = {f.name for f in fields(binding.record_type) if f.type in ('int', int)}
        by_name = {signal.name: signal for signal in message.signals}
        missing = [s for _, s in binding.signals if s not in by_name]
        if missing:
            raise CodecError(f'DBC message {message.name} lacks signals {missing}')
        # (field, signal, minimum, maximum, half a scale step of tolerance)
        self._ranges = [
            (
                field_name,
                signal_name,
                by_name[signal_name].minimum,
                by_name[signal_name].maximum,
                abs(by_name[signal_name].scale) / 2.0,
            )
            for field_name, signal_name in binding.signals
        ]
        self._fast = _fast_signals(message, binding, by_name, self._bool_fields, self._int_fields)
        self._packing = _fast_packing(message, binding, by_name)
        # decode(data) and encode(record): written out from those tables (see generated.py),
        # else cantools. Out of range, both fall back to cantools, which raises in its words.
        self.decode = self.decode_with_cantools
        if self._fast is not None:
            self.decode = generated.decoder(
                binding.record_type,
                self._fast,
                binding.wheel,
                binding.check_ranges,
                self.decode_with_cantools,
            )
        self.encode = self.encode_with_cantools
        if self._packing is not None:
            self.encode = generated.encoder(
                self._packing, message.length, self.encode_with_cantools
            )

    def decode_words(self, words: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray] | None:
        """
        Decode n frames given as little-endian 64-bit words: :meth:`decode`'s fast path.

        Returns:
            The value of each field (shape (n,)) and which rows are outside the DBC's range
            (for :meth:`decode` to say why); None where cantools must decode.

        """
        if self._fast is None:
            return None
        values = {}
        bad = np.zeros(len(words), dtype=bool)
        for field_name, start, mask, sign, scale, offset, low, high, _ in self._fast:
            raw = ((words >> np.uint64(start)) & np.uint64(mask)).astype(np.int64)
            if sign:
                raw = np.where(raw & sign, raw - (mask + 1), raw)
            value = raw * scale + offset  # the same two roundings as decode()
            if self.binding.check_ranges:
                if low is not None:
                    bad |= value < low
                if high is not None:
                    bad |= value > high
            values[field_name] = value
        return values, bad

    def decode_with_cantools(self, data: bytes) -> Record:
        """Decode 8 bytes through cantools (the reference the fast path is tested against)."""
        try:
            values = self.message.decode(data, decode_choices=False, scaling=True)
        except (cantools.database.errors.DecodeError, ValueError) as error:
            raise DecodeError('undecodable', f'{self.message.name}: {error}') from error
        kwargs = {}
        if self.binding.wheel is not None:
            kwargs['wheel'] = self.binding.wheel
        for field_name, signal_name, minimum, maximum, tolerance in self._ranges:
            value = values[signal_name]
            if self.binding.check_ranges and (
                (minimum is not None and value < minimum - tolerance)
                or (maximum is not None and value > maximum + tolerance)
            ):
                raise DecodeError(
                    'out_of_range',
                    f'{self.message.name}.{signal_name} = {value} outside [{minimum}, {maximum}]',
                )
            if field_name in self._bool_fields:
                value = bool(value)
            elif field_name in self._int_fields:
                value = int(value)
            else:
                value = float(value)
            kwargs[field_name] = value
        return self.binding.record_type(**kwargs)

    def encode_with_cantools(self, record: Record) -> bytes:
        """Encode a record through cantools (the reference the fast path is tested against)."""
        values = {}
        for field_name, signal_name in self.binding.signals:
            value = getattr(record, field_name)
            values[signal_name] = int(value) if isinstance(value, bool) else value
        try:
            return bytes(self.message.encode(values, strict=True, scaling=True))
        except (EncodeError, ValueError, KeyError, OverflowError) as error:
            # OverflowError: cantools rounds a value too large for any integer (its range
            # check comes after that rounding).
            raise CodecError(f'cannot encode {self.message.name}: {error}') from error


class AzimutCodec:
    """
    Decode and encode every frame of the protocol through one DBC.

    Attributes:
        dbc_path: The DBC in use.

    """

    def __init__(self, dbc_path: str | os.PathLike | None = None) -> None:
        """
        Load the DBC.

        Args:
            dbc_path: A DBC file; None for the package's config/azimut3.dbc.

        Raises:
            CodecError: The file is missing, unreadable, not a DBC, or lacks a message or signal
                the protocol needs.

        """
        self.dbc_path = Path(dbc_path) if dbc_path is not None else default_dbc_path()
        try:
            database = cantools.database.load_file(str(self.dbc_path), database_format='dbc')
        except (OSError, cantools.database.UnsupportedDatabaseFormatError) as error:
            raise CodecError(f'cannot load DBC {self.dbc_path}: {error}') from error
        self._by_id: dict[int, _MessageCodec] = {}
        self._by_key: dict[tuple[type, int | None], _MessageCodec] = {}
        for binding in _bindings():
            try:
                message = database.get_message_by_name(binding.message_name)
            except KeyError:
                raise CodecError(
                    f'DBC {self.dbc_path} has no message {binding.message_name}'
                ) from None
            codec = _MessageCodec(binding, message)
            if message.is_extended_frame:
                raise CodecError(f'{binding.message_name}: the protocol uses 11-bit ids only')
            self._by_id[message.frame_id] = codec
            self._by_key[(binding.record_type, binding.wheel)] = codec

    @property
    def frame_ids(self) -> tuple[int, ...]:
        """Every frame id of the protocol, sorted (for kernel receive filters)."""
        return tuple(sorted(self._by_id))

    def frame_id(self, record_type: type, wheel: int | None = None) -> int:
        """Give the id of a record type's frame (wheel index for per-wheel frames)."""
        return self._by_key[(record_type, wheel)].frame_id

    def decode(
        self,
        arbitration_id: int,
        data: bytes,
        is_extended_id: bool = False,
        is_remote_frame: bool = False,
    ) -> Record:
        """
        Decode one frame into its record.

        Raises:
            DecodeError: With a reason for anything that is not a valid protocol frame.

        """
        if is_extended_id:
            raise DecodeError('extended_id', f'extended id 0x{arbitration_id:08X} is not ours')
        codec = self._by_id.get(arbitration_id)
        if codec is None:
            raise DecodeError('unknown_id', f'unknown id 0x{arbitration_id:03X}')
        if is_remote_frame:
            raise DecodeError('remote_frame', f'remote frame on 0x{arbitration_id:03X}')
        if len(data) != FRAME_DLC:
            raise DecodeError(
                'wrong_dlc',
                f'{codec.message.name}: DLC {len(data)}, expected {FRAME_DLC}',
            )
        return codec.decode(bytes(data))

    def decode_columns(
        self,
        arbitration_id: np.ndarray,
        data: np.ndarray,
        dlc: np.ndarray,
        is_extended_id: np.ndarray,
        is_remote_frame: np.ndarray,
    ) -> DecodedColumns:
        """
        Decode n frames at once (the offline replay): the same records as :meth:`decode`.

        Well-formed frames of a fast message are decoded as columns; every other frame goes
        through :meth:`decode` on its own, which says why it is not valid.

        Args:
            arbitration_id: Ids, shape (n,).
            data: Payloads, zero-padded to 8 bytes, shape (n, 8).
            dlc: Payload lengths, shape (n,).
            is_extended_id: 29-bit ids, shape (n,).
            is_remote_frame: Remote frames, shape (n,).

        """
        count = len(arbitration_id)
        columns = DecodedColumns(
            np.zeros(count, dtype=np.int8),
            np.zeros(count, dtype=np.int64),
            np.zeros(count, dtype=np.int64),
            np.zeros(count),
            np.zeros(count),
        )
        data = np.ascontiguousarray(data, dtype=np.uint8).reshape(count, FRAME_DLC)
        words = data.view('<u8').ravel()
        candidate = ~np.asarray(is_extended_id) & ~np.asarray(is_remote_frame)
        candidate &= np.asarray(dlc) == FRAME_DLC
        one_by_one = [np.flatnonzero(~candidate | ~np.isin(arbitration_id, self.frame_ids))]
        for frame_id, codec in self._by_id.items():
            rows = np.flatnonzero(candidate & (arbitration_id == frame_id))
            decoded = codec.decode_words(words[rows]) if len(rows) else None
            if decoded is None:
                one_by_one.append(rows)
                continue
            values, bad = decoded
            one_by_one.append(rows[bad])
            good = rows[~bad]
            record_type = codec.binding.record_type
            if record_type is SteerState:
                columns.kind[good] = DecodedColumns.STEER
                columns.torque_nm[good] = values['torque_nm'][~bad]
                columns.steer_angle_rad[good] = values['steer_angle_rad'][~bad]
            elif record_type is WheelState:
                columns.kind[good] = DecodedColumns.WHEEL
            else:
                columns.other_records += len(good)
                continue
            columns.wheel[good] = codec.binding.wheel
            columns.counter[good] = values['counter'][~bad]
        for row in np.concatenate(one_by_one).tolist():
            try:
                record = self.decode(
                    int(arbitration_id[row]),
                    bytes(data[row, : int(dlc[row])]),
                    bool(is_extended_id[row]),
                    bool(is_remote_frame[row]),
                )
            except DecodeError as error:
                columns.problems[error.reason] += 1
                continue
            columns.put(row, record)
        return columns

    def encode(self, record: Record) -> tuple[int, bytes]:
        """
        Encode a record, strictly: a value outside the DBC's range is an error.

        Returns:
            (arbitration id, 8 data bytes).

        Raises:
            CodecError: A value is out of range or of the wrong kind.

        """
        wheel = getattr(record, 'wheel', None)
        codec = self._by_key.get((type(record), wheel))
        if codec is None:
            raise CodecError(f'no frame for {type(record).__name__} wheel={wheel}')
        return codec.frame_id, codec.encode(record)
