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
Offline replay of long logs: samples per second and peak memory against the log's length.

The log is the example trial (azimut_force_guide/data/example_push.log, 800 samples) repeated
back to back, times shifted so that time runs on: 1x, 10x, 100x and 500x as long (500x is 67
minutes at 100 Hz: the hour-long trial). Each is replayed by ``python3 -m azimut_force_guide
replay LOG --csv OUT --quiet`` in its own process (the CSV is written, as a user's replay
would), three times; the median wall time and the largest peak RSS (ru_maxrss from wait4: the
largest of the replay and its CSV worker) are kept. Start-up (imports, the DBC, the CSV
worker) is measured alone on a 1-sample log. The rate after start-up is the marginal one
between the two longest logs (extra samples / extra wall time): start-up varies by a few tenths
of a second from run to run, more than the whole replay of the short logs.

Writes bench/results/replay_stream.json. Run: ``python3 -m bench.replay_stream``.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import subprocess
import tempfile
import time

from azimut_force_guide.resources import package_data_file
from bench.common import python, table, write_result


def _write_repeated(path: Path, lines: list[str], repeat: int) -> None:
    first = float(lines[0].split()[0].strip('()'))
    last = float(lines[-1].split()[0].strip('()'))
    period = last - first + 0.01
    with open(path, 'w') as out:
        for k in range(repeat):
            for line in lines:
                stamp, rest = line.split(' ', 1)
                out.write(f'({float(stamp.strip("()")) + k * period:.6f}) {rest}\n')


def _replay(log: Path, csv: Path, runs: int) -> tuple[float, int]:
    """Replay one log in a child process, runs times; give (median wall s, peak RSS KiB)."""
    measured = sorted(_replay_once(log, csv) for _ in range(runs))
    return measured[len(measured) // 2][0], max(peak for _, peak in measured)


def _replay_once(log: Path, csv: Path) -> tuple[float, int]:
    command = [python(), '-m', 'azimut_force_guide', 'replay', str(log), '--csv', str(csv)]
    started = time.perf_counter()
    child = subprocess.Popen([*command, '--quiet'])
    _, status, usage = os.wait4(child.pid, 0)
    wall_s = time.perf_counter() - started
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f'replay of {log} failed')
    return wall_s, usage.ru_maxrss


def main(argv: list[str] | None = None) -> int:
    """Replay the example repeated; write the rates and peak RSS."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeats', type=int, nargs='+', default=[1, 10, 100, 500])
    parser.add_argument(
        '--runs', type=int, default=3, help='replays of each log (the median wall time is kept)'
    )
    args = parser.parse_args(argv)
    lines = package_data_file('example_push.log').read_text().splitlines()
    runs = []
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        one = tmp / 'one.log'
        one.write_text('\n'.join(lines[:12]) + '\n')
        startup_s, startup_kib = _replay(one, tmp / 'one.csv', args.runs)
        for repeat in args.repeats:
            log = tmp / f'x{repeat}.log'
            _write_repeated(log, lines, repeat)
            wall_s, peak_kib = _replay(log, tmp / f'x{repeat}.csv', args.runs)
            with open(tmp / f'x{repeat}.csv') as rows_out:
                samples = sum(1 for _ in rows_out) - 1  # the rows the replay wrote
            (tmp / f'x{repeat}.csv').unlink()
            runs.append(
                {
                    'repeat': repeat,
                    'samples': samples,
                    'log_mib': log.stat().st_size / 2**20,
                    'wall_s': wall_s,
                    'samples_per_s': (
                        samples / (wall_s - startup_s) if wall_s > 2 * startup_s else None
                    ),
                    'peak_rss_mib': peak_kib / 1024,
                }
            )
            log.unlink()
    rows = [
        [
            r['repeat'],
            r['samples'],
            f'{r["log_mib"]:.1f}',
            f'{r["wall_s"]:.2f}',
            '-' if r['samples_per_s'] is None else f'{r["samples_per_s"]:,.0f}',
            f'{r["peak_rss_mib"]:.0f}',
        ]
        for r in runs
    ]
    header = ['x example', 'samples', 'log MiB', 'wall s', 'samples/s', 'peak RSS MiB']
    print(table(rows, header))
    longest = sorted(runs, key=lambda r: r['samples'])[-2:]
    marginal = None
    if len(longest) == 2 and longest[1]['wall_s'] > longest[0]['wall_s']:
        marginal = (longest[1]['samples'] - longest[0]['samples']) / (
            longest[1]['wall_s'] - longest[0]['wall_s']
        )
        print(f'after start-up: {marginal:,.0f} samples/s (between the two longest logs)')
    print(f'start-up alone: {startup_s:.2f} s, {startup_kib / 1024:.0f} MiB')
    write_result(
        'replay_stream',
        {
            'startup_s': startup_s,
            'startup_rss_mib': startup_kib / 1024,
            'marginal_samples_per_s': marginal,
            'runs': runs,
        },
    )
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
