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
The SROS2 policy (config/sros2_policy.xml) against the nodes as they run.

Every topic a node publishes or subscribes to and every service it offers must be granted in
its enclave, or SROS2 in Enforce mode would cut the node off; and the grants that move the
robot must go to one node each: icr_command to the force guide, joint_states and the safety
topics to the bridge, nothing of the kind to the operator.
"""

import threading
import uuid
import xml.etree.ElementTree as ET

from azimut_force_guide.nodes.bringup import make_nodes
from azimut_force_guide.nodes.can_bridge import CanBridgeNode
from azimut_force_guide.nodes.force_guide import ForceGuideNode
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from ..can_tiers import wait_until
from ..support import ROOT, stop_spinning

POLICY = ROOT / 'config' / 'sros2_policy.xml'
MOTION_TOPICS = {'/icr_command', '/joint_states', '/estop', '/robot_fault'}
STANDARD = {'/rosout', '/parameter_events'}


def grants() -> dict[str, dict[str, dict[str, set[str]]]]:
    """Read enclave -> node -> kind (publish, subscribe, reply, request) -> names (absolute)."""
    root = ET.parse(POLICY).getroot()
    assert root.tag == 'policy' and root.get('version') == '0.2.0'
    table: dict = {}
    for enclave in root.iter('enclave'):
        nodes = table.setdefault(enclave.get('path'), {})
        for profile in enclave.iter('profile'):
            ns = profile.get('ns').rstrip('/')
            kinds = nodes.setdefault(profile.get('node'), {})
            for group in profile:
                for kind in ('publish', 'subscribe', 'reply', 'request'):
                    if group.get(kind) == 'ALLOW':
                        names = kinds.setdefault(kind, set())
                        for item in group:
                            text = item.text.strip()
                            absolute = text.startswith('/') or text == '*'
                            names.add(text if absolute else f'{ns}/{text}')
    return table


def running_graph(nodes) -> dict[str, dict[str, set[str]]]:
    """
    Read node -> kind -> names from the ROS graph, as another participant sees it.

    The nodes run in a namespace of their own (other tests' nodes of the same names may still
    be known to DDS); names inside it are given relative to it, as the policy writes them.
    """
    probe = rclpy.create_node('policy_probe')
    executor = SingleThreadedExecutor()
    for node in [*nodes, probe]:
        executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    names = [node.get_name() for node in nodes]
    namespace = nodes[0].get_namespace()

    cut = len(namespace)

    def relative(found) -> set[str]:
        return {topic[cut:] if topic.startswith(namespace + '/') else topic for topic, _ in found}

    def read() -> dict:
        return {
            name: {
                'publish': relative(probe.get_publisher_names_and_types_by_node(name, namespace)),
                'subscribe': relative(
                    probe.get_subscriber_names_and_types_by_node(name, namespace)
                ),
                'reply': relative(probe.get_service_names_and_types_by_node(name, namespace)),
            }
            for name in names
        }

    try:
        # Discovery is complete once the diagnostics publisher of each node is seen.
        wait_until(
            lambda: all('/diagnostics' in read()[name]['publish'] for name in names),
            'the nodes in the ROS graph',
        )
        return read()
    finally:
        stop_spinning(executor, spinner)
        probe.destroy_node()


def virtual_bus() -> list:
    return [Parameter('can_bus_type', value='virtual'), Parameter('can_interface', value='sros2')]


def own_namespace() -> str:
    return f'/policy_{uuid.uuid4().hex[:8]}'


def close(nodes) -> None:
    for node in nodes:
        getattr(node, 'close', lambda: None)()
        node.destroy_node()


def assert_granted(graph: dict, enclave: dict) -> None:
    for node, kinds in graph.items():
        for kind, names in kinds.items():
            allowed = enclave[node].get(kind, set())
            assert names <= allowed, f'{node}: {kind} {sorted(names - allowed)} not granted'


def test_bringup_runs_within_its_enclave_and_takes_nothing_from_dds(ros):
    nodes = make_nodes(parameter_overrides=virtual_bus(), namespace=own_namespace())
    try:
        graph = running_graph(nodes)
    finally:
        close(nodes)
    enclave = grants()['/azimut_force_guide/bringup']
    assert_granted(graph, enclave)
    for node in enclave.values():
        assert not node.get('subscribe', set()) & MOTION_TOPICS


@pytest.mark.parametrize(
    ('make', 'path'),
    [
        (
            lambda: CanBridgeNode(parameter_overrides=virtual_bus(), namespace=own_namespace()),
            'can_bridge',
        ),
        (lambda: ForceGuideNode(namespace=own_namespace()), 'force_guide'),
    ],
)
def test_each_node_of_two_processes_runs_within_its_enclave(ros, make, path):
    node = make()
    try:
        graph = running_graph([node])
    finally:
        close([node])
    assert_granted(graph, grants()[f'/azimut_force_guide/{path}'])


def test_only_one_node_may_publish_each_topic_that_moves_the_robot():
    publishers: dict[str, set[str]] = {}
    for nodes in grants().values():
        for node, kinds in nodes.items():
            for topic in kinds.get('publish', set()) & MOTION_TOPICS:
                publishers.setdefault(topic, set()).add(node)
    assert publishers == {
        '/icr_command': {'force_guide'},
        '/joint_states': {'can_bridge'},
        '/estop': {'can_bridge'},
        '/robot_fault': {'can_bridge'},
    }


def test_the_operator_watches_and_calls_services_but_publishes_nothing_of_its_own():
    (operator,) = grants()['/azimut_force_guide/operator'].values()
    assert operator['publish'] == STANDARD
    assert '*' in operator['subscribe'] and not operator.get('reply')
    assert {'/force_guide/enable', '/can_bridge/reset_estop'} <= operator['request']
