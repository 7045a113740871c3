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

from azimut_force_guide.errors import CanLogError
from azimut_force_guide.protocol.candump import format_frame, read_candump
import pytest


def write(tmp_path, text):
    path = tmp_path / 'log.log'
    path.write_text(text)
    return path


def test_reads_standard_extended_error_remote_and_fd(tmp_path):
    path = write(
        tmp_path,
        '(1436509053.850870) vcan0 123#DEADBEEF\n'
        '\n'
        '(1436509053.850871) can1 18FF0001#0102\n'
        '(1436509053.850872) can0 20000004#0000000000000000\n'
        '(1436509053.850873) can0 110#R\n'
        '(1436509053.850874) can0 110##1AABB\n'
        '(1436509053.850875) can0 111#0011 R\n',
    )
    frames = list(read_candump(path))
    assert [f.line for f in frames] == [1, 3, 4, 5, 6, 7]
    first, extended, error, remote, fd, flagged = frames
    assert (first.arbitration_id, first.data, first.channel) == (
        0x123,
        b'\xde\xad\xbe\xef',
        'vcan0',
    )
    assert first.timestamp_s == pytest.approx(1436509053.850870)
    assert extended.is_extended_id and extended.arbitration_id == 0x18FF0001
    assert error.is_error_frame and not error.is_extended_id and error.arbitration_id == 4
    assert remote.is_remote_frame and remote.data == b''
    assert fd.is_fd and fd.data == b'\xaa\xbb'
    assert flagged.data == b'\x00\x11'


@pytest.mark.parametrize(
    'bad',
    [
        'hello world',
        '(1.0) can0 123#ABC',
        '(1.0) can0 12#AB',
        '(abc) can0 123#AB',
        '(1.0) can0 123#001122334455667788',
        '1.0 can0 123#00',
        '(1.0) can0 910#0011223344556677',
    ],
)
def test_a_line_that_is_not_a_frame_names_file_and_line(tmp_path, bad):
    path = write(tmp_path, '(1.0) can0 123#00\n' + bad + '\n')
    with pytest.raises(CanLogError) as error:
        list(read_candump(path))
    assert error.value.line == 2
    assert str(error.value).startswith(f'{path}:2: ')


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(CanLogError, match='cannot open'):
        list(read_candump(tmp_path / 'missing.log'))
    path = tmp_path / 'binary.log'
    path.write_bytes(b'\x89PNG\r\n\x1a\n\x00\x00')
    with pytest.raises(CanLogError, match='not a'):
        list(read_candump(path))


def test_format_round_trips(tmp_path):
    lines = [
        format_frame(12.5, 'vcan0', 0x110, b'\x01\x02'),
        format_frame(12.6, 'vcan0', 0x18FF0001, b'', is_extended_id=True),
        format_frame(12.7, 'vcan0', 0x004, bytes(8), is_error_frame=True),
    ]
    assert lines[0] == '(12.500000) vcan0 110#0102'
    frames = list(read_candump(write(tmp_path, '\n'.join(lines) + '\n')))
    assert [(f.arbitration_id, f.is_extended_id, f.is_error_frame) for f in frames] == [
        (0x110, False, False),
        (0x18FF0001, True, False),
        (0x004, False, True),
    ]
