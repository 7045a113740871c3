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

"""CSV text of float tables: exact values, the same text in a worker process."""

import contextlib
import io
import math
import os

from azimut_force_guide.csv_text import format_table, write_tables
from azimut_force_guide.errors import AzimutError, OutputClosedError
import numpy as np
import pytest


def test_every_double_reads_back_as_itself():
    values = np.array(
        [[0.1, -0.0, math.inf], [-math.inf, 5e-324, 1.7976931348623157e308], [1 / 3, 1e22, 2.0]]
    )
    text = format_table(3, values.tobytes())
    lines = text.splitlines()
    assert lines[0] == '0.1,-0.0,inf'
    back = np.array([[float(v) for v in line.split(',')] for line in lines])
    assert back.tobytes() == values.tobytes()
    assert math.isnan(float(format_table(1, np.array([math.nan]).tobytes())))


def test_a_worker_writes_the_same_lines_in_order_after_what_came_before(tmp_path):
    tables = [np.random.default_rng(k).normal(size=(k + 1, 4)) for k in range(6)]
    here = io.StringIO()
    assert write_tables(iter(tables), here) == 21
    with open(tmp_path / 'out.csv', 'w') as there:
        there.write('header\n')
        assert write_tables(iter(tables), there, in_worker=True) == 21
        there.write('after\n')
    assert (tmp_path / 'out.csv').read_text() == 'header\n' + here.getvalue() + 'after\n'
    assert len(here.getvalue().splitlines()) == 21


class _Unformattable:
    """A table of no columns: the worker cannot format it and exits with an error."""

    shape = (1, 0)

    def tobytes(self):
        return b''

    def __len__(self):
        return 1


def test_a_worker_that_fails_is_an_error_not_a_short_file(tmp_path):
    with open(tmp_path / 'out.csv', 'w') as out:
        with pytest.raises(AzimutError, match='incomplete'):
            write_tables(iter([np.zeros((2, 3)), _Unformattable()]), out, in_worker=True)


@pytest.mark.parametrize('in_worker', [False, True])
def test_a_pipe_its_reader_closed_is_output_closed_not_a_failure(in_worker):
    read_end, write_end = os.pipe()
    os.close(read_end)
    out = os.fdopen(write_end, 'w', closefd=False)
    try:
        with pytest.raises(OutputClosedError):
            write_tables(iter([np.zeros((2, 3))] * 3), out, in_worker=in_worker)
    finally:
        with contextlib.suppress(BrokenPipeError):  # what it still holds cannot go anywhere
            out.close()
        os.close(write_end)
