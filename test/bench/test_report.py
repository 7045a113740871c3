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
"""The README's benchmark headline is the committed results, not typed by hand."""

from pathlib import Path

from bench import report

README = Path(__file__).resolve().parents[2] / 'README.md'
BENCH_README = Path(__file__).resolve().parents[2] / 'bench' / 'README.md'


def test_the_readme_headline_is_written_from_bench_results(capsys):
    # Regenerate with: python3 -m bench.report --headline (after bench/run)
    text = README.read_text()
    begin = text.index(report.HEADLINE_BEGIN) + len(report.HEADLINE_BEGIN) + 1
    end = text.index(report.HEADLINE_END)
    block = text[begin:end]
    assert report.main(['--headline']) == 0
    assert block == capsys.readouterr().out
    assert block.startswith('| what | result |') and 'commit' in block


def test_the_bench_readme_tables_are_written_from_bench_results(capsys):
    # Regenerate with: python3 -m bench.report (after bench/run), pasted between the markers.
    text = BENCH_README.read_text()
    begin = text.index(report.RESULTS_BEGIN)
    end = text.index(report.RESULTS_END) + len(report.RESULTS_END) + 1
    assert report.main([]) == 0
    assert text[begin:end] == capsys.readouterr().out


def stored(monkeypatch, results):
    """Make the report read results (name -> result) instead of bench/results."""
    monkeypatch.setattr(report, '_load', results.get)
    names = sorted(results)
    monkeypatch.setattr(report, '_names', lambda p: [n for n in names if n.startswith(p)])


def test_the_floor_ratios_divide_the_bringup_by_the_relay_of_the_same_machine(monkeypatch):
    def runs(*values):
        return {
            'runs': [
                {'rate_hz': rate, 'count': 10, 'p50_us': p50, 'p99_us': p99}
                for rate, p50, p99 in values
            ]
        }

    results = {
        'latency-virtual-relay': runs((100.0, 200.0, 500.0), (500.0, 100.0, 400.0)),
        'latency-virtual-bringup': runs((100.0, 500.0, 800.0), (500.0, 150.0, 1600.0)),
        # A pair of the other machine setting with only one of its files: no row.
        'latency-virtual-relay-pm-qos': runs((100.0, 100.0, 100.0)),
    }
    stored(monkeypatch, results)
    lines = report._floor_ratios()
    assert '| as is | 100 | 2.50 | 1.60 |' in lines[2]
    assert '| as is | 500 | 1.50 | 4.00 |' in lines[2]
    assert 'PM QoS' not in lines[2]


def test_each_condition_is_divided_by_the_floor_measured_under_it(monkeypatch):
    def result(p50_us, **condition):
        run = {'rate_hz': 100.0, 'count': 10, 'p50_us': p50_us, 'p99_us': 1.0}
        return {**condition, 'runs': [run]}

    results = {
        'latency-virtual-relay': result(100.0),
        'latency-virtual-bringup': result(300.0),
        'latency-virtual-relay-load2': result(50.0, cpu_load=2),
        'latency-virtual-bringup-load2': result(90.0, cpu_load=2),
    }
    for name, wait, answer in (('relay', 49.0, 1.0), ('bringup', 52.0, 38.0)):
        results[f'latency-virtual-{name}-load2']['runs'][0].update(
            wait_p50_us=wait, answer_p50_us=answer
        )
    stored(monkeypatch, results)
    table = report._floor_ratios()[2]
    assert '| as is | 100 | 3.00 | 1.00 |' in table
    assert '| 2 busy processes | 100 | 1.80 | 1.00 |' in table
    assert table.index('as is') < table.index('busy')
    stages = report._stages()[2].splitlines()
    assert stages[2:] == ['| 2 busy processes | 100 | 49 | 1 | 52 | 38 |']  # as is: none


