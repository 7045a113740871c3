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
Read a ROS 2 parameters file (the ``--params-file`` YAML) without ROS.

The layout is the one rcl reads::

    /**/force_guide:        # or force_guide (root namespace only), /ns/force_guide, /**
      ros__parameters:
        rate_hz: 100.0
        wheel_x_m: [0.18, -0.18, -0.18, 0.18]

Every section whose key matches the node's fully qualified name applies, in file order (a
later section overrides an earlier one), as rclpy does. Nested mappings under
ros__parameters are dotted names, as in rcl.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
import os
import re

from azimut_force_guide.errors import ConfigError, ParamsFileError
from azimut_force_guide.parameter_fields import check_value, ParameterSpec
from azimut_force_guide.parameters import ROS_STANDARD_PARAMETERS
import yaml

__all__ = ['node_matches', 'range_text', 'read_node_parameters', 'render_parameters_file']

ROS_PARAMETERS_KEY = 'ros__parameters'


def node_matches(pattern: str, node_name: str, namespace: str = '/') -> bool:
    """
    Tell whether a parameters-file node key applies to a node, as rcl decides.

    The key is matched against the node's fully qualified name (``/ns/name``): ``*`` stands for
    exactly one name level, ``**`` for any number of them (none included), so ``/**`` applies
    to every node and ``/**/force_guide`` to a force_guide in any namespace, while a plain
    ``force_guide`` is ``/force_guide``, the node in the root namespace only.

    Args:
        pattern: The key of the section.
        node_name: The node's name.
        namespace: The node's namespace ('/' for the root).

    """
    pattern = pattern if pattern.startswith('/') else '/' + pattern
    regex = ''
    for token in pattern.strip('/').split('/'):
        if token == '**':
            regex += '(?:/[^/]+)*'
        elif token == '*':
            regex += '/[^/]+'
        else:
            regex += '/' + re.escape(token)
    fully_qualified = namespace.rstrip('/') + '/' + node_name
    if not fully_qualified.startswith('/'):
        fully_qualified = '/' + fully_qualified
    return re.fullmatch(regex, fully_qualified) is not None


def _flatten(prefix: str, mapping: Mapping, nodes: dict, out: dict, lines: dict) -> None:
    for key, value in mapping.items():
        name = f'{prefix}{key}'
        node = nodes.get(str(key))
        if isinstance(value, Mapping):
            child_nodes = _mapping_nodes(node[1]) if node is not None else {}
            _flatten(name + '.', value, child_nodes, out, lines)
        else:
            out[name] = value
            lines[name] = node[0].start_mark.line + 1 if node is not None else None


def _mapping_nodes(node: yaml.Node) -> dict[str, tuple[yaml.Node, yaml.Node]]:
    if not isinstance(node, yaml.MappingNode):
        return {}
    return {str(k.value): (k, v) for k, v in node.value}


