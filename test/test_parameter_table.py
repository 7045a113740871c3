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
"""The README's parameter tables are the declarations, and list every parameter of every node."""

from __future__ import annotations

from pathlib import Path

from azimut_force_guide.cli import main
from azimut_force_guide.parameter_table import readme_block, render_parameter_tables
from azimut_force_guide.parameters import NODE_PARAMETERS, robot_profile_values
import pytest

README = Path(__file__).resolve().parents[1] / 'README.md'


def test_the_readme_holds_the_tables_written_from_the_declarations(capsys):
    # Regenerate with: python3 -m azimut_force_guide params-file --markdown
    assert main(['params-file', '--markdown']) == 0
    printed = capsys.readouterr().out
    assert printed == render_parameter_tables()
    assert readme_block(README.read_text()) == printed


def test_every_parameter_of_every_node_has_one_row_with_its_range_and_the_robot_value():
    rows = [line for line in render_parameter_tables().splitlines() if line.startswith('| `')]
    names = [row.split('`')[1] for row in rows]
    declared = {spec.name for specs in NODE_PARAMETERS.values() for spec in specs}
    assert sorted(names) == sorted(declared)  # each once: shared ones in the shared table
    by_name = dict(zip(names, rows, strict=True))
    assert '| [1, 1000] | no |' in by_name['rate_hz']
    assert '| [1, 1073741824] |' in by_name['encoder_counts_per_rev']  # integers in full
    robot_cutoff_hz = robot_profile_values()['filter_cutoff_hz']
    assert f'(robot: `{robot_cutoff_hz:g}`)' in by_name['filter_cutoff_hz']
    assert '| yes |' in by_name['translational_damping_n_s_per_m']  # tunable live


def test_a_readme_without_the_markers_says_so():
    with pytest.raises(ValueError):
        readme_block('# no tables here\n')
