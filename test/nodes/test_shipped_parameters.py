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

"""One parameters file serves every node: each declared parameter takes the file's value."""

from pathlib import Path

from azimut_force_guide.nodes.can_bridge import CanBridgeNode
from azimut_force_guide.nodes.force_guide import ForceGuideNode
from azimut_force_guide.nodes.simulator import SimulatorNode
from azimut_force_guide.parameter_fields import DOUBLE, ParameterSpec
from azimut_force_guide.parameters import NODE_PARAMETERS
from azimut_force_guide.params_file import read_node_parameters
import can
import pytest
import rclpy

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / 'config' / 'azimut3.yaml'


def make(name: str, context):
    bus = {'bus_factory': lambda: can.Bus(interface='virtual', channel=f'shipped-{name}')}
    if name == 'can_bridge':
        return CanBridgeNode(context=context, **bus)
    if name == 'force_guide':
        return ForceGuideNode(context=context)
    return SimulatorNode(start=False, context=context, **bus)


@pytest.mark.parametrize('name', sorted(NODE_PARAMETERS))
def test_every_node_takes_the_shipped_values_or_its_defaults(name):
    specs = NODE_PARAMETERS[name]
    others = {spec.name for specs in NODE_PARAMETERS.values() for spec in specs}
    from_file = read_node_parameters(SHIPPED, name, specs, other_known_names=others)
    context = rclpy.Context()
    rclpy.init(context=context, args=['--ros-args', '--params-file', str(SHIPPED)])
    node = make(name, context)
    try:
        got = {spec.name: node.get_parameter(spec.name).value for spec in specs}
    finally:
        getattr(node, 'close', lambda: None)()
        node.destroy_node()
        context.try_shutdown()
    expected = {spec.name: from_file.get(spec.name, spec.default) for spec in specs}
    assert {k: list(v) if isinstance(v, tuple) else v for k, v in got.items()} == expected
    if name != 'azimut3_sim':
        # The robot's nodes find every parameter of theirs in the file (none left implicit).
        assert set(from_file) == {spec.name for spec in specs}


RULES = {
    'wildcard_then_exact': '/**:\n  ros__parameters:\n    a: 1.0\n    b: 1.0\n'
    'force_guide:\n  ros__parameters:\n    a: 2.0\n',
    'exact_then_wildcard': 'force_guide:\n  ros__parameters:\n    a: 2.0\n'
    '/**:\n  ros__parameters:\n    a: 1.0\n    b: 1.0\n',
    'any_namespace': '/**/force_guide:\n  ros__parameters:\n    a: 3.0\n'
    '/*/force_guide:\n  ros__parameters:\n    b: 4.0\n',
    'other_nodes': '/**/can_bridge:\n  ros__parameters:\n    a: 5.0\n'
    '/force_guide_2:\n  ros__parameters:\n    b: 6.0\n',
}


@pytest.mark.parametrize('rules', sorted(RULES))
@pytest.mark.parametrize('namespace', ['/', '/azimut'])
def test_the_offline_reader_applies_sections_as_rclpy_does(tmp_path, rules, namespace):
    path = tmp_path / 'params.yaml'
    path.write_text(RULES[rules])
    specs = [_double(name) for name in ('a', 'b')]
    offline = read_node_parameters(path, 'force_guide', specs, namespace=namespace)
    context = rclpy.Context()
    rclpy.init(context=context, args=['--ros-args', '--params-file', str(path)])
    node = rclpy.create_node('force_guide', namespace=namespace, context=context)
    try:
        node.declare_parameters('', [(name, 0.0) for name in ('a', 'b')])
        online = {
            name: node.get_parameter(name).value
            for name in ('a', 'b')
            if node.get_parameter(name).value != 0.0
        }
    finally:
        node.destroy_node()
        context.try_shutdown()
    assert offline == online


def _double(name: str) -> ParameterSpec:
    return ParameterSpec(name, DOUBLE, 0.0, 'test', -10.0, 10.0)