def read_node_parameters(
    path: str | os.PathLike,
    node_name: str,
    specs: Iterable[ParameterSpec],
    other_known_names: Iterable[str] = (),
    namespace: str = '/',
    require_section: bool = False,
) -> dict[str, object]:
    """
    Read and check the parameters a file gives to one node.

    Args:
        path: The YAML parameters file.
        node_name: The node's name (without namespace), e.g. 'force_guide'.
        specs: The parameters the node declares: each value is type- and range-checked.
        other_known_names: Names of other nodes of the package, accepted (and ignored) in
            wildcard sections such as ``/**`` that several nodes share.
        namespace: The node's namespace ('/' for the root).
        require_section: A file none of whose sections applies to the node is an error (a
            typo in the node's name, another namespace), not an empty result.

    Returns:
        Parameter name -> checked value, for the parameters the file sets.

    Raises:
        ParamsFileError: Unreadable file, not a parameters file, unknown parameter, wrong type or
            out of range; with the file, the line and the parameter name.

    """
    name = os.fspath(path)
    try:
        with open(name, encoding='utf-8') as handle:
            text = handle.read()
    except OSError as error:
        raise ParamsFileError(name, f'cannot open: {error.strerror or error}') from error
    except UnicodeDecodeError as error:
        raise ParamsFileError(name, f'not UTF-8 text ({error.reason})') from error
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
        document = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, 'problem_mark', None)
        line = mark.line + 1 if mark is not None else None
        raise ParamsFileError(name, f'not valid YAML: {error}', line=line) from error
    if document is None:
        return {}
    if not isinstance(document, Mapping):
        raise ParamsFileError(name, 'expected a mapping of node names to ros__parameters', line=1)
    if not isinstance(root, yaml.MappingNode):
        raise ParamsFileError(name, 'expected a mapping of node names to ros__parameters', line=1)
    specs_by_name = {spec.name: spec for spec in specs}
    other_known = set(other_known_names) | ROS_STANDARD_PARAMETERS
    values: dict[str, object] = {}
    keys: list[str] = []
    applied = False
    # Walk the node tree: keys as written (``true:`` is the node name 'true', not True).
    for key_node, section_node in root.value:
        node_key = str(key_node.value)
        keys.append(node_key)
        line = key_node.start_mark.line + 1
        section = yaml.safe_load(yaml.serialize(section_node))
        if not isinstance(section, Mapping) or ROS_PARAMETERS_KEY not in section:
            raise ParamsFileError(
                name, f'node {node_key!r} has no {ROS_PARAMETERS_KEY} mapping', line=line
            )
        beside = sorted(str(key) for key in section if key != ROS_PARAMETERS_KEY)
        if beside:
            raise ParamsFileError(
                name,
                f'node {node_key!r}: {", ".join(beside)} beside {ROS_PARAMETERS_KEY} '
                '(parameters go under it)',
                line=line,
            )
        if not node_matches(node_key, node_name, namespace):
            continue
        applied = True
        parameters = section[ROS_PARAMETERS_KEY]
        if parameters is None:
            continue
        if not isinstance(parameters, Mapping):
            raise ParamsFileError(
                name, f'{node_key}.{ROS_PARAMETERS_KEY} must be a mapping', line=line
            )
        wildcard = '*' in node_key
        flat: dict[str, object] = {}
        lines: dict[str, int | None] = {}
        # Line numbers where the YAML spells the parameters out (not through a merge key).
        parameters_pair = _mapping_nodes(section_node).get(ROS_PARAMETERS_KEY)
        parameter_nodes = _mapping_nodes(parameters_pair[1]) if parameters_pair else {}
        _flatten('', parameters, parameter_nodes, flat, lines)
        for parameter, value in flat.items():
            spec = specs_by_name.get(parameter)
            if spec is None:
                if parameter in other_known and (wildcard or parameter in ROS_STANDARD_PARAMETERS):
                    continue
                raise ParamsFileError(
                    name,
                    f'unknown parameter for node {node_name!r}; known: '
                    + ', '.join(sorted(specs_by_name)),
                    parameter=parameter,
                    line=lines[parameter],
                )
            try:
                values[parameter] = check_value(spec, value)
            except ConfigError as error:
                raise ParamsFileError(
                    name, error.message, parameter=parameter, line=lines[parameter]
                ) from error
    if require_section and not applied:
        fully_qualified = namespace.rstrip('/') + '/' + node_name
        raise ParamsFileError(
            name,
            f'no section applies to {fully_qualified} (sections: {", ".join(keys)}); '
            f'/**/{node_name} applies in any namespace',
            line=1,
        )
    return values


def yaml_value(value: object) -> str:
    """Render a parameter value as rcl reads it back with its type (a double keeps its point)."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return f'{value:.1f}'  # a double stays a double for rclpy (100.0, not 100)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(yaml_value(v) for v in value) + ']'
    if isinstance(value, str):
        return yaml.safe_dump(value, default_style="'").strip().removesuffix('\n...')
    return yaml.safe_dump(value).strip().removesuffix('\n...')


def _number_text(value: float) -> str:
    if float(value).is_integer():
        return str(int(value))
    return f'{value:g}'


def range_text(spec: ParameterSpec) -> str:
    """Give a number's declared range as ``[min, max]`` (integers in full), '' when it has none."""
    if spec.minimum is None:
        return ''
    return f'[{_number_text(spec.minimum)}, {_number_text(spec.maximum)}]'


def render_parameters_file(
    sections: Mapping[str, Iterable[ParameterSpec]],
    values: Mapping[str, object] | None = None,
    header: str = '',
    notes: Mapping[str, str] | None = None,
) -> str:
    """
    Write a ROS 2 parameters file from the declarations: every parameter, commented.

    Args:
        sections: Node pattern ('/**', 'force_guide', ...) -> the parameters it sets.
        values: Values to write instead of the declared defaults (a robot's configuration).
        header: Comment lines for the top of the file (without '#').
        notes: Why a value differs from the declared default (name -> text).

    Returns:
        The YAML text.

    """
    values = values or {}
    notes = notes or {}
    lines = [f'# {line}'.rstrip() for line in header.splitlines()]
    for pattern, specs in sections.items():
        lines += [f'{pattern}:', f'  {ROS_PARAMETERS_KEY}:']
        for spec in specs:
            value = values.get(spec.name, spec.default)
            bounds = range_text(spec)
            note = f'{spec.description.rstrip(".")}.' + (f' Range {bounds}.' if bounds else '')
            if spec.read_only:
                note += ' Read-only.'
            if value != spec.default:
                why = f' {notes[spec.name]};' if spec.name in notes else ''
                note += f' (Robot:{why} declared default {yaml_value(spec.default)}.)'
            lines += [f'    # {line}' for line in _wrap(note, 92)]
            lines.append(f'    {spec.name}: {yaml_value(value)}')
    return '\n'.join(lines) + '\n'


def _wrap(text: str, width: int) -> list[str]:
    words, lines, line = text.split(), [], ''
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f'{line} {word}' if line else word
    return lines + ([line] if line else [])
