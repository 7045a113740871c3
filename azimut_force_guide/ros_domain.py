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
A DDS domain of its own for a test session or a benchmark: never the robot's graph.

On the robot's PC the tests' and benchmarks' nodes are called force_guide and can_bridge,
like the live ones, and they publish joint_states, call ~/enable and set parameters. On the
robot's domain they would reach the live nodes (and the live nodes them: a test then fails on
samples it never sent). Each process that runs them takes a domain derived from its process
id: never the robot's when the shell names it, and two runs at once (a test session beside a
benchmark) share one only about once in a hundred (nothing checks that a domain is unused).
"""

from __future__ import annotations

from collections.abc import Collection, MutableMapping
import os

__all__ = ['another_private_domain', 'DEMO_DOMAIN_ID', 'private_domain_id', 'use_private_domain']

DEMO_DOMAIN_ID = 97  # the demo's nodes (python3 -m azimut_force_guide demo)
# Linux: domains 0-101 map to ports below the ephemeral range (the ROS 2 docs' advice).
_HIGHEST_DOMAIN_ID = 101


def private_domain_id(pid: int, avoid: Collection[int] = ()) -> int:
    """
    Give a domain in 1..101 for process pid: not 0 (ROS's default), the demo's or any in avoid.

    Args:
        pid: The process id the choice is derived from.
        avoid: Domains that must not be chosen (the one inherited from the shell, the robot's).

    """
    taken = {0, DEMO_DOMAIN_ID, *avoid}
    for step in range(_HIGHEST_DOMAIN_ID):
        domain = (pid + step) % _HIGHEST_DOMAIN_ID + 1
        if domain not in taken:
            return domain
    raise ValueError(f'no domain in 1..{_HIGHEST_DOMAIN_ID} outside {sorted(taken)}')


# Set beside ROS_DOMAIN_ID by use_private_domain: the processes a run starts keep its domain,
# and know the one the shell had set (a robot's), which they avoid too.
_MARK = 'AZIMUT_PRIVATE_DOMAIN_ID'
_SHELL_MARK = 'AZIMUT_SHELL_DOMAIN_ID'


def _shell_domain(environ: MutableMapping[str, str]) -> list[int]:
    shell = environ.get(_SHELL_MARK, '')
    return [int(shell)] if shell.isdigit() else []


def use_private_domain(
    environ: MutableMapping[str, str] = os.environ, pid: int | None = None
) -> int:
    """
    Set ROS_DOMAIN_ID to a private domain (before rclpy starts); give it.

    The domain inherited from the shell (a robot's) is avoided, not reused. One that a parent
    process chose this way is kept: a benchmark's bridge process must meet its guide.
    """
    inherited = environ.get('ROS_DOMAIN_ID', '').strip()
    if inherited and environ.get(_MARK) == inherited:
        return int(inherited)
    environ[_SHELL_MARK] = inherited
    domain = private_domain_id(os.getpid() if pid is None else pid, _shell_domain(environ))
    environ['ROS_DOMAIN_ID'] = environ[_MARK] = str(domain)
    return domain


def another_private_domain(
    offset: int, environ: MutableMapping[str, str] = os.environ, pid: int | None = None
) -> int:
    """
    Give another private domain, for processes a test starts apart from its session's nodes.

    Neither the session's (use_private_domain's, which must have run) nor the shell's.

    Args:
        offset: Sets the callers apart from each other.
        environ: The session's environment.
        pid: The process id the choice is derived from (this one's by default).

    """
    avoid = [int(environ[_MARK]), *_shell_domain(environ)]
    return private_domain_id((os.getpid() if pid is None else pid) + offset, avoid)
