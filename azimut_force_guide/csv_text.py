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
Tables of floats as CSV text, every value its repr (it reads back as the same double).

Formatting is most of an offline replay's cost, so the tables may be formatted by a second
process, which writes the text straight to the output file while the first computes the next
table: ``python3 -m azimut_force_guide.csv_text FD`` reads tables on its standard input (two
little-endian uint32, columns and byte count, then the doubles) and writes their lines to the
file descriptor FD, in order, until end of input. It imports nothing but the standard library.
"""

from __future__ import annotations

from collections.abc import Iterable
import os
import struct
import subprocess
import sys
from typing import TextIO

from azimut_force_guide.errors import AzimutError, OutputClosedError

__all__ = ['format_table', 'write_tables']

_HEADER = struct.Struct('<II')


def format_table(columns: int, values: bytes) -> str:
    """
    Format a table of doubles as CSV lines.

    Args:
        columns: Values per row.
        values: The table's doubles, row after row, in native byte order.

    Returns:
        One line per row, each ending with a newline.

    """
    numbers = memoryview(values).cast('d')
    # One formatting call per table: '%r' of a float is its repr.
    line = ','.join(['%r'] * columns) + '\n'
    return (line * (len(numbers) // columns)) % tuple(numbers.tolist())


def _usable_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _descriptor(out: TextIO) -> int | None:
    try:
        return out.fileno()
    except (AttributeError, OSError, ValueError):  # io.StringIO and the like
        return None


def write_tables(tables: Iterable, out: TextIO, in_worker: bool = False) -> int:
    """
    Write tables (2-D float arrays with the same columns) to a text stream, in order.

    Args:
        tables: Arrays of shape (rows, columns) (anything with ``shape`` and ``tobytes()``).
        out: Where the lines go.
        in_worker: Format in a second process when there is a second CPU and ``out`` is a
            file: that process writes to the file itself.

    Returns:
        The number of rows written.

    Raises:
        OutputClosedError: The reader of ``out`` went away (a closed pipe).
        AzimutError: The second process failed: the output is incomplete.

    """
    try:
        return _write_tables(tables, out, in_worker)
    except BrokenPipeError as error:
        raise OutputClosedError('the output was closed by its reader') from error


def _write_tables(tables: Iterable, out: TextIO, in_worker: bool) -> int:
    descriptor = _descriptor(out) if in_worker and _usable_cpus() > 1 else None
    rows = 0
    if descriptor is None or not sys.executable:
        for table in tables:
            out.write(format_table(table.shape[1], table.tobytes()))
            rows += len(table)
        out.flush()  # here, not at exit: a closed pipe is then an error of this call
        return rows
    out.flush()  # what is written so far comes first
    worker = subprocess.Popen(
        [sys.executable, '-m', 'azimut_force_guide.csv_text', str(descriptor)],
        stdin=subprocess.PIPE,
        pass_fds=(descriptor,),
    )
    try:
        for table in tables:
            values = table.tobytes()
            # A full pipe blocks here: the worker sets the pace, memory stays one table.
            worker.stdin.write(_HEADER.pack(table.shape[1], len(values)) + values)
            rows += len(table)
    except BrokenPipeError:
        pass  # the worker is gone: its exit code says why, below
    finally:
        try:
            worker.stdin.close()
        except BrokenPipeError:
            pass
        code = worker.wait()
    if code == OutputClosedError.exit_code:
        raise OutputClosedError('the output was closed by its reader')
    if code != 0:
        raise AzimutError(f'the CSV formatting process failed (exit code {code}): incomplete')
    return rows


def _serve(descriptor: int) -> int:
    """Format the tables of standard input onto a file descriptor (the worker's loop)."""
    source = sys.stdin.buffer
    while True:
        header = source.read(_HEADER.size)
        if not header:
            return 0
        columns, size = _HEADER.unpack(header)
        text = memoryview(format_table(columns, source.read(size)).encode('ascii'))
        try:
            while text:
                text = text[os.write(descriptor, text):]
        except BrokenPipeError:
            return OutputClosedError.exit_code  # its reader has all it wanted: nothing to say
        except OSError as error:  # a full disk: one line, and the exit code
            print(f'csv_text: cannot write: {error.strerror or error}', file=sys.stderr)
            return 1


if __name__ == '__main__':
    sys.exit(_serve(int(sys.argv[1])))
