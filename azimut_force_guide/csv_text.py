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

Formatting is most of an offline replay's cost, so a table may be formatted in a second
process while the first computes the next one. The worker imports nothing but the standard
library (it is started with ``spawn``: safe whatever threads the caller has).
"""

from __future__ import annotations

import array
import collections
from collections.abc import Iterable
import concurrent.futures
import multiprocessing
import os
from typing import TextIO

__all__ = ['format_table', 'write_tables']

# Tables in flight to the worker: enough to keep it busy, few enough to keep memory flat.
_IN_FLIGHT = 2


def format_table(columns: int, values: bytes) -> str:
    """
    Format a table of doubles as CSV lines.

    Args:
        columns: Values per row.
        values: The table's doubles, row after row, in native byte order.

    Returns:
        One line per row, each ending with a newline.

    """
    numbers = array.array('d')
    numbers.frombytes(values)
    # One formatting call per table: '%r' of a float is its repr.
    line = ','.join(['%r'] * columns) + '\n'
    return (line * (len(numbers) // columns)) % tuple(numbers.tolist())


def _usable_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def write_tables(tables: Iterable, out: TextIO, in_worker: bool = False) -> int:
    """
    Write tables (2-D float arrays with the same columns) to a text stream, in order.

    Args:
        tables: Arrays of shape (rows, columns).
        out: Where the lines go.
        in_worker: Format in a second process when this machine has a second CPU.

    Returns:
        The number of rows written.

    """
    rows = 0
    if not in_worker or _usable_cpus() < 2:
        for table in tables:
            out.write(format_table(table.shape[1], table.tobytes()))
            rows += len(table)
        return rows
    context = multiprocessing.get_context('spawn')
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=context) as pool:
        pending = collections.deque()
        for table in tables:
            pending.append(pool.submit(format_table, table.shape[1], table.tobytes()))
            rows += len(table)
            while len(pending) > _IN_FLIGHT:
                out.write(pending.popleft().result())
        while pending:
            out.write(pending.popleft().result())
    return rows
