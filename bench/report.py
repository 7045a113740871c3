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

"""Markdown tables of every result in bench/results/ (what bench/README.md shows)."""

from __future__ import annotations

import json
import sys

from bench.common import core_rows, RESULTS, table


def _load(name: str) -> dict | None:
    path = RESULTS / f'{name}.json'
    return json.loads(path.read_text()) if path.exists() else None


def _names(prefix: str) -> list[str]:
    """Give the stored results whose names begin with prefix, sorted ('' suffix first)."""
    return sorted(path.stem for path in RESULTS.glob(f'{prefix}*.json'))


def _where(result: dict) -> str:
    m = result['machine']
    place = 'QEMU guest (TCG, 13-50x slower than the host)' if m['emulated_guest'] else 'host'
    return (
        f'{place}, {m["cpus"]} CPUs, kernel {m["kernel"]}, Python {m["python"]}, '
        f'{m["date"]}, commit {m["commit"][:10]}'
        + (f' with uncommitted changes {m["diff_sha256"][:10]}' if m.get('dirty') else '')
    )


def latency_section() -> list[str]:
    """End-to-end latency tables."""
    from bench.latency import condition_label, run_row

    rows, where = [], []
    host = _host_results()
    vcan = [_load('latency-vcan-bringup'), _load('latency-vcan-processes')]
    faults = []
    for result in host + [r for r in vcan if r is not None]:
        condition = condition_label(result)
        mode = MODE_LABELS.get(result['mode'], result['mode'])
        nodes = mode + ('' if condition == 'as is' else f', {condition}')
        where.append(f'- {result["bus"]} / {nodes}: {_where(result)}')
        rows += [[result['bus'], nodes, *run_row(run)] for run in result['runs']]
        faults += [run['guide_faults'] for run in result['runs'] if 'guide_faults' in run]
    header = ['bus', 'nodes', 'rate Hz', 'samples', 'unanswered', 'p50 ms', 'p99 ms', 'max ms']
    host_runs = [run for result in host for run in result['runs']]
    turns = {run.get('turns', 1) for run in host_runs}
    note = []
    alone = ', the bridge alone (where shown)' if _ratio_rows('bridge') else ''
    if turns - {1}:
        note = [
            f'The relay{alone} and bringup ran in turn, {max(turns)} turns of each per rate '
            f'(`--mode pair`), so that {"all" if alone else "both"} met the same machine.'
            + (
                " The robot played is the example trial's motion sampled at each rate; the "
                f'guide faulted {sum(faults)} times in all the bringup runs.'
                if faults
                else ''
            ),
            '',
        ]
    ratios = _floor_ratios()
    return [
        '### 1. End-to-end latency',
        '',
        table(rows, header),
        '',
        *note,
        *ratios,
        *_stages(),
        *where,
        '',
    ]


def _floor_ratios() -> list[str]:
    """Bringup (and the bridge alone) over the floor (the relay) at each rate, p50 and p99."""
    lines = []
    rows = _ratio_rows()
    if rows:
        header = [
            'condition',
            'rate Hz',
            'p50 / floor p50 (target 2)',
            'p99 / floor p99 (target 3)',
        ]
        lines += ['Bringup against the floor of the same run:', '', table(rows, header), '']
    alone = _ratio_rows('bridge')
    if alone:
        lines += [
            'The bridge alone (`--bridge-alone`: the bridge node answering every sample with '
            "one fixed command, the guide's checks and pipeline left out) against the floor of "
            'the same turns:',
            '',
            table(alone, ['condition', 'rate Hz', 'p50 / floor p50', 'p99 / floor p99']),
            '',
        ]
    return lines


# The members of a condition's turns, in the order they run: the floor first.
_MODES = ('relay', 'bridge', 'bringup')
MODE_LABELS = {'bridge': 'bridge alone (fixed answer)'}


def _same_run(result: dict, floor: dict) -> bool:
    """Whether a result was written by the run that wrote the floor (one machine record)."""
    theirs, ours = result.get('machine', {}), floor.get('machine', {})
    return all(theirs.get(key) == ours.get(key) for key in ('date', 'commit'))


