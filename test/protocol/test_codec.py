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

"""Round trips through config/azimut3.dbc and every kind of bad frame."""

import math
from pathlib import Path

from azimut_force_guide.errors import CodecError
from azimut_force_guide.protocol.codec import AzimutCodec, DecodeError, default_dbc_path
from azimut_force_guide.protocol.messages import (
    Estop,
    HandleWrench,
    IcrCommand,
    RobotStatus,
    SteerState,
    WheelState,
)
from hypothesis import given
from hypothesis import strategies as st
import pytest

Q15 = 1 / 32767


@pytest.fixture(scope='module')
def codec():
    return AzimutCodec()


def test_frame_ids_are_the_protocol_table(codec):
    assert codec.frame_ids == (
        0x001,
        0x100,
        0x110,
        0x111,
        0x112,
        0x113,
        0x120,
        0x121,
        0x122,
        0x123,
        0x130,
        0x140,
    )
    assert codec.frame_id(SteerState, 2) == 0x112
    assert codec.frame_id(IcrCommand) == 0x100


def test_icr_command_bytes_by_hand(codec):
    frame_id, data = codec.encode(IcrCommand(1.0, 0.0, -0.5, 1, True, 7))
    assert frame_id == 0x100
    # icr_x 32767, icr_z 0, ratio round(-16383.5) = -16384, mode 1 | enable bit 7, counter 7
    assert data == bytes.fromhex('FF7F000000C08107')


def test_steer_state_bytes_by_hand(codec):
    data = bytes.fromhex('D2040A00E7FF0305')  # 1.234 N m, 0.001 rad, -0.025 rad/s
    record = codec.decode(0x113, data)
    assert record == SteerState(3, 1.234, 0.001, -0.025, True, True, False, 5)


@given(
    st.floats(-1, 1),
    st.floats(0, 1),
    st.floats(-1, 1),
    st.sampled_from([1, 2, 3]),
    st.booleans(),
    st.integers(0, 255),
)
def test_icr_command_round_trip_within_half_a_step(x, z, p, mode, enable, counter):
    codec = CODEC_FOR_PROPERTIES
    record = IcrCommand(x, z, p, mode, enable, counter)
    fast, reference = _encoded_both_ways(codec, record)
    assert fast == reference != 'refused'
    decoded = codec.decode(*codec.encode(record))
    assert decoded.icr_x == pytest.approx(x, abs=Q15 / 2 + 1e-12)
    assert decoded.icr_z == pytest.approx(z, abs=Q15 / 2 + 1e-12)
    assert decoded.velocity_ratio == pytest.approx(p, abs=Q15 / 2 + 1e-12)
    assert (decoded.mode, decoded.enable, decoded.sample_counter) == (mode, enable, counter)


@pytest.mark.parametrize(
    'record',
    [
        SteerState(0, -32.768, -3.2768, 32.767, False, True, True, 255),
        WheelState(1, -(2**31), -1.5, True, False, 3),
        WheelState(2, 2**31 - 1, 1.47, False, True, 0),
        HandleWrench(-300.25, 12.5, -1.25, 1, 9),
        RobotStatus(1, 3, 4, 25.19, 200),
        Estop(7, 1, True, 12),
    ],
)
def test_round_trip_is_exact_on_the_grid(codec, record):
    assert codec.decode(*codec.encode(record)) == record


@pytest.mark.parametrize(
    'record',
    [
        IcrCommand(1.01, 0.0, 0.0, 1, True, 0),
        IcrCommand(0.0, -0.1, 0.0, 1, True, 0),
        IcrCommand(0.0, 0.5, 1.5, 1, True, 0),
        IcrCommand(0.0, 0.5, 0.5, 0, True, 0),
        IcrCommand(0.0, 0.5, 0.5, 1, True, 256),
        IcrCommand(math.nan, 0.5, 0.5, 1, True, 0),
    ],
)
def test_strict_encode_refuses_out_of_range(codec, record):
    with pytest.raises(CodecError):
        codec.encode(record)


