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
Bringup: the CAN bridge and the force guide in one process, the robot's default layout.

The bridge hands every complete sample to the guide in its bus thread and sends the answer
at once: no DDS in the control loop, and nothing received from DDS commands the robot
(``joint_states``, ``icr_command`` and the rest are still published for observers and bags).

Same parameters as the separate nodes: a global ``-p name:=value`` or ``--params-file`` reaches
both, each takes the names it declares (``can_interface`` the bridge, ``auto_enable`` the
guide, ``rate_hz`` both).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from azimut_force_guide.nodes.can_bridge import CanBridgeNode
from azimut_force_guide.nodes.force_guide import ForceGuideNode
from azimut_force_guide.nodes.ros_common import run_node
import can
from rclpy.node import Node

__all__ = ['main', 'make_nodes']


def make_nodes(
    bus_factory: Callable[[], can.BusABC] | None = None,
    clock: Callable[[], float] | None = None,
    **node_kwargs,
) -> list[Node]:
    """
    Make the bridge and the force guide, ready to add to one executor.

    Args:
        bus_factory: Injected bus for the bridge (None: opened from its parameters).
        clock: One clock for both nodes' timing and for the bridge's frame stamps (a simulated
            clock in lockstep; None: the steady and the wall clock, as on the robot).
        **node_kwargs: Passed to both nodes (e.g. parameter_overrides).

    """
    clocks = {} if clock is None else {'clock': clock}
    bridge_clocks = {} if clock is None else {'clock': clock, 'bus_clock': clock}
    guide = ForceGuideNode(in_process=True, **clocks, **node_kwargs)
    try:
        bridge = CanBridgeNode(
            bus_factory=bus_factory, controller=guide, **bridge_clocks, **node_kwargs
        )
    except BaseException:
        guide.destroy_node()
        raise
    return [bridge, guide]


def main(args: Sequence[str] | None = None) -> int:
    """`ros2 run azimut_force_guide bringup` / `python3 -m azimut_force_guide bringup`."""
    return run_node(make_nodes, args)
