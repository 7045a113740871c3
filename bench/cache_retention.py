#!/usr/bin/env python3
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
Cache retention: how long this machine takes to re-read a working set after an idle gap.

Nothing of the package runs here: this measures the machine the latency benchmark runs on.
The answer to a sample at 100 Hz comes after 10 ms of idle, at 1 kHz after 1 ms; if the
machine empties its caches within that gap, every line of code and data the answer touches
is a miss, and a long path (the bringup's) pays for it where a short one (the relay) does
not. Run it on the robot's PC to see whether the latency benchmark's 100 Hz ratio there
would be its cold or its warm one.

For each working set (KiB), one 8-byte read per 64-byte line in a random order (so that
the prefetcher cannot guess the next line), timed after each idle gap: sleeping (the CPU
may halt, and a virtual machine's host may run something else on it) and spinning on the
clock (it never halts). "back to back" is the same read repeated with no gap. The smallest
set (4 KiB) is mostly the cost of the read's own code (numpy's take and sum), cold or warm.

Writes bench/results/cache_retention.json.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
import statistics
import sys
import time

from bench.common import table, write_result
import numpy as np

LINE_BYTES = 64
SIZES_KIB = (4, 64, 256, 1024)
IDLE_MS = (0.2, 1.0, 2.0, 5.0, 10.0, 20.0)
IDLE_MODES = ('sleeping', 'spinning')


class WorkingSet:
    """size_kib of memory, read one 8-byte word per cache line in a fixed random order."""

    def __init__(self, size_kib: int, seed: int = 0) -> None:
        """Allocate and touch the set; its line order is drawn from seed."""
        words_per_line = LINE_BYTES // 8
        self._memory = np.ones(size_kib * 1024 // 8)
        lines = self._memory.size // words_per_line
        self._order = np.random.default_rng(seed).permutation(lines) * words_per_line
        self._read = np.empty(lines)

    def read(self) -> float:
        """Read every line once (the sum, so that nothing is optimised away)."""
        np.take(self._memory, self._order, out=self._read)
        return float(self._read.sum())


def timed_read_us(
    working_set: WorkingSet,
    idle_s: float,
    mode: str,
    clock_ns: Callable[[], int] = time.perf_counter_ns,
    sleep: Callable[[float], None] = time.sleep,
) -> float:
    """
    Time one read of working_set after idle_s of idle in mode.

    Args:
        working_set: What to read.
        idle_s: The gap before the read, s (0: right after the read before it).
        mode: 'sleeping' (sleep) or 'spinning' (read clock_ns until the gap is over).
        clock_ns: Steady clock, ns (injected: tests drive it).
        sleep: Sleep, s (injected: tests drive it).

    Returns:
        The read's time, us.

    Raises:
        ValueError: mode is neither.

    """
    if mode not in IDLE_MODES:
        raise ValueError(f'mode must be one of {IDLE_MODES}, not {mode!r}')
    if idle_s <= 0.0:
        working_set.read()  # the read before: this one finds its lines in the caches
    elif mode == 'sleeping':
        sleep(idle_s)
    else:
        end_ns = clock_ns() + round(idle_s * 1e9)
        while clock_ns() < end_ns:
            pass
    start_ns = clock_ns()
    working_set.read()
    return (clock_ns() - start_ns) / 1e3


def measure(
    sizes_kib=SIZES_KIB,
    idle_ms=IDLE_MS,
    repeats: int = 200,
    clock_ns: Callable[[], int] = time.perf_counter_ns,
    sleep: Callable[[float], None] = time.sleep,
    seed: int = 0,
) -> dict:
    """
    Give the median re-read time of every set, back to back and after every gap and mode.

    The conditions of a set take turns in a new random order each repeat, so that a change of
    the machine's speed during the run (this VM's varies by 2x within hours) meets them all.
    """
    shuffle = np.random.default_rng(seed).permutation
    conditions = [('spinning', 0.0)] + [(m, g) for m in IDLE_MODES for g in idle_ms]
    sets = []
    for size_kib in sizes_kib:
        working_set = WorkingSet(size_kib, seed)
        times_us: dict[tuple[str, float], list[float]] = {c: [] for c in conditions}
        for _ in range(repeats):
            for k in shuffle(len(conditions)):
                mode, gap_ms = conditions[k]
                read_us = timed_read_us(working_set, gap_ms / 1e3, mode, clock_ns, sleep)
                times_us[mode, gap_ms].append(read_us)
        sets.append(
            {
                'size_kib': size_kib,
                'back_to_back_us': statistics.median(times_us[conditions[0]]),
                'after_idle': [
                    {'mode': m, 'idle_ms': g, 'median_us': statistics.median(times_us[m, g])}
                    for m, g in conditions[1:]
                ],
            }
        )
    return {'repeats': repeats, 'line_bytes': LINE_BYTES, 'sets': sets}


def rows(result: dict) -> list[list[str]]:
    """One table row per working set and idle mode: the median after each gap, and its ratio."""
    out = []
    for entry in result['sets']:
        warm = entry['back_to_back_us']
        for mode in IDLE_MODES:
            cells = [
                f'{r["median_us"]:.1f} ({r["median_us"] / warm:.1f}x)'
                for r in entry['after_idle']
                if r['mode'] == mode
            ]
            out.append([f'{entry["size_kib"]}', mode, f'{warm:.1f}', *cells])
    return out


def header(result: dict) -> list[str]:
    """Column names of rows()."""
    gaps = sorted({r['idle_ms'] for e in result['sets'] for r in e['after_idle']})
    return ['KiB', 'idle', 'back to back us', *[f'after {g:g} ms us' for g in gaps]]


def main() -> int:
    """Measure, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--repeats', type=int, default=200)
    args = parser.parse_args()
    result = measure(repeats=args.repeats)
    print(table(rows(result), header(result)))
    print(f'wrote {write_result("cache_retention", result)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