@pytest.mark.parametrize(
    ('frame_id', 'data', 'kwargs', 'reason'),
    [
        (0x555, bytes(8), {}, 'unknown_id'),
        (0x110, bytes(6), {}, 'wrong_dlc'),
        (0x110, bytes(9), {}, 'wrong_dlc'),
        (0x110, bytes(8), {'is_extended_id': True}, 'extended_id'),
        (0x110, b'', {'is_remote_frame': True}, 'remote_frame'),
        (0x100, bytes.fromhex('000000C000008100'), {}, 'out_of_range'),  # icr_z -0.5
    ],
)
def test_bad_frames_have_a_reason(codec, frame_id, data, kwargs, reason):
    with pytest.raises(DecodeError) as error:
        codec.decode(frame_id, data, **kwargs)
    assert error.value.reason == reason


def test_safety_frames_are_never_dropped_for_an_odd_value(codec):
    # An ESTOP with an unknown reason and latched byte 2 is still a latched e-stop; a
    # ROBOT_STATUS with state 7 is still there for the bridge to call it a fault.
    estop = codec.decode(0x001, bytes.fromhex('0709020000000003'))
    assert estop.latched is True and estop.reason == 9
    assert codec.decode(0x140, bytes.fromhex('0007090000000000')).state == 7


def test_the_dbc_drives_the_ids(tmp_path):
    text = (
        default_dbc_path().read_text().replace('BO_ 272 STEER_STATE_0', 'BO_ 1296 STEER_STATE_0')
    )
    dbc = tmp_path / 'lab.dbc'
    dbc.write_text(text)
    codec = AzimutCodec(dbc)
    assert codec.frame_id(SteerState, 0) == 0x510
    assert isinstance(codec.decode(0x510, bytes(8)), SteerState)


def test_missing_or_incomplete_dbc_is_a_clear_error(tmp_path):
    with pytest.raises(CodecError, match='cannot load DBC'):
        AzimutCodec(tmp_path / 'nope.dbc')
    text = default_dbc_path().read_text()
    broken = tmp_path / 'broken.dbc'
    broken.write_text(text.replace('BO_ 320 ROBOT_STATUS', 'BO_ 320 ROBOT_STATE'))
    with pytest.raises(CodecError, match='ROBOT_STATUS'):
        AzimutCodec(broken)


def test_default_dbc_is_the_config_file():
    assert default_dbc_path() == Path(__file__).resolve().parents[2] / 'config' / 'azimut3.dbc'


def _both(codec, frame_id, data):
    """Decode through the fast path and through cantools: (record or reason) for each."""
    message = codec._by_id[frame_id]
    outcomes = []
    for decode in (message.decode, message.decode_with_cantools):
        try:
            outcomes.append(decode(bytes(data)))
        except DecodeError as error:
            outcomes.append(error.reason)
    return outcomes


FIXTURES = Path(__file__).resolve().parents[1] / 'fixtures'


def test_the_fast_decoder_agrees_with_cantools_on_every_frame_of_the_fixtures(codec):
    from azimut_force_guide.protocol.candump import read_candump

    checked = 0
    for log in sorted(FIXTURES.glob('*.log')):
        for frame in read_candump(log):
            if frame.arbitration_id in codec.frame_ids and len(frame.data) == 8:
                fast, reference = _both(codec, frame.arbitration_id, frame.data)
                assert fast == reference, (log.name, frame.line)
                checked += 1
    assert checked > 40_000  # every log, recorded and synthetic: 47,414 frames


@given(st.sampled_from(AzimutCodec().frame_ids), st.binary(min_size=8, max_size=8))
def test_the_fast_decoder_agrees_with_cantools_on_any_payload(frame_id, data):
    fast, reference = _both(CODEC_FOR_PROPERTIES, frame_id, data)
    assert fast == reference
    if not isinstance(fast, str):  # the same record, and floats bit for bit
        assert list(map(repr, vars(fast).values())) == list(map(repr, vars(reference).values()))


CODEC_FOR_PROPERTIES = AzimutCodec()