def test_a_pair_on_udp_multicast_is_its_own_condition_after_the_virtual_bus(monkeypatch):
    def result(p50_us, bus):
        run = {'rate_hz': 100.0, 'count': 10, 'p50_us': p50_us, 'p99_us': 1.0}
        return {'bus': bus, 'runs': [run]}

    results = {
        'latency-udp_multicast-relay': result(300.0, 'udp_multicast'),
        'latency-udp_multicast-bringup': result(570.0, 'udp_multicast'),
        'latency-virtual-relay': result(100.0, 'virtual'),
        'latency-virtual-bringup': result(250.0, 'virtual'),
    }
    stored(monkeypatch, results)
    table = report._floor_ratios()[2]
    assert '| as is | 100 | 2.50 | 1.00 |' in table
    assert '| udp_multicast, robot in another process | 100 | 1.90 | 1.00 |' in table
    assert table.index('as is') < table.index('udp_multicast')


def test_the_bridge_alone_is_divided_by_the_floor_of_its_own_condition_and_run(monkeypatch):
    def result(p50_us, p99_us, bus='udp_multicast', date='12:00'):
        run = {'rate_hz': 1000.0, 'count': 10, 'p50_us': p50_us, 'p99_us': p99_us}
        return {'bus': bus, 'machine': {'date': date, 'commit': 'a'}, 'runs': [run]}

    results = {
        'latency-udp_multicast-relay': result(80.0, 200.0),
        'latency-udp_multicast-bringup': result(280.0, 900.0),
        'latency-udp_multicast-bridge': result(180.0, 300.0),
        'latency-virtual-relay': result(100.0, 400.0, 'virtual'),
        'latency-virtual-bringup': result(200.0, 600.0, 'virtual'),
        'latency-virtual-bridge': result(150.0, 500.0, 'virtual'),
    }
    stored(monkeypatch, results)
    lines = report._floor_ratios()
    assert '| udp_multicast, robot in another process | 1000 | 3.50 | 4.50 |' in lines[2]
    assert '| as is | 1000 | 2.00 | 1.50 |' in lines[2]
    assert '| udp_multicast, robot in another process | 1000 | 2.25 | 1.50 |' in lines[6]
    assert '| as is | 1000 | 1.50 | 1.25 |' in lines[6]
    # A bridge alone another run wrote (an earlier pair's) never met this floor: left out.
    results['latency-virtual-bridge'] = result(150.0, 500.0, 'virtual', date='11:00')
    assert '| as is |' not in report._floor_ratios()[6]
    for name in ('latency-virtual-bridge', 'latency-udp_multicast-bridge'):
        del results[name]
    assert len(report._floor_ratios()) == 4  # no bridge alone: no second table
    # And a bridge alone without a bringup still has its table.
    results['latency-udp_multicast-bridge'] = result(180.0, 300.0)
    del results['latency-udp_multicast-bringup'], results['latency-virtual-bringup']
    assert '| 1000 | 2.25 | 1.50 |' in report._floor_ratios()[2]


def test_the_headline_names_the_commit_of_every_pair_its_ratios_come_from(monkeypatch):
    def result(commit, bus='virtual', **condition):
        machine = {'date': '2026-12-24T12:00:00+00:00', 'commit': commit}
        run = {'rate_hz': 100.0, 'count': 10, 'samples': 10, 'unanswered': 0,
               'p50_us': 100.0, 'p99_us': 200.0, 'max_us': 300.0}
        return {'bus': bus, 'machine': machine, 'runs': [run], **condition}

    results = {
        'latency-virtual-relay': result('a' * 40),
        'latency-virtual-bringup': result('a' * 40),
        'latency-virtual-relay-load2': result('b' * 40, cpu_load=2),
        'latency-virtual-bringup-load2': result('b' * 40, cpu_load=2),
        'latency-udp_multicast-relay': result('c' * 40, 'udp_multicast'),
        'latency-udp_multicast-bringup': result('c' * 40, 'udp_multicast'),
    }
    stored(monkeypatch, results)
    measured = report.headline_section()[-1]
    for commit in 'abc':
        assert f'(commit {commit * 10})' in measured
