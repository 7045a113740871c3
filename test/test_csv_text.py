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

import io
import math

from azimut_force_guide.csv_text import format_table, write_tables
import numpy as np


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


def test_a_worker_writes_the_same_lines_in_order():
    tables = [np.random.default_rng(k).normal(size=(k + 1, 4)) for k in range(6)]
    here, there = io.StringIO(), io.StringIO()
    assert write_tables(iter(tables), here) == 21
    assert write_tables(iter(tables), there, in_worker=True) == 21
    assert there.getvalue() == here.getvalue()
    assert len(here.getvalue().splitlines()) == 21