def _host_conditions() -> list[tuple[str, dict[str, dict | None]]]:
    """
    (condition, mode -> result) of every host condition: virtual bus, 'as is' first.

    A result written by another run than the floor (a bridge alone left from an earlier
    pair) is left out: it would be divided by a floor it never met.
    """
    from bench.latency import condition_label

    conditions = []
    for bus in ('virtual', 'udp_multicast'):
        prefix = f'latency-{bus}-relay'
        for suffix in (name.removeprefix(prefix) for name in _names(prefix)):
            results = {mode: _load(f'latency-{bus}-{mode}{suffix}') for mode in _MODES}
            relay = results['relay']
            for mode, result in results.items():
                if result is not None and not _same_run(result, relay):
                    results[mode] = None
            label = condition_label(relay)
            if bus != 'virtual':
                label = f'{bus}, robot in another process' + (
                    '' if label == 'as is' else f', {label}'
                )
            conditions.append((label, results))
    return conditions


def _host_results() -> list[dict]:
    """Every host latency result, condition by condition, the floor first."""
    return [
        result
        for _, results in _host_conditions()
        for result in results.values()
        if result is not None
    ]


def _paired_runs(mode: str = 'bringup'):
    """Yield (condition, the floor's run, mode's run) of each rate of each condition."""
    for machine, results in _host_conditions():
        relay, answering = results['relay'], results[mode]
        if relay is None or answering is None:
            continue
        floors = {run['rate_hz']: run for run in relay['runs'] if run.get('count')}
        for run in answering['runs']:
            floor = floors.get(run['rate_hz'])
            if floor is not None and run.get('count'):
                yield machine, floor, run


def _ratio_rows(mode: str = 'bringup') -> list[list[str]]:
    return [
        [
            machine,
            f'{run["rate_hz"]:g}',
            f'{run["p50_us"] / floor["p50_us"]:.2f}',
            f'{run["p99_us"] / floor["p99_us"]:.2f}',
        ]
        for machine, floor, run in _paired_runs(mode)
    ]


def _stages() -> list[str]:
    """Where the p50 goes: the wait for the frame and the answer, floor and bringup."""
    rows = [
        [machine, f'{run["rate_hz"]:g}']
        + [f'{r[key]:.0f}' for r in (floor, run) for key in ('wait_p50_us', 'answer_p50_us')]
        for machine, floor, run in _paired_runs()
        if 'wait_p50_us' in run and 'wait_p50_us' in floor
    ]
    if not rows:
        return []
    header = [
        'condition',
        'rate Hz',
        'floor: wait us',
        'floor: answer us',
        'bringup: wait us',
        'bringup: answer us',
    ]
    return [
        'Where the time goes (p50 of each stage): wait, from the send of the last STEER_STATE '
        "frame until the answering thread (the relay, the bridge's bus thread) took it off the "
        'bus; answer, from there to the command. On the virtual bus the player (the robot) '
        'sends the rest of its sample meanwhile, holding the interpreter.',
        '',
        table(rows, header),
        '',
    ]


def bus_load_section() -> list[str]:
    """Bus load table: the bridge alone, and what foreign ids cost it (vcan)."""
    from bench.bus_load import HEADER, result_row

    rows, where, notes = [], [], []
    for name in ('bus_load-virtual', 'bus_load-vcan', 'bus_load-vcan-foreign'):
        result = _load(name)
        if result is None:
            continue
        where.append(f'- {name}: {_where(result)}')
        rows += [result_row(result['bus'], run) for run in result.get('runs', [result])]
        if 'bridge_cpu_shares' in result:
            shares = ', '.join(f'{100 * x:.1f}' for x in result['bridge_cpu_shares'])
            notes.append(f'{name}: the median of runs at {shares} % of one core.')
        if 'cpu_ratio' in result:
            ratios = ', '.join(f'{x:.2f}' for x in result.get('cpu_ratios', [result['cpu_ratio']]))
            notes.append(
                f'Bridge CPU with / without the foreign frames, a turn each, sorted (kernel '
                f'filters on): {ratios}. The foreign sender runs on the same two CPUs.'
            )
    notes = [*notes, ''] if notes else []
    return ['### 2. Bus load', '', table(rows, HEADER), '', *notes, *where, '']


