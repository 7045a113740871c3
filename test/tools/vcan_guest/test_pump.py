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

"""The output pump: the end-of-output marker is stripped and acknowledged, wherever it is cut."""

import os

import pytest

from .loader import load

pump = load('pump')

MARKER = b'\0vcan-guest-eof-0123456789abcdef\0'


@pytest.fixture
def pipes():
    """(fifo read end, fifo write end, dest read end, dest write end); all closed after."""
    fifo_r, fifo_w = os.pipe()
    dest_r, dest_w = os.pipe()
    os.set_blocking(fifo_r, False)
    os.set_blocking(dest_r, False)
    fds = [fifo_r, fifo_w, dest_r, dest_w]
    yield fds
    for fd in fds:
        try:
            os.close(fd)
        except OSError:
            pass


def make(pipes, tmp_path):
    return pump.Pump(pipes[0], pipes[3], MARKER, str(tmp_path / 'eof.stdout'))


def drained(fd):
    out = b''
    while True:
        try:
            chunk = os.read(fd, 65536)
        except BlockingIOError:
            return out
        if not chunk:
            return out
        out += chunk


@pytest.mark.parametrize('cut', range(len(MARKER) + 1))
def test_marker_stripped_and_acknowledged_wherever_it_is_cut(pipes, tmp_path, cut):
    p = make(pipes, tmp_path)
    p._feed(b'last line\n' + MARKER[:cut])
    assert not (tmp_path / 'eof.stdout').exists() or cut == len(MARKER)
    p._feed(MARKER[cut:])
    assert (tmp_path / 'eof.stdout').exists()
    p._write(p.pending)
    assert drained(pipes[2]) == b'last line\n'


def test_a_marker_prefix_that_is_no_marker_is_passed_on(pipes, tmp_path):
    p = make(pipes, tmp_path)
    p._feed(b'a\0')  # NUL could start the marker: held back
    assert drained(pipes[2]) == b'a'
    p._feed(b'b\0vcan')
    p._feed(b'-other\n')
    assert drained(pipes[2]) == b'\0b\0vcan-other\n'
    assert not (tmp_path / 'eof.stdout').exists()


def test_run_copies_until_stopped_and_drained(pipes, tmp_path):
    p = make(pipes, tmp_path)
    data = bytes(range(256)) * 100 + MARKER
    os.write(pipes[1], data[:30000])
    os.write(pipes[1], data[30000:])
    p.stop.set()
    p.run()  # in this thread: returns once the FIFO is empty and stop is set
    assert drained(pipes[2]) == bytes(range(256)) * 100
    assert (tmp_path / 'eof.stdout').exists()


def test_output_nobody_reads_is_discarded_not_blocking(pipes, tmp_path):
    os.close(pipes[2])  # the caller's stdout went away (e.g. `| head`)
    p = make(pipes, tmp_path)
    p._feed(b'lost\n')
    assert p.discard
    os.write(pipes[1], b'more\n' + MARKER)
    p.stop.set()
    p.run()
    assert (tmp_path / 'eof.stdout').exists()  # the handshake still happens
