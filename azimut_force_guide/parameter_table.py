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
The README's parameter tables, written from the declarations (parameter_fields.py).

``python3 -m azimut_force_guide params-file --markdown`` prints them; test/test_parameter_table.py
checks that README.md holds exactly this text between its two markers.
"""

from __future__ import annotations

from azimut_force_guide.parameter_fields import ParameterSpec
from azimut_force_guide.parameters import (
    NODE_PARAMETERS,
    robot_profile_values,
    SHARED_PARAMETER_NAMES,
)
from azimut_force_guide.params_file import range_text

__all__ = ['README_BEGIN', 'README_END', 'readme_block', 'render_parameter_tables']

README_BEGIN = '<!-- parameters: written by `params-file --markdown` -->'
README_END = '<!-- parameters: end -->'


def _text(value: object) -> str:
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_text(v) for v in value) + ']'
    if isinstance(value, str):
        return f"'{value}'"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f'{value:g}'
    return str(value)


def _cell(value: object) -> str:
    return f'`{_text(value)}`'


def _range(spec: ParameterSpec) -> str:
    return ', '.join(spec.choices) if spec.choices else range_text(spec)


def _row(spec: ParameterSpec, robot: dict[str, object]) -> str:
    default = _cell(spec.default)
    if spec.name in robot and robot[spec.name] != spec.default:
        default += f' (robot: {_cell(robot[spec.name])})'
    live = 'no' if spec.read_only else 'yes'
    description = spec.description.replace('|', '/')
    return f'| `{spec.name}` | {spec.kind} | {default} | {_range(spec)} | {live} | {description} |'


def _table(title: str, specs: list[ParameterSpec], robot: dict[str, object]) -> list[str]:
    header = [
        f'**{title}**',
        '',
        '| name | type | default | range | live | what |',
        '|---|---|---|---|---|---|',
    ]
    return header + [_row(spec, robot) for spec in specs] + ['']


def render_parameter_tables() -> str:
    """
    Write one table for the parameters several nodes share, then one per node.

    Returns:
        Markdown: name, type, default (and the robot file's value where it differs), range,
        whether ``ros2 param set`` may change it while the node runs, and what it is.

    """
    robot = robot_profile_values()
    shared: dict[str, ParameterSpec] = {}
    for specs in NODE_PARAMETERS.values():
        shared.update({s.name: s for s in specs if s.name in SHARED_PARAMETER_NAMES})
    lines = _table('Shared (set once under `/**`)', list(shared.values()), robot)
    for node, specs in NODE_PARAMETERS.items():
        own = [s for s in specs if s.name not in SHARED_PARAMETER_NAMES]
        lines += _table(f'`{node}`', own, robot)
    return '\n'.join(lines).rstrip('\n') + '\n'


def readme_block(readme_text: str) -> str:
    """
    Give the text between the README's two parameter markers.

    Raises:
        ValueError: The markers are missing.

    """
    begin = readme_text.index(README_BEGIN) + len(README_BEGIN) + 1
    end = readme_text.index(README_END)
    return readme_text[begin:end]
