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