def core_section() -> list[str]:
    """Core cost table."""
    result = _load('core_cost')
    if result is None:
        return []
    rows = core_rows(result)
    node = result['node']
    return [
        '### 3. Core pipeline cost per sample',
        '',
        table(rows, ['implementation', 'steps', 'mean us', 'p99 us']),
        '',
        f'Speed-up (mean): {result["speedup_mean"]:.2f}x; same commands to '
        f'{result["max_command_difference"]:.1e}.'
        + (
            f" With the control work's stages (robot configuration): "
            f'{result["robot"]["speedup_mean"]:.2f}x, same commands to '
            f'{result["robot"]["max_command_difference"]:.1e}.'
            if 'robot' in result
            else ''
        )
        + ' force_guide node at 100 Hz: '
        f'{100 * node["cpu_share"]:.1f} % of one core over {node["wall_s"]:.0f} s.',
        f'- {_where(result)}',
        '',
    ]


def memory_section() -> list[str]:
    """Memory table."""
    result = _load('memory')
    if result is None:
        return []
    rows = [
        [
            name,
            f'{result[name]["rss_kib_first"] / 1024:.1f}',
            f'{result[name]["rss_kib_last"] / 1024:.1f}',
            f'{result[name]["growth_kib_per_min"]:+.1f}',
        ]
        for name in ('force_guide', 'can_bridge')
    ]
    header = [
        'node',
        'RSS first sample MiB',
        f'RSS after {result["minutes"]:g} min MiB',
        'growth KiB/min',
    ]
    return ['### 4. Memory at 100 Hz', '', table(rows, header), '', f'- {_where(result)}', '']


HEADLINE_BEGIN = '<!-- bench headline: written by `python3 -m bench.report --headline` -->'
HEADLINE_END = '<!-- bench headline: end -->'
RESULTS_BEGIN = '<!-- bench results: written by `python3 -m bench.report` -->'
RESULTS_END = '<!-- bench results: end -->'


def replay_section() -> list[str]:
    """Offline replay table."""
    result = _load('replay_stream')
    if result is None:
        return []
    rows = [
        [
            f'{r["repeat"]}x',
            f'{r["samples"]:,}',
            f'{r["log_mib"]:.1f}',
            f'{r["wall_s"]:.2f}',
            f'{r["peak_rss_mib"]:.0f}',
        ]
        for r in result['runs']
    ]
    header = ['log', 'samples', 'log MiB', 'wall s (median of 3)', 'peak RSS MiB']
    marginal = result.get('marginal_samples_per_s')
    lines = ['### Offline replay of long logs', '', table(rows, header), '']
    if marginal:
        lines.append(
            f'After start-up ({result["startup_s"]:.2f} s, {result["startup_rss_mib"]:.0f} MiB '
            f'alone): {marginal:,.0f} samples/s, between the two longest logs.'
        )
    return lines + [f'- {_where(result)}', '']


def cache_section() -> list[str]:
    """Give the machine's cache retention table (nothing of the package runs in it)."""
    from bench.cache_retention import header, rows

    result = _load('cache_retention')
    if result is None:
        return []
    return [
        '### The machine: re-reading a working set after an idle gap',
        '',
        f'Median of {result["repeats"]} reads of each set, one word per '
        f'{result["line_bytes"]}-byte line in a random order; in brackets, times the read right '
        'after a read (back to back).',
        '',
        table(rows(result), header(result)),
        '',
        f'- {_where(result)}',
        '',
    ]


def _latency_cell(result: dict) -> str:
    parts = []
    for run in result['runs']:
        missed = 100.0 * run['unanswered'] / run['samples']
        parts.append(
            f'{run["rate_hz"]:g} Hz: p50 {run["p50_us"] / 1e3:.2f} / p99 '
            f'{run["p99_us"] / 1e3:.2f} / max {run["max_us"] / 1e3:.1f} ms, {missed:.1f} % '
            'unanswered'
        )
    return '; '.join(parts)


