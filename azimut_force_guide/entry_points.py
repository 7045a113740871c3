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
The executables ``ros2 run`` starts: each imports its node only when called.

A Ctrl-C while Python is still importing rclpy (a second or more on a small PC) would
otherwise end in a KeyboardInterrupt traceback: here it ends quietly with status 130, as a
shell expects of an interrupted program. Once the node runs, its own signal handling takes
over (ros_common.run_node: the final stop command, then a clean exit).
"""

from __future__ import annotations

from collections.abc import Sequence
import importlib
import sys

__all__ = ['bringup', 'can_bridge', 'force_guide', 'run_node_module', 'simulator']

_INTERRUPTED = 128 + 2  # SIGINT


def run_node_module(module: str, args: Sequence[str] | None = None) -> int:
    """
    Import a node module and run its main; a Ctrl-C before the node runs ends with 130.

    Args:
        module: Module name under azimut_force_guide.nodes.
        args: Command line for rclpy (default: sys.argv).

    """
    try:
        node_module = importlib.import_module(f'azimut_force_guide.nodes.{module}')
        return node_module.main(args)
    except KeyboardInterrupt:
        return _INTERRUPTED


def can_bridge() -> int:
    """Run the CAN bridge node."""
    return run_node_module('can_bridge')


def force_guide() -> int:
    """Run the force guide node."""
    return run_node_module('force_guide')


def bringup() -> int:
    """Run the bridge and the force guide in one process (the robot's default)."""
    return run_node_module('bringup')


def simulator() -> int:
    """Run the simulated robot on a CAN bus."""
    return run_node_module('simulator')


if __name__ == '__main__':  # pragma: no cover
    sys.exit(run_node_module(sys.argv.pop(1)))
