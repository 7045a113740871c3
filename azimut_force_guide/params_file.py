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

    force_guide:            # or /force_guide, /ns/force_guide, /**, /*/force_guide
      ros__parameters:
        rate_hz: 100.0
        wheel_x_m: [0.18, -0.18, -0.18, 0.18]

Every section whose node pattern matches the node applies, in file order (later wins). Nested
mappings under ros__parameters are dotted names, as in rcl.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
import os
import re

from azimut_force_guide.errors import ConfigError, ParamsFileError
from azimut_force_guide.parameters import check_value, ParameterSpec, ROS_STANDARD_PARAMETERS
import yaml

__all__ = ['node_matches', 'read_node_parameters']

ROS_PARAMETERS_KEY = 'ros__parameters'


def node_matches(pattern: str, node_name: str) -> bool:
    """
    Whether a parameters-file node key applies to a node of that name (any namespace).

    ``*`` matches one name level, ``**`` any number of levels, as in rcl.
    """
    pattern = pattern if pattern.startswith('/') else '/' + pattern
    regex = ''
    for token in re.split(r'(\*\*|\*)', pattern):
        if token == '**':
            regex += '.*'
        elif token == '*':
            regex += '[^/]*'
        else:
            regex += re.escape(token)
    if re.fullmatch(regex, '/' + node_name):
        return True
    # The node may run in any namespace: its name after any namespace applies too.
    return pattern.rsplit('/', 1)[-1] == node_name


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
) -> dict[str, object]:
    """
    Read and check the parameters a file gives to one node.

    Args:
        path: The YAML parameters file.
        node_name: The node's name (without namespace), e.g. 'force_guide'.
        specs: The parameters the node declares: each value is type- and range-checked.
        other_known_names: Names of other nodes of the package, accepted (and ignored) in
            wildcard sections such as ``/**`` that several nodes share.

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
    # Walk the node tree: keys as written (``true:`` is the node name 'true', not True).
    for key_node, section_node in root.value:
        node_key = str(key_node.value)
        line = key_node.start_mark.line + 1
        section = yaml.safe_load(yaml.serialize(section_node))
        if not isinstance(section, Mapping) or ROS_PARAMETERS_KEY not in section:
            raise ParamsFileError(
                name, f'node {node_key!r} has no {ROS_PARAMETERS_KEY} mapping', line=line
            )
        if not node_matches(node_key, node_name):
            continue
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
    return values
