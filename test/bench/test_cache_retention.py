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

"""The cache-retention benchmark's arithmetic, on an injected clock (no time is measured)."""

from bench.cache_retention import (
    header,
    IDLE_MODES,
    LINE_BYTES,
    measure,
    rows,
    timed_read_us,
    WorkingSet,
)
import numpy as np
import pytest


class FakeClock:
    """A clock that moves step_ns a call, and a sleep that moves it and records the gap."""

    def __init__(self, step_ns: int = 1000) -> None:
        self.now_ns, self.step_ns, self.calls, self.slept = 0, step_ns, 0, []

    def clock_ns(self) -> int:
        self.calls += 1
        self.now_ns += self.step_ns
        return self.now_ns

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now_ns += round(seconds * 1e9)


class CountingSet(WorkingSet):
    """A working set that counts its reads."""

    def __init__(self, size_kib: int) -> None:
        super().__init__(size_kib)
        self.reads = 0

    def read(self) -> float:
        self.reads += 1
        return super().read()


def test_a_working_set_reads_each_of_its_lines_once_in_a_random_order():
    working_set = WorkingSet(64, seed=3)
    lines = 64 * 1024 // LINE_BYTES
    assert working_set.read() == lines  # ones, one word a line
    order = working_set._order
    assert sorted(order) == list(range(0, lines * LINE_BYTES // 8, LINE_BYTES // 8))
    assert not np.array_equal(order, np.sort(order))
    assert np.array_equal(order, WorkingSet(64, seed=3)._order)


def test_sleeping_sleeps_the_gap_and_times_only_the_read():
    clock, working_set = FakeClock(), CountingSet(4)
    assert timed_read_us(working_set, 0.01, 'sleeping', clock.clock_ns, clock.sleep) == 1.0
    assert clock.slept == [0.01]
    assert working_set.reads == 1
    assert clock.calls == 2  # the read's start and end


def test_spinning_reads_the_clock_until_the_gap_is_over():
    clock, working_set = FakeClock(), CountingSet(4)
    assert timed_read_us(working_set, 5e-6, 'spinning', clock.clock_ns, clock.sleep) == 1.0
    assert clock.slept == []
    assert clock.calls == 1 + 5 + 2  # the gap's end, five reads of the clock, the read


def test_back_to_back_times_the_second_of_two_reads():
    clock, working_set = FakeClock(), CountingSet(4)
    assert timed_read_us(working_set, 0.0, 'spinning', clock.clock_ns, clock.sleep) == 1.0
    assert working_set.reads == 2
    assert clock.slept == []


def test_an_unknown_idle_mode_is_refused():
    with pytest.raises(ValueError, match='sleeping'):
        timed_read_us(WorkingSet(4), 0.001, 'dozing')


def test_measure_runs_every_gap_and_mode_of_every_set_repeats_times():
    clock = FakeClock(step_ns=2000)
    result = measure(sizes_kib=(4, 8), idle_ms=(1.0, 3.0), repeats=5,
                     clock_ns=clock.clock_ns, sleep=clock.sleep)
    assert [s['size_kib'] for s in result['sets']] == [4, 8]
    assert sorted(clock.slept) == [0.001] * 10 + [0.003] * 10  # sleeping, 5 each, two sets
    for entry in result['sets']:
        assert entry['back_to_back_us'] == 2.0
        assert [(r['mode'], r['idle_ms']) for r in entry['after_idle']] == [
            (mode, gap) for mode in IDLE_MODES for gap in (1.0, 3.0)
        ]
        assert all(r['median_us'] == 2.0 for r in entry['after_idle'])


def test_rows_give_each_median_and_its_ratio_to_back_to_back():
    result = {
        'sets': [
            {
                'size_kib': 64,
                'back_to_back_us': 2.0,
                'after_idle': [
                    {'mode': 'sleeping', 'idle_ms': 1.0, 'median_us': 6.0},
                    {'mode': 'sleeping', 'idle_ms': 10.0, 'median_us': 30.0},
                    {'mode': 'spinning', 'idle_ms': 1.0, 'median_us': 3.0},
                    {'mode': 'spinning', 'idle_ms': 10.0, 'median_us': 5.0},
                ],
            }
        ]
    }
    assert header(result) == ['KiB', 'idle', 'back to back us', 'after 1 ms us', 'after 10 ms us']
    assert rows(result) == [
        ['64', 'sleeping', '2.0', '6.0 (3.0x)', '30.0 (15.0x)'],
        ['64', 'spinning', '2.0', '3.0 (1.5x)', '5.0 (2.5x)'],
    ]