def _columns_and_records(codec, frames):
    """decode_columns on frames (id, data, extended, remote), and decode frame by frame."""
    import numpy as np

    count = len(frames)
    data = np.zeros((count, 8), dtype=np.uint8)
    for k, (_, payload, _, _) in enumerate(frames):
        data[k, : len(payload)] = np.frombuffer(payload, dtype=np.uint8)
    columns = codec.decode_columns(
        np.array([f[0] for f in frames], dtype=np.int64),
        data,
        np.array([len(f[1]) for f in frames], dtype=np.int64),
        np.array([f[2] for f in frames], dtype=bool),
        np.array([f[3] for f in frames], dtype=bool),
    )
    records, reasons = [], {}
    for frame_id, payload, extended, remote in frames:
        try:
            records.append(codec.decode(frame_id, payload, extended, remote))
        except DecodeError as error:
            records.append(None)
            reasons[error.reason] = reasons.get(error.reason, 0) + 1
    return columns, records, reasons


def _assert_columns_are_the_records(columns, records, reasons):
    from azimut_force_guide.protocol.codec import DecodedColumns

    assert dict(columns.problems) == reasons
    others = 0
    for k, record in enumerate(records):
        if isinstance(record, SteerState):
            assert columns.kind[k] == DecodedColumns.STEER
            assert repr(columns.torque_nm[k].item()) == repr(record.torque_nm)
            assert repr(columns.steer_angle_rad[k].item()) == repr(record.steer_angle_rad)
        elif isinstance(record, WheelState):
            assert columns.kind[k] == DecodedColumns.WHEEL
        else:
            assert columns.kind[k] == DecodedColumns.OTHER
            others += record is not None
            continue
        assert (columns.wheel[k], columns.counter[k]) == (record.wheel, record.counter)
    assert columns.other_records == others


def test_columns_are_the_records_of_every_frame_of_the_fixtures(codec):
    from azimut_force_guide.protocol.candump import read_candump

    frames = [
        (f.arbitration_id, f.data, f.is_extended_id, f.is_remote_frame)
        for log in sorted(FIXTURES.glob('*.log'))
        for f in read_candump(log)
        if not f.is_error_frame and not f.is_fd
    ]
    assert len(frames) > 40_000
    _assert_columns_are_the_records(*_columns_and_records(codec, frames))


@given(
    st.lists(
        st.tuples(
            st.one_of(st.sampled_from(AzimutCodec().frame_ids), st.integers(0, 0x7FF)),
            st.one_of(st.binary(min_size=8, max_size=8), st.binary(max_size=8)),
            st.booleans() | st.just(False),
            st.just(False) | st.booleans(),
        ),
        max_size=40,
    )
)
def test_columns_are_the_records_of_any_frames(frames):
    columns = _columns_and_records(CODEC_FOR_PROPERTIES, frames)
    _assert_columns_are_the_records(*columns)


def _encoded_both_ways(codec, record):
    """Encode through the fast path and through cantools: the bytes, or 'refused', for each."""
    message = codec._by_key[(type(record), getattr(record, 'wheel', None))]
    outcomes = []
    for encode in (message.encode, message.encode_with_cantools):
        try:
            outcomes.append(encode(record))
        except CodecError:
            outcomes.append('refused')
    return outcomes


_ANY_VALUE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-2, 2),
    st.integers(-(2**33), 2**33),
    st.integers(-2, 300),
    st.booleans(),
)
_RECORD_TYPES = (SteerState, WheelState, HandleWrench, RobotStatus, Estop, IcrCommand)


@given(st.sampled_from(_RECORD_TYPES), st.data())
def test_the_fast_encoder_agrees_with_cantools_on_any_record(record_type, data):
    import dataclasses

    values = {}
    for field in dataclasses.fields(record_type):
        values[field.name] = (
            data.draw(st.integers(0, 3)) if field.name == 'wheel' else data.draw(_ANY_VALUE)
        )
    fast, reference = _encoded_both_ways(CODEC_FOR_PROPERTIES, record_type(**values))
    assert fast == reference


def test_the_command_and_the_state_frames_have_a_fast_encoder(codec):
    # Their signals are little-endian integers without value tables. ESTOP and ROBOT_STATUS
    # have value tables and go through cantools (rare frames). A DBC edit that changes this
    # still works, through cantools, and this test says that the fast path is gone.
    fast = {m.message.name for m in codec._by_id.values() if m._packing is not None}
    assert fast == {m.message.name for m in codec._by_id.values()} - {'ESTOP', 'ROBOT_STATUS'}
