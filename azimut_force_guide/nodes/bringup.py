"""Bringup: the CAN bridge and the force guide in one process, on one executor.

Same parameters as the separate nodes: a global ``-p name:=value`` or ``--params-file`` reaches
both, each takes the names it declares (``can_interface`` the bridge, ``auto_enable`` the
guide, ``rate_hz`` both).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import can
from rclpy.node import Node

from azimut_force_guide.nodes.can_bridge import CanBridgeNode
from azimut_force_guide.nodes.force_guide import ForceGuideNode
from azimut_force_guide.nodes.ros_common import run_node

__all__ = ['main', 'make_nodes']


def make_nodes(
    bus_factory: Callable[[], can.BusABC] | None = None,
    clock: Callable[[], float] | None = None,
    **node_kwargs,
) -> list[Node]:
    """The bridge and the force guide, ready to add to one executor.

    Args:
        bus_factory: Injected bus for the bridge (None: opened from its parameters).
        clock: One clock for both nodes' timing and for the bridge's frame stamps (a simulated
            clock in lockstep; None: the steady and the wall clock, as on the robot).
        **node_kwargs: Passed to both nodes (e.g. parameter_overrides).
    """
    clocks = {} if clock is None else {'clock': clock}
    bridge_clocks = {} if clock is None else {'clock': clock, 'bus_clock': clock}
    bridge = CanBridgeNode(bus_factory=bus_factory, **bridge_clocks, **node_kwargs)
    try:
        guide = ForceGuideNode(**clocks, **node_kwargs)
    except BaseException:
        bridge.close()
        bridge.destroy_node()
        raise
    return [bridge, guide]


def main(args: Sequence[str] | None = None) -> int:
    """`ros2 run azimut_force_guide bringup` / `python3 -m azimut_force_guide bringup`."""
    return run_node(make_nodes, args)