def headline_section() -> list[str]:
    """Give the README's headline table: the host figures, from bench/results/*.json."""
    rows = []
    latency = _load('latency-virtual-bringup')
    if latency is not None:
        samples = latency['runs'][0]['samples']
        what = f'last STEER_STATE -> ICR_COMMAND, bringup, {samples:,} samples'
        rows.append([what, _latency_cell(latency)])
    floor = _load('latency-virtual-relay')
    if floor is not None:
        rows.append(['the floor: a bare python-can relay, same bus', _latency_cell(floor)])
    # Every result the ratio rows come from (the virtual bus's as-is pair among them).
    paired = _host_results()
    for mode, what in (
        ('bringup', 'bringup / floor, p50 / p99 (targets 2x / 3x)'),
        ('bridge', f'the {MODE_LABELS["bridge"]} / floor, p50 / p99'),
    ):
        by_machine: dict[str, list[str]] = {}
        for machine, rate, p50, p99 in _ratio_rows(mode):
            by_machine.setdefault(machine, []).append(f'{rate} Hz: {p50}x / {p99}x')
        for machine, cells in by_machine.items():
            suffix = '' if machine == 'as is' else f', {machine}'
            rows.append([what + suffix, '; '.join(cells)])
    load = _load('bus_load-virtual')
    if load is not None:
        sender = (
            f' ({100 * load["cpu_share"]:.0f} % with the sender thread)'
            if load['sender_in_this_process']
            else ''
        )
        rows.append(
            [
                f'bridge at {load["frames_per_s"]:,.0f} frames/s for {load["seconds"]:g} s',
                f'{load["lost"]:,} of {load["sent"]:,} lost, '
                f'{100 * load["bridge_cpu_share"]:.0f} % of one core{sender}',
            ]
        )
    core = _load('core_cost')
    if core is not None:
        p, n = core['pipeline'], core['naive']
        rows.append(
            [
                'core pipeline per sample',
                f'{p["mean_us"]:.0f} us mean, {p["p99_us"]:.0f} us p99 (naive per-wheel version: '
                f'{n["mean_us"]:.0f} / {n["p99_us"]:.0f} us, {core["speedup_mean"]:.2f}x)',
            ]
        )
        robot = core.get('robot')
        if robot is not None:
            p, n = robot['pipeline'], robot['naive']
            rows.append(
                [
                    'same, robot configuration (tare, inertia compensation, hands-off)',
                    f'{p["mean_us"]:.0f} us mean, {p["p99_us"]:.0f} us p99 (per-channel '
                    f'filters: {n["mean_us"]:.0f} / {n["p99_us"]:.0f} us, '
                    f'{robot["speedup_mean"]:.2f}x)',
                ]
            )
        node = core['node']
        rows.append(
            [
                f'force_guide node at {node["rate_hz"]:g} Hz',
                f'{100 * node["cpu_share"]:.0f} % of one core',
            ]
        )
    stream = _load('replay_stream')
    if stream is not None:
        cells = [
            f'{r["samples"]:,} samples in {r["wall_s"]:.1f} s, {r["peak_rss_mib"]:.0f} MiB'
            for r in stream['runs']
        ]
        marginal = stream.get('marginal_samples_per_s')
        if marginal:
            cells.append(f'{marginal:,.0f} samples/s after start-up')
        rows.append(['`replay` of the example log repeated (peak RSS)', '; '.join(cells)])
    memory = _load('memory')
    if memory is not None:
        cells = [
            f'{name} {memory[name]["rss_kib_last"] / 1024:.0f} MiB '
            f'({memory[name]["growth_kib_per_min"]:+.1f} KiB/min)'
            for name in ('force_guide', 'can_bridge')
        ]
        rows.append(
            [f'RSS after {memory["minutes"]:g} min at {memory["rate_hz"]:g} Hz', ', '.join(cells)]
        )
    measured = ', '.join(
        sorted(
            {
                f'{m["date"][:10]} (commit {m["commit"][:10]}'
                + (' with uncommitted changes' if m.get('dirty') else '')
                + ')'
                for m in (r['machine'] for r in (*paired, load, core, stream, memory) if r)
            }
        )
    )
    return [table(rows, ['what', 'result']), '', f'Measured {measured}.']


def main(argv: list[str] | None = None) -> int:
    """Print every section (or, with --headline, the README's headline table)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv == ['--headline']:
        print('\n'.join(headline_section()))
        return 0
    print(RESULTS_BEGIN)
    for section in (
        latency_section,
        bus_load_section,
        core_section,
        memory_section,
        replay_section,
        cache_section,
    ):
        print('\n'.join(section()))
    print(RESULTS_END)
    return 0


if __name__ == '__main__':
    sys.exit(main())
